// The quadremesh program end to end: a manifold polygon mesh with the input's chi on the torus and
// the cube, the report's contents, byte-identical reruns, and one-line errors with exit 1 (2 for
// usage) that leave nothing behind.
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>
#include <catch2/catch.hpp>
#include "tests/tools/program_sandbox.h"
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

const std::string kProgram = QR_BUILD_DIR "/quadremesh";
const std::string kData = QR_DATA_DIR;

using qr_test::contents;
using qr_test::quoted;
using qr_test::Run;

struct Sandbox : qr_test::ProgramSandbox {
  explicit Sandbox(const std::string& name) : ProgramSandbox(kProgram, "quadremesh_" + name) {}
};

// Runs quadremesh with `arguments`, which must succeed and write r.json; returns that report.
nlohmann::json report_of(const Sandbox& box, const std::string& arguments) {
  const Run run = box.run(arguments);
  INFO("stderr: " << run.err);
  REQUIRE(run.exit_code == 0);
  return nlohmann::json::parse(contents(box.dir / "r.json"));
}

// The attempts of `report`, which must begin with the integer-grid map at the requested spacing,
// failed, then PGP at that spacing, and hold at least one more.
const nlohmann::json& attempts_igm_failed_then_pgp(const nlohmann::json& report) {
  const auto& attempts = report["param"]["attempts"];
  REQUIRE(attempts.size() >= 3);
  CHECK(attempts[0]["method"] == "igm");
  CHECK(attempts[0]["valid"] == false);
  CHECK(attempts[1]["method"] == "pgp");
  return attempts;
}

// The attempt the report says was kept (there must be one).
const nlohmann::json& kept_attempt(const nlohmann::json& attempts) {
  const auto kept = std::find_if(attempts.begin(), attempts.end(), [](const nlohmann::json& a) { return a["kept"] == true; });
  REQUIRE(kept != attempts.end());
  return *kept;
}

void check_fails(const Run& run, const std::string& part, int exit_code = 1) {
  qr_test::check_fails(run, "quadremesh", part, exit_code);
}

struct ReadBack {
  int faces_in_file = 0;  // "f" lines
  int vertices = 0, edges = 0, faces = 0, quads = 0;
  bool manifold = true;
};

// Reads an OBJ back with OpenMesh's PolyMesh (which refuses faces it cannot attach manifoldly:
// then fewer faces than the file's) and checks the vertex neighbourhoods.
ReadBack read_back(const std::string& path) {
  ReadBack r;
  std::istringstream lines(contents(path));
  for (std::string line; std::getline(lines, line);)
    if (line.rfind("f ", 0) == 0) ++r.faces_in_file;
  OpenMesh::PolyMesh_ArrayKernelT<> mesh;
  OpenMesh::IO::Options options;
  REQUIRE(OpenMesh::IO::read_mesh(mesh, path, options));
  r.vertices = static_cast<int>(mesh.n_vertices());
  r.edges = static_cast<int>(mesh.n_edges());
  r.faces = static_cast<int>(mesh.n_faces());
  for (const auto f : mesh.faces()) r.quads += mesh.valence(f) == 4;
  for (const auto v : mesh.vertices()) r.manifold = r.manifold && mesh.is_manifold(v) && !mesh.is_isolated(v);
  return r;
}

// Runs on `mesh_name` from data/ and checks the output mesh and the report against the input's chi.
void check_remesh(const std::string& mesh_name, int faces, int euler, int genus, double max_hausdorff) {
  REQUIRE(fs::exists(kProgram));
  Sandbox box(mesh_name);
  const std::string mesh = kData + "/" + mesh_name + ".obj";
  const Run run = box.run(quoted(mesh) + " out.obj --faces " + std::to_string(faces) +
                          " --report r.json --preview p.obj --param-obj uv.obj --glyphs g.obj");
  INFO("stderr: " << run.err);
  REQUIRE(run.exit_code == 0);
  CHECK(box.files() == std::vector<std::string>{"g.obj", "out.obj", "p.obj", "r.json", "uv.obj"});
  for (const char* stage : {"load", "field", "param", "extract", "smooth", "subdivision", "metrics", "write"})
    CHECK(run.err.find(std::string("[quadremesh] ") + stage + " ") != std::string::npos);
  CHECK(std::count(run.out.begin(), run.out.end(), '\n') == 1);
  CHECK(run.out.find(" quads, ") != std::string::npos);
  CHECK(run.out.find("% of bbox diagonal") != std::string::npos);

  const ReadBack out = read_back(box / "out.obj");
  CHECK(out.faces == out.faces_in_file);
  CHECK(out.manifold);
  CHECK(out.vertices - out.edges + out.faces == euler);
  CHECK(out.quads == out.faces);  // all quads (the all-quads pass)

  const auto report = nlohmann::json::parse(contents(box.dir / "r.json"));
  CHECK(report["topology"]["input"]["euler"] == euler);
  CHECK(report["topology"]["input"]["genus"] == genus);
  CHECK(report["topology"]["output"]["euler"] == euler);
  CHECK(report["topology"]["output"]["genus"] == genus);
  CHECK(report["topology"]["output"]["components"] == 1);
  CHECK(report["face_count"]["requested"] == faces);
  CHECK(report["face_count"]["obtained"] == out.faces);
  CHECK(report["face_count"]["quads"] == out.quads);
  // Obtained within a factor 1.5 of the request.
  CHECK(out.faces > faces / 1.5);
  CHECK(out.faces < faces * 1.5);
  int by_size = 0;
  for (const auto& [size, n] : report["faces_by_size"].items()) by_size += n.get<int>();
  CHECK(by_size == out.faces);
  // The field's singularities sum to chi (Poincare-Hopf).
  int numerators = 0;
  for (const auto& s : report["singularities"]) {
    const std::string index = s["index"];
    numerators += index == "1" ? 4 : index == "-1" ? -4 : index == "1/2" ? 2 : index == "-1/2" ? -2
                : index == "1/4" ? 1 : index == "-1/4" ? -1 : index == "3/4" ? 3 : index == "-3/4" ? -3 : 1000;
  }
  CHECK(numerators == 4 * euler);
  const auto& d = report["distances_percent_of_diagonal"];
  CHECK(d["hausdorff"].get<double>() < max_hausdorff);
  CHECK(d["hausdorff"].get<double>() >= d["mean_quads_to_input"].get<double>());
  CHECK(d["mean_input_to_quads"].get<double>() >= 0);
  CHECK(report["subdivision"]["valid"] == true);
  CHECK(d["opensubdiv_limit_to_input"].get<double>() < 2 * max_hausdorff);
  CHECK(report["param"]["singular_faces"].get<int>() >= 0);
  CHECK(report["stage_times"].size() == 8);
  CHECK(report["param"]["field_retry"].is_null());  // a field the map integrates well is not made again
  CHECK(report["field"]["singularities"].size() == report["singularities"].size());

  // The preview is the refinement at the default 2 levels: a k-gon gives k quads, then 4 each.
  const ReadBack preview = read_back(box / "p.obj");
  int corners = 0;
  for (const auto& [size, n] : report["faces_by_size"].items()) corners += std::stoi(size) * n.get<int>();
  CHECK(preview.faces == preview.quads);
  CHECK(preview.faces == 4 * corners);
}

}  // namespace

