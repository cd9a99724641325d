// Field output: atomic writes leave nothing behind on failure, the .rawfield round-trips and is
// byte-deterministic, the glyph OBJ has N segments per face and one cross per singularity, and the
// report carries the mesh's topology and the field's singularities.
#include "field/field_io.h"
#include "field/report.h"
#include "tests/shapes.h"

#include <catch2/catch.hpp>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <random>
#include <sstream>

namespace {

namespace fs = std::filesystem;

// A fresh directory for one test, removed with its contents afterwards.
struct ScratchDirectory {
  fs::path path;
  explicit ScratchDirectory(const std::string& name)
      : path(fs::temp_directory_path() / ("qr_test_field_io_" + name + "_" + std::to_string(::getpid()))) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~ScratchDirectory() { fs::remove_all(path); }
  std::string operator/(const std::string& file) const { return (path / file).string(); }
  std::size_t entries() const { return std::distance(fs::directory_iterator(path), fs::directory_iterator()); }
};

std::string contents(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// A rough N-field with principal period jumps: random angles, so it has singularities.
qr::DirectionField random_field(const qr::TriMesh& mesh, const qr::Frames& frames, int N, unsigned seed) {
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> angle(-std::numbers::pi, std::numbers::pi);
  qr::DirectionField field;
  field.N = N;
  for (std::size_t f = 0; f < mesh.n_faces(); ++f) field.theta.push_back(angle(random));
  field.period_jump = qr::principal_period_jumps(mesh, frames, field.theta, N);
  return field;
}

// Distance between two angles modulo the field's symmetry 2 pi / N.
double symmetric_distance(double a, double b, int N) {
  const double period = 2 * std::numbers::pi / N;
  const double d = std::fmod(std::abs(a - b), period);
  return std::min(d, period - d);
}

}  // namespace

TEST_CASE("index_string reduces fractions", "[field_io]") {
  CHECK(qr::index_string(1, 4) == "1/4");
  CHECK(qr::index_string(-1, 4) == "-1/4");
  CHECK(qr::index_string(2, 4) == "1/2");
  CHECK(qr::index_string(-2, 4) == "-1/2");
  CHECK(qr::index_string(4, 4) == "1");
  CHECK(qr::index_string(-8, 4) == "-2");
  CHECK(qr::index_string(0, 4) == "0");
  CHECK(qr::index_string(3, 6) == "1/2");
  CHECK(qr::index_string(1, 1) == "1");
}

TEST_CASE("write_atomically writes the whole file or nothing", "[field_io]") {
  ScratchDirectory dir("atomic");
  const std::string path = dir / "out.txt";
  qr::write_atomically(path, [](std::ostream& out) { out << "hello\n"; });
  CHECK(contents(path) == "hello\n");
  CHECK(dir.entries() == 1);  // the temporary is gone

  // A writer that fails half-way keeps the old file and leaves no temporary.
  CHECK_THROWS_AS(qr::write_atomically(path,
                                       [](std::ostream& out) {
                                         out << "partial";
                                         throw std::runtime_error("interrupted");
                                       }),
                  std::runtime_error);
  CHECK(contents(path) == "hello\n");
  CHECK(dir.entries() == 1);

  // A missing directory is named, and nothing is created.
  const std::string missing = dir / "no/such/dir/out.txt";
  CHECK_THROWS_WITH(qr::write_atomically(missing, [](std::ostream& out) { out << "x"; }),
                    "cannot write " + missing + ": directory does not exist");
  CHECK_FALSE(fs::exists(dir.path / "no"));
  CHECK(dir.entries() == 1);

  // A directory in the way of the file.
  fs::create_directory(dir.path / "sub");
  CHECK_THROWS_AS(qr::write_atomically((dir.path / "sub").string(), [](std::ostream& out) { out << "x"; }),
                  qr::InputError);
  CHECK(dir.entries() == 2);
}

TEST_CASE("rawfield round-trips and is byte-deterministic", "[field_io]") {
  ScratchDirectory dir("rawfield");
  const qr::TriMesh mesh = qr::make_torus(12, 8, 2.0, 0.7);
  const qr::Frames frames = qr::compute_frames(mesh);
  for (const int N : {1, 2, 4, 6}) {
    INFO("N = " << N);
    const qr::DirectionField field = random_field(mesh, frames, N, 7u + N);
    const std::string path = dir / ("f" + std::to_string(N) + ".rawfield");
    qr::write_rawfield(path, frames, field);

    const std::string text = contents(path);
    CHECK(text.rfind(std::to_string(N) + " " + std::to_string(mesh.n_faces()) + "\n", 0) == 0);
    std::istringstream lines(text);
    std::string line;
    std::getline(lines, line);
    int face_lines = 0;
    while (std::getline(lines, line)) {
      std::istringstream numbers(line);
      double x;
      int count = 0;
      while (numbers >> x) ++count;
      CHECK(count == 3 * N);
      ++face_lines;
    }
    CHECK(face_lines == static_cast<int>(mesh.n_faces()));

    int N_read = 0;
    const std::vector<double> theta = qr::read_rawfield(path, frames, &N_read);
    CHECK(N_read == N);
    REQUIRE(theta.size() == field.theta.size());
    double worst = 0;
    for (std::size_t f = 0; f < theta.size(); ++f) worst = std::max(worst, symmetric_distance(theta[f], field.theta[f], N));
    CHECK(worst < 1e-12);

    qr::write_rawfield(dir / "again.rawfield", frames, field);
    CHECK(contents(dir / "again.rawfield") == text);
  }
}

TEST_CASE("read_rawfield refuses files that do not fit the mesh", "[field_io]") {
  ScratchDirectory dir("rawfield_bad");
  const qr::TriMesh mesh = qr::make_grid(2, 1, 2.0, 1.0);  // 4 faces
  const qr::Frames frames = qr::compute_frames(mesh);
  auto error_for = [&](const std::string& text) -> std::string {
    const std::string path = dir / "bad.rawfield";
    std::ofstream(path) << text;
    try {
      qr::read_rawfield(path, frames, nullptr);
    } catch (const qr::InputError& e) {
      return e.what();
    }
    return "no error";
  };
  const std::string row = "1 0 0 0 1 0\n";
  CHECK(error_for("2 4\n" + row + row + row + row + "\n") == "no error");
  CHECK(error_for("").find("empty field file") != std::string::npos);
  CHECK(error_for("2 5\n" + row + row + row + row).find("line 1: the file has 5 faces, the mesh 4") != std::string::npos);
  CHECK(error_for("2\n").find("line 1: expected the header") != std::string::npos);
  CHECK(error_for("0 4\n").find("not in 1..12") != std::string::npos);
  CHECK(error_for("2 4\n" + row + "1 0 0 0 1\n").find("line 3: expected 6 numbers, found 5") != std::string::npos);
  CHECK(error_for("2 4\n" + row + "1 0 nan 0 1 0\n").find("line 3: \"nan\" is not finite") != std::string::npos);
  CHECK(error_for("2 4\n" + row + "1 0 x 0 1 0\n").find("line 3: \"x\" is not a number") != std::string::npos);
  CHECK(error_for("2 4\n" + row + row + row).find("3 face lines, the header says 4") != std::string::npos);
  CHECK(error_for("2 4\n" + row + row + row + row + row).find("line 6: more than 4 face lines") != std::string::npos);
  CHECK(error_for("2 4\n0 0 0 0 1 0\n").find("line 2: the first vector is zero") != std::string::npos);
  CHECK_THROWS_WITH(qr::read_rawfield(dir / "missing.rawfield", frames, nullptr),
                    Catch::Matchers::Contains("missing.rawfield: cannot open"));
}

TEST_CASE("glyph OBJ: N segments per face, one 3-line cross per singularity", "[field_io]") {
  ScratchDirectory dir("glyphs");
  const qr::TriMesh mesh = qr::make_sphere(1);
  const qr::Frames frames = qr::compute_frames(mesh);
  const int N = 4;
  const qr::DirectionField field = random_field(mesh, frames, N, 3u);
  const auto expected_singularities = qr::singularities(mesh, frames, field);
  REQUIRE_FALSE(expected_singularities.empty());
  const std::string path = dir / "glyphs.obj";
  qr::write_glyphs(path, mesh, frames, field);

  // Parse: count vertices, lines per object; every line refers to vertices defined before it.
  std::istringstream text(contents(path));
  std::string line, object;
  std::vector<qr::Vec3> vertices;
  std::map<std::string, int> lines_in;
  std::vector<std::string> objects;
  double longest = 0;
  while (std::getline(text, line)) {
    std::istringstream words(line);
    std::string kind;
    words >> kind;
    if (kind == "v") {
      qr::Vec3 p;
      REQUIRE(static_cast<bool>(words >> p[0] >> p[1] >> p[2]));
      vertices.push_back(p);
    } else if (kind == "o") {
      words >> object;
      objects.push_back(object);
    } else if (kind == "l") {
      int a = 0, b = 0;
      REQUIRE(static_cast<bool>(words >> a >> b));
      REQUIRE((a >= 1 && a <= static_cast<int>(vertices.size()) && b >= 1 && b <= static_cast<int>(vertices.size())));
      ++lines_in[object];
      if (object == "field") longest = std::max(longest, (vertices[a - 1] - vertices[b - 1]).norm());
    } else {
      REQUIRE((kind.empty() || kind[0] == '#'));
    }
  }
  REQUIRE_FALSE(objects.empty());
  CHECK(objects[0] == "field");
  CHECK(lines_in["field"] == N * static_cast<int>(mesh.n_faces()));
  CHECK(objects.size() == 1 + expected_singularities.size());
  for (const qr::Singularity& s : expected_singularities) {
    const std::string name = "singularity_v" + std::to_string(s.vertex) + "_" + (s.numerator > 0 ? "+" : "") +
                             qr::index_string(s.numerator, N);
    INFO(name);
    CHECK(lines_in[name] == 3);
  }
  // Glyphs stay inside their face's neighbourhood: shorter than the longest edge.
  double longest_edge = 0;
  for (const auto e : mesh.edges()) longest_edge = std::max(longest_edge, mesh.calc_edge_length(e));
  CHECK(longest > 0);
  CHECK(longest < longest_edge);
}

TEST_CASE("report: topology of the mesh and the field's singularities", "[report]") {
  ScratchDirectory dir("report");
  const qr::TriMesh mesh = qr::make_torus(16, 8, 2.0, 0.6);
  qr::DesignConstraints constraints;
  constraints.N = 4;
  const qr::DesignResult result = qr::design_field(mesh, constraints);
  const nlohmann::json report = qr::field_report(mesh, result, constraints);
  CHECK(report["N"] == 4);
  CHECK(report["mesh"]["faces"] == mesh.n_faces());
  CHECK(report["mesh"]["vertices"] == mesh.n_vertices());
  CHECK(report["mesh"]["edges"] == mesh.n_edges());
  CHECK(report["mesh"]["euler"] == 0);
  CHECK(report["mesh"]["genus"] == 1);
  CHECK(report["mesh"]["borders"] == 0);
  REQUIRE(report["components"].size() == 1);
  CHECK(report["components"][0]["genus"] == 1);
  CHECK(report["singularities"].empty());  // chi = 0: the smoothest field has none
  CHECK(report["homology_cycles"].size() == 2);
  for (const auto& cycle : report["homology_cycles"]) CHECK(cycle["kind"] == "generator");
  CHECK(report["energy"].is_number());
  CHECK(report["energy"].get<double>() >= 0);
  CHECK(report["zipping"]["free_edges"].is_number_integer());

  const std::string path = dir / "report.json";
  qr::write_json(path, report);
  const std::string text = contents(path);
  CHECK(nlohmann::json::parse(text) == report);
  CHECK(text.substr(0, 4) == "{\n  ");
  CHECK(text.back() == '\n');
}