TEST_CASE("quadremesh: torus", "[quadremesh]") { check_remesh("torus", 800, 0, 1, 2.0); }

TEST_CASE("quadremesh: cube", "[quadremesh]") { check_remesh("cube_meshed", 600, 2, 0, 2.0); }

TEST_CASE("quadremesh: the rims of a slab thinner than a quad are crossed, not folded", "[quadremesh]") {
  // data/thin_slab.obj: a box 8 x 8 x 0.08, its side walls about a tenth of a quad at 300 quads.
  // Held on both sides, a wall folds to a line in the integer-grid map and its band of flat faces
  // is re-quadrangulated with 3/5 pairs (32 irregular vertices before); released, the quads cross
  // the rims and the only irregular vertices are the field's 8 corner cones.
  Sandbox box("thin_slab");
  const auto report = report_of(box, quoted(kData + "/thin_slab.obj") + " out.obj --faces 300 --report r.json --quiet");
  CHECK(report["param"]["method"] == "igm");
  CHECK(report["param"]["igm"]["released_edges"].get<int>() > 0);
  CHECK(10 * report["param"]["igm"]["flipped_faces"].get<int>() < report["param"]["igm"]["released_edges"].get<int>());
  CHECK(report["singularities"].size() == 8);
  CHECK(report["irregular_vertices"]["interior"] == 8);
  CHECK(report["irregular_vertices"]["interior_by_valence"] == nlohmann::json{{"3", 8}});
  const ReadBack out = read_back(box / "out.obj");
  CHECK(out.manifold);
  CHECK(out.quads == out.faces);
  CHECK(out.vertices - out.edges + out.faces == 2);
}

TEST_CASE("quadremesh: a torus whose smooth field turns along a loop still gets a seamless grid", "[quadremesh]") {
  // At 2000 quads the smooth field of data/torus.obj turns by a half along one generator loop;
  // a grid without irregular vertices needs whole turns, which the automatic field chooses.
  Sandbox box("torus_loops");
  const Run run = box.run(quoted(kData + "/torus.obj") + " out.obj --faces 2000 --report r.json --quiet");
  INFO("stderr: " << run.err);
  REQUIRE(run.exit_code == 0);
  CHECK(run.err.empty());  // no fallback, no warning
  const auto report = nlohmann::json::parse(contents(box.dir / "r.json"));
  CHECK(report["param"]["method"] == "igm");
  CHECK(report["param"]["fallback"].is_null());
  CHECK(report["singularities"].empty());
  CHECK(report["irregular_vertices"]["interior"] == 0);
  CHECK(report["faces_by_size"].size() == 1);
  CHECK(report["faces_by_size"]["4"].get<int>() == report["face_count"]["obtained"].get<int>());
  const auto& loops = report["field"]["auto"]["generator_loops"];
  REQUIRE(loops.size() == 2);
  bool turned = false;
  for (const auto& loop : loops) {
    CHECK(loop["met"] == true);
    CHECK(loop["final"] == "0");
    turned = turned || loop["smooth_field"] != "0";
  }
  CHECK(turned);  // the case this test is about
}

TEST_CASE("quadremesh: a map that fails validation at the requested size is retried finer", "[quadremesh][slow]") {
  // couplingdown (genus 9, CAD) at 5000 quads: its features and cones lie closer than a quad
  // apart (its folds are not thin walls: releasing their holds does not halve them); the
  // integer-grid map and PGP at that spacing both fail validation, a finer map validates. Without
  // the retry the output was written invalid. (At 2000 quads the released map now validates at h.
  // Before the integer-grid map's stiffening, session 12, the first valid map was at h/2, 20175
  // quads; now at 0.97 h.)
  Sandbox box("refine_retry");
  const auto report = report_of(box, quoted(kData + "/couplingdown.obj") + " out.obj --faces 5000 --report r.json --quiet");
  const auto& attempts = attempts_igm_failed_then_pgp(report);
  const double requested = report["edge_length"]["h"].get<double>();
  // The first valid map is finer than asked (the size-field retry then starts from it, and its
  // spacings are corrected for the count, so the kept map's can be coarser again).
  const auto valid = std::find_if(attempts.begin(), attempts.end(), [](const nlohmann::json& a) { return a["valid"] == true; });
  REQUIRE(valid != attempts.end());
  CHECK((*valid)["h"].get<double>() < requested);
  CHECK((*valid)["reason"].get<std::string>().find("no valid map yet") == 0);
  int kept = 0;
  for (const auto& a : attempts)
    if (a["kept"] == true) {
      ++kept;
      CHECK(a["valid"] == true);
      CHECK(report["param"]["h"] == a["h"]);
    }
  CHECK(kept == 1);
  CHECK(report["topology"]["output"]["euler"] == -16);
  CHECK(report["topology"]["output"]["euler"] == report["topology"]["input"]["euler"]);
  const ReadBack out = read_back((box.dir / "out.obj").string());
  CHECK(out.manifold);
  CHECK(out.faces == out.faces_in_file);
  CHECK(out.vertices - out.edges + out.faces == -16);
}

TEST_CASE("quadremesh: an integer-grid map 3 % off the spacing is kept before a valid PGP map", "[quadremesh][slow]") {
  // data/dino.off (CGAL's demo data, Debian libcgal-demo 5.5.1) at 2000 quads: the integer-grid map
  // at h fails validation (non-manifold edges), PGP's quads validate with dislocations (261 irregular
  // vertices for 86 singularities, 2.22 %); the map at 0.97 h validates and is kept (then retried
  // by its error): 69 irregular vertices.
  Sandbox box("igm_before_pgp");
  const auto report = report_of(box, quoted(kData + "/dino.off") + " out.obj --faces 2000 --report r.json --quiet");
  const auto& attempts = attempts_igm_failed_then_pgp(report);
  CHECK(attempts[1]["valid"] == true);
  CHECK(attempts[1]["kept"] == false);
  CHECK(attempts[2]["method"] == "igm");
  CHECK(attempts[2]["valid"] == true);
  CHECK(report["param"]["method"] == "igm");
  const int irregular = report["irregular_vertices"]["interior"].get<int>();
  const int singularities = static_cast<int>(report["singularities"].size());
  CHECK(irregular < 2 * singularities);
  CHECK(report["topology"]["output"] == report["topology"]["input"]);
}

TEST_CASE("quadremesh: PGP's quads far from the input give way to an integer-grid map keeping input faces, then to smaller quads there", "[quadremesh][slow]") {
  // data/cow.off (CGAL's demo data, Debian libcgal-demo 5.5.1) at 2000 quads: the integer-grid maps
  // at h and 3 % off fail validation on 6 non-manifold edges at a horn; PGP's quads validate but
  // cut the horn off (4.84 % of the diagonal). The map at h extracted keeping the input's faces
  // where it cannot cover is made (calibrated: 2.53 %), then the map with quads half as large about
  // its kept faces, which covers the horn with quads; both are retried by their error, and the
  // cover map's retry (1.40 %, 76 irregular vertices for 83 singularities) is kept over the
  // other's (1.15 % with 432): both miss 1 %, and it is within 1.25 x the distance.
  Sandbox box("pgp_far_keep_input");
  const auto report = report_of(box, quoted(kData + "/cow.off") + " out.obj --faces 2000 --report r.json --quiet");
  const auto& attempts = attempts_igm_failed_then_pgp(report);
  const double pgp_distance = attempts[1]["hausdorff"].get<double>();
  CHECK(pgp_distance > 1.0);
  CHECK(attempts[1]["kept"] == false);
  const auto keeping = std::find_if(attempts.begin(), attempts.end(), [](const nlohmann::json& a) {
    return a["reason"].get<std::string>().rfind("PGP's quads are", 0) == 0;
  });
  REQUIRE(keeping != attempts.end());
  CHECK((*keeping)["method"] == "igm");
  CHECK((*keeping)["keeps_input"] == true);
  const auto cover = std::find_if(attempts.begin(), attempts.end(), [](const nlohmann::json& a) { return a["size_field"] == "cover"; });
  REQUIRE(cover != attempts.end());
  CHECK(cover > keeping);
  CHECK((*cover)["valid"] == true);
  CHECK((*cover)["keeps_input"] == false);
  const auto& kept = kept_attempt(attempts);
  CHECK(kept["method"] == "igm");
  CHECK(kept["keeps_input"] == false);
  CHECK(report["extract"]["kept_input_faces"] == 0);
  const double distance = report["distances_percent_of_diagonal"]["hausdorff"].get<double>();
  CHECK(distance < 2.0);
  CHECK(distance < pgp_distance / 2);
  // The map's quads everywhere: about one irregular vertex per singularity (the all-quads pass
  // adds some at the few odd faces), not the hundreds the kept input faces gave.
  const auto& irregular = report["irregular_vertices"];
  CHECK(irregular["interior"].get<int>() + irregular["border"].get<int>() <= int(report["singularities"].size()) + 10);
  CHECK(report["faces_by_size"].size() == 1);  // all quads
  CHECK(std::abs(report["face_count"]["obtained"].get<double>() / 2000 - 1) <= 0.15);
  CHECK(report["topology"]["output"] == report["topology"]["input"]);
}

TEST_CASE("quadremesh: a finer map far off the count gives way to the map keeping input faces, then to smaller quads there", "[quadremesh][slow]") {
  // data/triceratops.off (CGAL's demo data, Debian libcgal-demo 5.5.1) at 2000 quads: the
  // integer-grid maps at h and 3 % off and PGP fail validation; the map at h/sqrt(2) validates
  // with 4012 quads, twice the request, and is not kept. The map at h keeping the input's faces
  // where it cannot cover gives about the count asked for (1977 extracted, 1.26 %, but 283 irregular
  // vertices for 55 singularities where its kept triangles are cut into quads; its retry reaches
  // 1.15 %); the map with quads half as large about those faces covers them (1880 quads, 1.31 %,
  // 48 irregular vertices; its retry gets no nearer) and is kept: both miss 1 %, and it is within
  // 1.25 x the distance. Then (session 23) the merged-cones retry: 44 irregular vertices for 55
  // singularities, the field made again with the design's own set (45) gives a map at 0.88 %,
  // which is kept.
  Sandbox box("finer_off_count");
  const auto report = report_of(box, quoted(kData + "/triceratops.off") + " out.obj --faces 2000 --report r.json --quiet");
  const auto& attempts = attempts_igm_failed_then_pgp(report);
  const auto finer = std::find_if(attempts.begin(), attempts.end(), [](const nlohmann::json& a) {
    return a["reason"] == "no valid map yet: a finer spacing" && a["valid"] == true;
  });
  REQUIRE(finer != attempts.end());
  CHECK((*finer)["faces"].get<double>() > 1.15 * 2000);
  CHECK((*finer)["kept"] == false);
  // The first field's maps end where the merged-cones retry's begin.
  const auto& retry = report["param"]["merged_retry"];
  REQUIRE(retry.is_object());
  const int first_retried = retry["first_attempt"];
  // The first field's nearest map keeping the input's faces (its retry's), which the cover map was judged against.
  const nlohmann::json* keeping = nullptr;
  for (int i = 0; i < first_retried; ++i) {
    const auto& a = attempts[i];
    if (a["keeps_input"] == true && a["hausdorff"].is_number() &&
        (!keeping || a["hausdorff"].get<double>() < (*keeping)["hausdorff"].get<double>()))
      keeping = &a;
  }
  REQUIRE(keeping);
  CHECK((*keeping)["valid"] == true);
  CHECK((*keeping)["hausdorff"].get<double>() > 1.0);
  // The first field's kept map, which the merged-cones retry names.
  const std::string why = attempts[first_retried]["reason"];
  REQUIRE(why.rfind("attempt ", 0) == 0);
  const auto& first_kept = attempts[std::stoi(why.substr(8))];
  CHECK(first_kept["size_field"] == "cover");
  CHECK(first_kept["keeps_input"] == false);
  CHECK(first_kept["hausdorff"].get<double>() <= 1.25 * (*keeping)["hausdorff"].get<double>());
  CHECK(retry["kept"] == true);
  CHECK(report["distances_percent_of_diagonal"]["hausdorff"].get<double>() <= 1.0);
  const auto& irregular = report["irregular_vertices"];
  CHECK(irregular["interior"].get<int>() + irregular["border"].get<int>() <= int(report["singularities"].size()) + 10);
  CHECK(std::abs(report["face_count"]["obtained"].get<double>() / 2000 - 1) <= 0.15);
  CHECK(report["faces_by_size"].size() == 1);  // all quads
  CHECK(report["topology"]["output"] == report["topology"]["input"]);
}

TEST_CASE("quadremesh: after an error step that fails validation, a milder step from the same map", "[quadremesh][slow]") {
  // couplingdown at 5000 quads: the first error step is 1.56 % from the input, the next fails
  // validation (2417 faces, chi -16 -> -6: its rounding folds); before session 14 the curvature
  // field (invalid too) ended the retry at 1.56 %. From the same map, shrinking each face by at
  // most 0.7: 1.155 %, valid.
  Sandbox box("milder_step");
  const auto report = report_of(box, quoted(kData + "/couplingdown.obj") + " out.obj --faces 5000 --report r.json --quiet");
  const auto& attempts = report["param"]["attempts"];
  const auto milder = std::find_if(attempts.begin(), attempts.end(), [](const nlohmann::json& a) {
    return a["reason"].get<std::string>().find("the last step gave no valid map") != std::string::npos;
  });
  REQUIRE(milder != attempts.end());
  const auto& m = *milder;
  const auto& before = *(milder - 1);
  INFO("milder: " << m.dump() << "\nbefore: " << before.dump());
  CHECK(m["size_field"] == "error");
  CHECK(m["reason"].get<std::string>().find("at most 0.7") != std::string::npos);
  CHECK(before["size_field"] == "error");
  CHECK(before["valid"] == false);
  // Both from the same map.
  const std::string from = m["reason"].get<std::string>().substr(0, m["reason"].get<std::string>().find(" is "));
  CHECK(before["reason"].get<std::string>().rfind(from + " is ", 0) == 0);
  // Once: no other attempt is a milder step.
  CHECK(std::count_if(attempts.begin(), attempts.end(), [](const nlohmann::json& a) {
          return a["reason"].get<std::string>().find("the last step gave no valid map") != std::string::npos;
        }) == 1);
  CHECK(m["valid"] == true);
  CHECK(m["kept"] == true);
  const double kept = report["distances_percent_of_diagonal"]["hausdorff"].get<double>();
  CHECK(kept == Approx(m["hausdorff"].get<double>()).epsilon(1e-12));
  CHECK(kept < 1.3);  // 1.56 without the milder step
  CHECK(report["topology"]["output"]["euler"] == -16);
  CHECK(std::abs(report["face_count"]["obtained"].get<int>() - 5000) < 0.15 * 5000);
}

TEST_CASE("quadremesh: the spacing is corrected once when the face count misses the request", "[quadremesh][slow]") {
  // elephant_with_holes (106 holes) at 2000 quads, as in the file: its border cells give 2679
  // faces at h from the area; the map at h * sqrt(2679 / 2000) is valid and nearer the request.
  // (--adaptive-size 0: without the size-field retry, which its quads more than 1 % from the input
  // would add. --no-conditioning: the file's own triangles; rounded by conditioning, its
  // calibrated maps validate only since border chain vertices merge with the grid points at them.)
  Sandbox box("calibrate");
  const Run run = box.run(quoted(kData + "/elephant_with_holes.obj") +
                          " out.obj --faces 2000 --report r.json --quiet --adaptive-size 0 --no-conditioning");
  INFO("stderr: " << run.err);
  REQUIRE(run.exit_code == 0);
  const auto report = nlohmann::json::parse(contents(box.dir / "r.json"));
  const auto& attempts = report["param"]["attempts"];
  REQUIRE(attempts.size() == 2);
  CHECK(attempts[0]["valid"] == true);
  CHECK(attempts[0]["faces"].get<int>() > 1.08 * 2000);  // the case this test is about
  CHECK(attempts[1]["calibration"] == true);
  CHECK(report["param"]["h"] == attempts[1]["h"]);
  const int obtained = report["face_count"]["obtained"].get<int>();
  CHECK(obtained == attempts[1]["faces"].get<int>());
  CHECK(std::abs(obtained - 2000) < 0.15 * 2000);
  CHECK(report["topology"]["output"]["euler"] == -110);
  CHECK(run.err.empty());  // a calibration is not a warning
}

TEST_CASE("quadremesh: maps that keep the input's faces are calibrated on the quads they deliver, then retried by their error", "[quadremesh]") {
  // data/helmet.obj (genus 3, 1000 triangles) at 200 quads: its handles are thinner than a quad,
  // no map validates, and the map at h keeps the input's triangles around them; made all quads,
  // those regions give 362 faces for 200 asked. The spacing is corrected for the delivered count
  // (after the all-quads pass), up to three times, from the second on through the last two maps'
  // counts; the
  // calibrated map, more than 1 % from the input, is then redone with the size fields of its error
  // like any other map, extracted the same way.
  Sandbox box("keep-calibrate");
  const auto report = report_of(box, quoted(kData + "/helmet.obj") + " out.obj --faces 200 --report r.json --quiet");
  const auto& attempts = report["param"]["attempts"];
  std::vector<const nlohmann::json*> keeping, calibrated, sized;
  for (const auto& a : attempts) {
    if (a["keeps_input"] != true) continue;
    keeping.push_back(&a);
    if (a["calibration"] == true) calibrated.push_back(&a);
    if (a["size_field"] != "uniform") sized.push_back(&a);
  }
  REQUIRE(keeping.size() >= 3);
  CHECK((*keeping[0])["calibration"] == false);
  REQUIRE(calibrated.size() >= 2);
  REQUIRE(calibrated.size() <= 3);
  CHECK((*calibrated[0])["h"].get<double>() > (*keeping[0])["h"].get<double>());  // wider each round
  for (std::size_t i = 1; i < calibrated.size(); ++i)
    CHECK((*calibrated[i])["h"].get<double>() > (*calibrated[i - 1])["h"].get<double>());
  CHECK(!sized.empty());
  const auto& kept = kept_attempt(attempts);
  CHECK(kept["keeps_input"] == true);
  CHECK(report["distances_percent_of_diagonal"]["hausdorff"].get<double>() <= (*calibrated.back())["hausdorff"].get<double>());
  const int obtained = report["face_count"]["obtained"].get<int>();
  CHECK(report["faces_by_size"]["4"].get<int>() == obtained);
  CHECK(std::abs(obtained - 200) <= 0.15 * 200);
  CHECK(report["topology"]["output"] == report["topology"]["input"]);
}

TEST_CASE("quadremesh: input corners no quad vertex sampled get one (snapping)", "[quadremesh]") {
  // decimated_knight (1000 triangles, 25 % of its edges sharper than 45 degrees) at 1000 quads:
  // the quads' vertices lie on the input but miss its polyhedral corners, which chords cut off
  // (input -> quads 4.55 % of the diagonal without snapping). Vertices moved onto them: 2.14 %.
  Sandbox box("snap");
  const auto report = report_of(box, quoted(kData + "/decimated_knight.obj") + " out.obj --faces 1000 --report r.json --quiet");
  CHECK(report["snapped_vertices"].get<int>() > 0);
  const auto& d = report["distances_percent_of_diagonal"];
  CHECK(d["hausdorff_input_to_quads"].get<double>() < 3.0);
  CHECK(d["hausdorff"].get<double>() < 3.0);
  CHECK(report["topology"]["output"]["euler"] == 2);
  CHECK(report["subdivision"]["valid"] == true);
  const ReadBack out = read_back((box.dir / "out.obj").string());
  CHECK(out.manifold);
  CHECK(out.vertices - out.edges + out.faces == 2);
  // With --no-smoothing the vertices stay where extraction put them (projected): no snapping.
  const Run plain = box.run(quoted(kData + "/decimated_knight.obj") + " plain.obj --faces 1000 --report p.json --quiet --no-smoothing");
  REQUIRE(plain.exit_code == 0);
  const auto unsnapped = nlohmann::json::parse(contents(box.dir / "p.json"));
  CHECK(unsnapped["snapped_vertices"] == 0);
  CHECK(unsnapped["distances_percent_of_diagonal"]["hausdorff_input_to_quads"].get<double>() >
        d["hausdorff_input_to_quads"].get<double>());
}

TEST_CASE("quadremesh: quads more than 1 % from the input are redone with the size field of their error",
          "[quadremesh][slow]") {
  // cheburashka at 5000 quads: the uniform map's placed quads are 2.04 % from the input (a
  // protrusion reached by one quad vertex); the error size field takes them to 1.13 % in one step,
  // 1.05 in two and 0.99 % in three (session 8; 1.15 and 0.97 in two before its stretched quads
  // shrank as a whole). The curvature size field it replaced gave 1.22 %. Since the integer-grid
  // map's stiffening (session 12) the uniform map is 1.21 % away and the error steps reach 0.97 %.
  // --adaptive-size 0 asks for uniform quads only.
  Sandbox box("size_retry");
  const std::string mesh = quoted(kData + "/cheburashka.obj");
  const Run run = box.run(mesh + " out.obj --faces 5000 --report r.json --quiet");
  INFO("stderr: " << run.err);
  REQUIRE(run.exit_code == 0);
  CHECK(run.err.empty());  // a retry is not a warning
  const auto report = nlohmann::json::parse(contents(box.dir / "r.json"));
  const auto& attempts = report["param"]["attempts"];
  REQUIRE(attempts.size() >= 2);
  REQUIRE(attempts.size() <= 7);  // at most six sized maps
  CHECK(attempts[0]["size_field"] == "uniform");
  CHECK(attempts[0]["reason"] == "the requested spacing");
  REQUIRE(attempts[0]["hausdorff"].get<double>() > 1.0);  // the case this test is about
  const double kept = report["distances_percent_of_diagonal"]["hausdorff"].get<double>();
  int kept_count = 0;
  for (std::size_t i = 0; i < attempts.size(); ++i) {
    const auto& a = attempts[i];
    INFO("attempt " << i << ": " << a.dump());
    if (i > 0 && a["size_field"] != "curvature") {  // the curvature field at most once, after an error step not nearer
      CHECK(a["size_field"] == "error");
      const std::string reason = a["reason"];
      CHECK(reason.find("error size field") != std::string::npos);  // its own errors, or with the last step's misses
      CHECK(reason.find(", step " + std::to_string(i)) != std::string::npos);
    }
    if (a["kept"] == true) {
      ++kept_count;
      CHECK(a["hausdorff"].get<double>() == Approx(kept).epsilon(1e-12));
      CHECK(report["param"]["h"] == a["h"]);
    }
    // The kept one is the nearest valid attempt within 15 % of the request.
    if (a["valid"] == true && std::abs(a["faces"].get<int>() - 5000) <= 0.15 * 5000) CHECK(kept <= a["hausdorff"].get<double>());
  }
  CHECK(kept_count == 1);
  CHECK(kept <= 1.1);  // 1.22 with the curvature retry
  CHECK(kept < 0.9 * attempts[0]["hausdorff"].get<double>());
  CHECK(std::abs(report["face_count"]["obtained"].get<int>() - 5000) < 0.15 * 5000);
  CHECK(report["topology"]["output"]["euler"] == 2);
  CHECK(report["quad_metrics"]["flipped_faces"].get<int>() <= 8);  // 6 after three error steps (session 8), 2 after two

  const Run uniform = box.run(mesh + " u.obj --faces 5000 --report u.json --quiet --adaptive-size 0");
  REQUIRE(uniform.exit_code == 0);
  const auto plain = nlohmann::json::parse(contents(box.dir / "u.json"));
  CHECK(plain["param"]["attempts"].size() == 1);
  CHECK(plain["distances_percent_of_diagonal"]["hausdorff"] == attempts[0]["hausdorff"]);
}

TEST_CASE("quadremesh: after an error step that is not nearer, the next takes both maps' errors", "[quadremesh][slow]") {
  // elk (data/elk.obj, 3290 faces, CGAL's data, CC0) at 5000 quads: the uniform map is 1.20 % from
  // the input, its error step 1.83 % (it missed elsewhere); the step on both maps' errors 0.83 %
  // (session 13; before, the curvature size field's 1.64 % ended the retry and the uniform map was kept).
  Sandbox box("both_errors");
  const auto report = report_of(box, quoted(kData + "/elk.obj") + " out.obj --faces 5000 --report r.json --quiet");
  const auto& attempts = report["param"]["attempts"];
  REQUIRE(attempts.size() >= 3);
  REQUIRE(attempts[0]["hausdorff"].get<double>() > 1.0);  // the case this test is about
  REQUIRE(attempts[1]["hausdorff"].get<double>() > attempts[0]["hausdorff"].get<double>());
  const auto& both = attempts[2];
  INFO("attempt 2: " << both.dump());
  CHECK(both["size_field"] == "error");
  CHECK(both["reason"].get<std::string>().find("attempt 0 is") == 0);  // from the nearest, the uniform map
  CHECK(both["reason"].get<std::string>().find("with the last step's misses") != std::string::npos);
  CHECK(both["kept"] == true);
  const double kept = report["distances_percent_of_diagonal"]["hausdorff"].get<double>();
  CHECK(kept < 1.0);
  CHECK(kept == Approx(both["hausdorff"].get<double>()).epsilon(1e-12));
  CHECK(std::abs(report["face_count"]["obtained"].get<int>() - 5000) < 0.15 * 5000);
  CHECK(report["topology"]["output"]["euler"] == 0);
}

TEST_CASE("quadremesh: a poorly integrable field is made again with fewer cancellation stages", "[quadremesh][slow]") {
  // rocker_arm (data/rocker_arm.obj, 20088 faces, alecjacobson/common-3d-test-models, INRIA via
  // AIM@SHAPE) at 5000 quads: the clean-up's five wider cancellation stages leave 4 singularities,
  // a field the integer-grid map integrates poorly (relaxed energy 0.14); the size-field retry ends
  // at 1.05 % (session 14). With three stages: 10 singularities, relaxed energy 0.07, 0.82 %.
  Sandbox box("field_retry");
  const auto report = report_of(box, quoted(kData + "/rocker_arm.obj") + " out.obj --faces 5000 --report r.json --quiet");
  const auto& retry = report["param"]["field_retry"];
  INFO("field_retry: " << retry.dump());
  REQUIRE(retry.is_object());
  CHECK(retry["same_field"] == false);
  const auto& attempts = report["param"]["attempts"];
  const std::size_t first = retry["first_attempt"].get<std::size_t>();
  REQUIRE(first >= 1);
  REQUIRE(first < attempts.size());
  // Made only after the first field's maps all stayed above 1 %.
  for (std::size_t i = 0; i < first; ++i) {
    INFO("attempt " << i << ": " << attempts[i].dump());
    CHECK(attempts[i]["kept"] == false);
    if (attempts[i]["valid"] == true && !attempts[i]["hausdorff"].is_null()) CHECK(attempts[i]["hausdorff"].get<double>() > 1.0);
  }
  CHECK(attempts[first]["reason"].get<std::string>().find("the field integrates poorly") != std::string::npos);
  CHECK(attempts[first]["size_field"] == "uniform");
  // Two stages fewer than the first clean-up accepted (all five), which the kept field's report shows.
  CHECK(retry["cancel_stages"] == 3);
  CHECK(report["field"]["auto"]["cancel_stages_accepted"].get<int>() <= 3);
  CHECK(retry["energy_relaxed"].get<double>() < 0.1);
  CHECK(retry["kept"] == true);
  CHECK(retry["singularities"] == report["singularities"].size());
  CHECK(report["singularities"].size() > 4);
  const double kept = report["distances_percent_of_diagonal"]["hausdorff"].get<double>();
  CHECK(kept < 1.0);
  int kept_count = 0;
  for (std::size_t i = first; i < attempts.size(); ++i)
    if (attempts[i]["kept"] == true) {
      ++kept_count;
      CHECK(attempts[i]["hausdorff"].get<double>() == Approx(kept).epsilon(1e-12));
    }
  CHECK(kept_count == 1);
  CHECK(std::abs(report["face_count"]["obtained"].get<int>() - 5000) < 0.15 * 5000);
  CHECK(report["topology"]["output"]["euler"] == 0);
  CHECK(report["irregular_vertices"]["interior"].get<int>() <= 2 * int(report["singularities"].size()));
  bool timed = false;
  for (const auto& t : report["stage_times"]) timed = timed || t["stage"] == "field_retry";
  CHECK(timed);

  // With a constraints file (here edits that change nothing) the field is not made again: edits
  // name singularities of the first clean-up's choice.
  std::ofstream(box.dir / "edits.json") << R"({"auto": true, "N": 4})";
  const auto edited = report_of(box, quoted(kData + "/rocker_arm.obj") +
                                         " out.obj --faces 5000 --constraints edits.json --report r.json --quiet");
  CHECK(edited["param"]["field_retry"].is_null());
  CHECK(edited["singularities"].size() == 4);
  CHECK(edited["param"]["attempts"].size() == first);
}

TEST_CASE("quadremesh: cones the map merges, kept for principal matching's sake, give way to the design's own set", "[quadremesh][slow]") {
  // suzanne at 5000 quads: the clean-up restores cancelled clusters wherever principal matching of
  // the triangles' vectors reads singularities beside them, and 82 singularities come out, many
  // pairs closer than a quad; the map merges them in its singular regions: 64 irregular vertices.
  // Made again with the design's own set (43), the map has 44, as near the input, and the report
  // says where principal matching disagrees.
  Sandbox box("merged_cones");
  const auto report = report_of(box, quoted(kData + "/suzanne.obj") + " out.obj --faces 5000 --report r.json --quiet");
  const auto& retry = report["param"]["merged_retry"];
  REQUIRE(retry.is_object());
  const int before = retry["singularities_before"], irregular_before = retry["irregular_before"];
  CHECK(irregular_before + std::max(4.0, 0.1 * before) < before);
  CHECK(retry["same_field"] == false);
  CHECK(retry["kept"] == true);
  const int cones = int(report["singularities"].size());
  CHECK(cones == retry["singularities"].get<int>());
  CHECK(cones < before);
  const int irregular = report["irregular_vertices"]["interior"];
  CHECK(std::abs(irregular - cones) < std::abs(irregular_before - before));
  const auto& automatic = report["field"]["auto"];
  CHECK(automatic["restored_clusters"] == 0);
  CHECK(automatic["principal_matching_agrees"] == false);
  CHECK(!automatic["principal_matching_differs_at"].empty());
  const auto& attempts = report["param"]["attempts"];
  int kept = -1;
  for (std::size_t i = 0; i < attempts.size(); ++i)
    if (attempts[i]["kept"] == true) kept = int(i);
  CHECK(kept >= retry["first_attempt"].get<int>());  // one of the retried field's maps
  CHECK(report["distances_percent_of_diagonal"]["hausdorff"].get<double>() <= 1.0);
  CHECK(report["faces_by_size"].size() == 1);  // all quads
  CHECK(report["topology"]["output"] == report["topology"]["input"]);
}

TEST_CASE("quadremesh: a field that admits no seamless grid is made again before PGP is kept", "[quadremesh][slow]") {
  // data/knot.off (CGAL's demo data, Debian libcgal-demo 5.5.1; a knotted tube, genus 1) at 2000
  // quads: the automatic field has no singularity and no seamless grid integrates it (relaxed
  // energy 0.41); PGP's quads validate with dislocations (229 irregular vertices for none). The
  // field made again with fewer cancellation stages has singularities, and its integer-grid map
  // is kept: irregular vertices about its singularities.
  Sandbox box("not_integrable");
  const auto report = report_of(box, quoted(kData + "/knot.off") + " out.obj --faces 2000 --report r.json --quiet");
  const auto& attempts = attempts_igm_failed_then_pgp(report);
  CHECK(attempts[0]["failure"].get<std::string>().find("admits no seamless grid") != std::string::npos);
  CHECK(attempts[1]["valid"] == true);
  CHECK(attempts[1]["kept"] == false);
  const auto& retry = report["param"]["field_retry"];
  REQUIRE(retry.is_object());
  CHECK(retry["kept"] == true);
  CHECK(report["param"]["method"] == "igm");
  const int irregular = report["irregular_vertices"]["interior"].get<int>();
  const int singularities = static_cast<int>(report["singularities"].size());
  CHECK(singularities > 0);
  CHECK(irregular <= singularities + 4);
  CHECK(report["distances_percent_of_diagonal"]["hausdorff"].get<double>() < 1.0);
  CHECK(report["topology"]["output"] == report["topology"]["input"]);
}

TEST_CASE("quadremesh: stretched quads shrink as a whole in the error size field", "[quadremesh][slow]") {
  // oblong_misoriented at 5000 quads: the uniform map's quads 1.5-2.6 h long at the corners of its
  // top are 1.75 % from the input at their middle; with their error given to their whole footprint
  // one error step takes them to 0.95 % (session 8; before, three maps stayed at 1.75-1.86 %).
  Sandbox box("stretched");
  const auto report = report_of(box, quoted(kData + "/oblong_misoriented.obj") + " out.obj --faces 5000 --report r.json --quiet");
  const auto& attempts = report["param"]["attempts"];
  REQUIRE(attempts[0]["hausdorff"].get<double>() > 1.5);  // the case this test is about
  CHECK(report["distances_percent_of_diagonal"]["hausdorff"].get<double>() < 1.0);
  CHECK(std::abs(report["face_count"]["obtained"].get<int>() - 5000) < 0.08 * 5000);
  CHECK(report["faces_by_size"].size() == 1);  // quads only
}

TEST_CASE("quadremesh: quads placed on a rounded input stay near the file's facets", "[quadremesh][slow]") {
  // suzanne (968 faces) is rounded onto the Phong surface of its facets, which rises 1 h = 1.3 %
  // of the diagonal above them at its eyes; placed there, its quads were 1.29 % from the file.
  Sandbox box("rounded");
  const Run rounded = box.run(quoted(kData + "/suzanne.obj") + " s.obj --faces 5000 --report s.json --quiet");
  REQUIRE(rounded.exit_code == 0);
  const auto s = nlohmann::json::parse(contents(box.dir / "s.json"));
  CHECK(s["conditioning"]["changes"].dump().find("folds_smoothed") != std::string::npos);
  CHECK(s["distances_percent_of_diagonal"]["hausdorff"].get<double>() < 1.0);
}

TEST_CASE("quadremesh: every output face a quad; --keep-polygons keeps the odd faces", "[quadremesh]") {
  // nefertiti_disk (a disk) at 1000 quads: the kept map leaves 4 triangles at dislocations, which
  // the all-quads pass pairs by dual paths (or to the border) and cuts into quads.
  REQUIRE(fs::exists(kProgram));
  Sandbox box("all_quads");
  const std::string mesh = quoted(kData + "/nefertiti_disk.obj");
  const Run kept = box.run(mesh + " k.obj --faces 1000 --keep-polygons --report k.json --quiet");
  const Run quads = box.run(mesh + " q.obj --faces 1000 --report q.json --quiet");
  REQUIRE(kept.exit_code == 0);
  REQUIRE(quads.exit_code == 0);
  const auto k = nlohmann::json::parse(contents(box.dir / "k.json"));
  const auto q = nlohmann::json::parse(contents(box.dir / "q.json"));
  REQUIRE(k["faces_by_size"].size() > 1);  // the case this test is about
  CHECK(k["all_quads"].is_null());
  CHECK(q["faces_by_size"].size() == 1);
  CHECK(q["faces_by_size"]["4"].get<int>() == q["face_count"]["obtained"].get<int>());
  CHECK(q["all_quads"]["odd_faces"].get<int>() > 0);
  CHECK(q["all_quads"]["left"].get<int>() == 0);
  const ReadBack out = read_back(box / "q.obj");
  CHECK(out.manifold);
  CHECK(out.faces == out.faces_in_file);
  CHECK(out.quads == out.faces);
  CHECK(out.vertices - out.edges + out.faces == 1);
  CHECK(q["topology"]["output"] == k["topology"]["output"]);  // chi, genus, borders, components
  CHECK(q["distances_percent_of_diagonal"]["hausdorff"].get<double>() < 1.0);
  CHECK(q["subdivision"]["valid"] == true);
  // The untangling pass runs after it and never leaves more turned faces than it found.
  CHECK(q["untangle"]["flipped_after"].get<int>() <= q["untangle"]["flipped_before"].get<int>());
  CHECK(q["untangle"]["flipped_after"] == q["quad_metrics"]["flipped_faces"]);
}

TEST_CASE("quadremesh: --min-component sets which small components are dropped", "[quadremesh]") {
  // specks.obj: a unit square, a closed tetrahedron of area 0.095 and a zero-area triangle. At
  // h = 0.1 the tetrahedron has room for 9.5 quads: kept at the default bar (6), dropped at 20.
  Sandbox box("min_component");
  const std::string specks = quoted(std::string(QR_TESTS_DIR) + "/bad_inputs/specks.obj");
  auto dropped_and_components = [&](const std::string& option) {
    const Run run = box.run(specks + " out.obj --edge-length 0.1 --report r.json --quiet" + option);
    INFO("stderr: " << run.err);
    REQUIRE(run.exit_code == 0);
    const auto report = nlohmann::json::parse(contents(box.dir / "r.json"));
    int dropped = 0;
    for (const auto& change : report["conditioning"]["changes"])
      if (change["key"] == "small_components_dropped") dropped += change["count"].get<int>();
    return std::pair(dropped, report["topology"]["output"]["components"].get<int>());
  };
  CHECK(dropped_and_components("") == std::pair(0, 2));
  CHECK(dropped_and_components(" --min-component 20") == std::pair(1, 1));
  CHECK(dropped_and_components(" --min-component 0") == std::pair(0, 2));
  CHECK(box.run(specks + " out.obj --min-component -1").exit_code == 2);
}

TEST_CASE("quadremesh: the automatic field's options are nsymfield --auto's", "[quadremesh]") {
  // spot_lowres at 500 quads: 29 singularities by default (5 wider cancellation stages); without
  // cancellation 57, the smooth field's own (less the clusters it restores); the smoothest field
  // (no curvature alignment) 15; with the curvature spread over h (not by default here) 9.
  Sandbox box("field_options");
  const std::string mesh = quoted(kData + "/spot_lowres.obj") + " out.obj --faces 500 --report r.json --quiet";
  const auto by_default = report_of(box, mesh);
  const auto uncancelled = report_of(box, mesh + " --cancel-distance 0 --cancel-tolerance 0");
  const auto smoothest = report_of(box, mesh + " --alignment-weight 0");
  const auto spread = report_of(box, mesh + " --curvature-spread 1");
  CHECK(by_default["options"]["curvature_spread"] == 0.0);
  CHECK(by_default["field"]["auto"]["curvature_spread"]["length"] == 0.0);
  CHECK(spread["options"]["curvature_spread"] == 1.0);
  CHECK(spread["field"]["auto"]["curvature_spread"]["length"].get<double>() > 0);
  CHECK(spread["singularities"].size() + 10 < by_default["singularities"].size());
  CHECK(by_default["options"]["cancel_distance"] == 2.0);
  CHECK(uncancelled["options"]["cancel_distance"] == 0.0);
  CHECK(uncancelled["options"]["cancel_tolerance"] == 0.0);
  CHECK(smoothest["options"]["alignment_weight"] == 0.0);
  CHECK(by_default["field"]["auto"]["cancel_stages_accepted"].get<int>() > 0);
  CHECK(uncancelled["field"]["auto"]["cancel_stages_accepted"] == 0);
  CHECK(uncancelled["singularities"].size() > by_default["singularities"].size() + 10);
  CHECK(smoothest["singularities"].size() != by_default["singularities"].size());
  CHECK(box.run(mesh + " --cancel-distance -1").exit_code == 2);
}

TEST_CASE("quadremesh: same input and options give the same bytes; --quiet", "[quadremesh]") {
  REQUIRE(fs::exists(kProgram));
  Sandbox box("determinism");
  const std::string mesh = quoted(kData + "/torus.obj");
  const Run first = box.run(mesh + " a.obj --faces 400 --quiet");
  const Run second = box.run(mesh + " b.off --faces 400 --quiet");
  const Run third = box.run(mesh + " c.obj --faces 400 --quiet");
  REQUIRE(first.exit_code == 0);
  REQUIRE(second.exit_code == 0);
  REQUIRE(third.exit_code == 0);
  CHECK(first.err.empty());  // 400 quads: h above 2 mesh edges, no warning
  CHECK(contents(box.dir / "a.obj") == contents(box.dir / "c.obj"));
  // ... whatever BLAS thread count the machine would give (a single OpenBLAS thread rounded the
  // torus's coordinates differently before the count was fixed).
  ::setenv("OPENBLAS_NUM_THREADS", "1", 1);
  const Run one_thread = box.run(mesh + " d.obj --faces 400 --quiet");
  ::unsetenv("OPENBLAS_NUM_THREADS");
  REQUIRE(one_thread.exit_code == 0);
  CHECK(contents(box.dir / "a.obj") == contents(box.dir / "d.obj"));
  // ... and whether OpenBLAS's idle worker sleeps at once (the program runs itself again with the
  // shortest timeout, cli_common.h) or spins for the library's default 2^28 cycles.
  ::setenv("OPENBLAS_THREAD_TIMEOUT", "28", 1);
  const Run spinning = box.run(mesh + " e.obj --faces 400 --quiet");
  ::unsetenv("OPENBLAS_THREAD_TIMEOUT");
  REQUIRE(spinning.exit_code == 0);
  CHECK(contents(box.dir / "a.obj") == contents(box.dir / "e.obj"));
  CHECK(contents(box.dir / "a.obj").size() > 1000);
  CHECK(contents(box.dir / "b.off").rfind("OFF", 0) == 0);
}

TEST_CASE("quadremesh: bad input is one line, exit 1, nothing written", "[quadremesh]") {
  REQUIRE(fs::exists(kProgram));
  Sandbox box("errors");
  const std::string torus = kData + "/torus.obj";
  fs::copy_file(torus, box.dir / "in.obj");
  const std::string original = contents(box.dir / "in.obj");
  fs::create_symlink(box.dir / "in.obj", box.dir / "link.obj");

  check_fails(box.run("missing.obj out.obj --quiet"), "missing.obj");
  // The input as output, directly, through ./, an absolute path or a symlink: refused before any work.
  check_fails(box.run("in.obj in.obj --quiet"), "in.obj");
  check_fails(box.run("in.obj ./in.obj"), "input");
  check_fails(box.run("in.obj " + quoted(box / "in.obj")), "input");
  check_fails(box.run("link.obj in.obj"), "input");
  check_fails(box.run("in.obj link.obj"), "input");
  check_fails(box.run("in.obj out.obj --report in.obj"), "input");
  CHECK(contents(box.dir / "in.obj") == original);
  // Missing output directory, for the mesh and for the other outputs.
  check_fails(box.run("in.obj no/dir/out.obj"), "no/dir/out.obj");
  check_fails(box.run("in.obj out.obj --report no/dir/r.json"), "no/dir/r.json");
  check_fails(box.run("in.obj out.stl"), "out.stl");
  check_fails(box.run("in.obj out.obj --report out.obj"), "out.obj");
  // A bad constraints file, and one for another N.
  std::ofstream(box.dir / "bad.json") << R"({"auto": true, "add": [{"vertex": 99999999, "index": "1/4"}]})";
  check_fails(box.run("in.obj out.obj --quiet --constraints bad.json"), "bad.json");
  std::ofstream(box.dir / "n2.json") << R"({"N": 2, "singularities": []})";
  check_fails(box.run("in.obj out.obj --quiet --constraints n2.json"), "N = 4");
  check_fails(box.run("in.obj out.obj --quiet --constraints none.json"), "none.json");
  // Without --quiet the error is still one line after the progress lines.
  const Run loud = box.run("in.obj out.obj --constraints bad.json");
  CHECK(loud.exit_code == 1);
  CHECK(loud.err.find("[quadremesh] ") == 0);  // progress lines first (conditioning, load, ...)
  CHECK(loud.err.find("\nquadremesh: ") != std::string::npos);

  CHECK(box.files() == std::vector<std::string>{"bad.json", "in.obj", "link.obj", "n2.json"});
}

TEST_CASE("quadremesh: usage errors exit 2, --help exits 0", "[quadremesh]") {
  REQUIRE(fs::exists(kProgram));
  Sandbox box("usage");
  const std::string torus = quoted(kData + "/torus.obj");
  check_fails(box.run(""), "INPUT", 2);
  check_fails(box.run(torus), "OUTPUT", 2);
  check_fails(box.run(torus + " o.obj --faces 0"), "", 2);
  check_fails(box.run(torus + " o.obj --edge-length -1"), "", 2);
  check_fails(box.run(torus + " o.obj --faces 100 --edge-length 0.1"), "", 2);
  check_fails(box.run(torus + " o.obj --levels 9"), "", 2);
  check_fails(box.run(torus + " o.obj --frobnicate"), "--frobnicate", 2);
  const Run help = box.run("--help");
  CHECK(help.exit_code == 0);
  for (const char* option : {"--faces", "default 2000", "--edge-length", "--constraints", "--feature-angle",
                             "--fill-holes", "--alignment-weight", "--cancel-distance", "--cancel-tolerance",
                             "--curvature-spread", "--free-loops", "--preview", "--levels", "--report", "--param-obj",
                             "--glyphs", "--no-smoothing", "--quiet", "OpenSubdiv"})
    CHECK(help.out.find(option) != std::string::npos);
  CHECK(box.files().empty());
}
