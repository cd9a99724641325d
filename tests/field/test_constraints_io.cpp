// Constraints JSON: the accepted forms, snapping positions to vertices and faces, and that every
// malformed entry is refused with one line naming the file and the entry.
#include "field/constraints_io.h"
#include "tests/shapes.h"

#include <catch2/catch.hpp>

#include <sstream>

namespace {

using qr::InputError;

const qr::TriMesh& grid() {  // 4 x 4 quads on [0, 4]^2: vertex (i, j) = 5 j + i, 32 faces
  static const qr::TriMesh mesh = qr::make_grid(4, 4, 4.0, 4.0);
  return mesh;
}

qr::DesignConstraints parse(const std::string& text, int N = 4, bool forced = false) {
  return qr::parse_constraints(text, "c.json", grid(), N, forced);
}

// The message parse() throws for `text`; fails the test when it does not throw.
std::string error_of(const std::string& text, int N = 4, bool forced = false) {
  try {
    parse(text, N, forced);
  } catch (const InputError& e) {
    return e.what();
  }
  FAIL("no InputError for " << text);
  return "";
}

// Every message is one line starting with the source name and containing `part`.
void check_error(const std::string& text, const std::string& part) {
  const std::string message = error_of(text);
  INFO(message);
  CHECK(message.rfind("c.json: ", 0) == 0);
  CHECK(message.find('\n') == std::string::npos);
  CHECK(message.find(part) != std::string::npos);
}

}  // namespace

TEST_CASE("parse_index accepts k/N fractions, integers and numbers", "[constraints_io]") {
  CHECK(qr::parse_index("1/4", 4, "x") == 1);
  CHECK(qr::parse_index("-1/4", 4, "x") == -1);
  CHECK(qr::parse_index("1/2", 4, "x") == 2);  // 1/2 == 2/4
  CHECK(qr::parse_index("-3/6", 4, "x") == -2);
  CHECK(qr::parse_index("1", 4, "x") == 4);
  CHECK(qr::parse_index("-2", 6, "x") == -12);
  CHECK(qr::parse_index("0", 4, "x") == 0);
  CHECK(qr::parse_index(" +1/4 ", 4, "x") == 1);
  CHECK(qr::parse_index("0.25", 4, "x") == 1);
  CHECK(qr::parse_index("1/3", 6, "x") == 2);
  CHECK(qr::parse_index("1/2", 2, "x") == 1);
}

TEST_CASE("parse_index refuses what is not a multiple of 1/N", "[constraints_io]") {
  for (const char* bad : {"123456789012345", "1/3", "1/8", "0.3", "1/0", "1/-4", "abc", "", "1/", "/4", "1/4/2", "1.5/4", "nan", "inf"}) {
    INFO(bad);
    CHECK_THROWS_AS(qr::parse_index(bad, 4, "c.json: singularities[0].index"), InputError);
  }
  CHECK_THROWS_WITH(qr::parse_index("1/3", 4, "c.json: singularities[0].index"),
                    "c.json: singularities[0].index: index \"1/3\" is not a multiple of 1/4");
}

TEST_CASE("a full constraints file is read entry by entry", "[constraints_io]") {
  const auto c = parse(R"({"N": 4,
      "singularities": [{"vertex": 6, "index": "1/4"}, {"vertex": 8, "index": -0.25}, {"vertex": 12, "index": "1/2"}],
      "directions": [{"face": 3, "direction": [1, 0, 0]}, {"face": 5, "direction": [0, 2, 0.5]}],
      "remainder_vertex": 18})");
  CHECK(c.N == 4);
  REQUIRE(c.singularities.size() == 3);
  CHECK(c.singularities[0].vertex == 6);
  CHECK(c.singularities[0].numerator == 1);
  CHECK(c.singularities[1].vertex == 8);
  CHECK(c.singularities[1].numerator == -1);
  CHECK(c.singularities[2].numerator == 2);
  REQUIRE(c.directions.size() == 2);
  CHECK(c.directions[0].face == 3);
  CHECK(c.directions[0].direction == qr::Vec3(1, 0, 0));
  CHECK(c.directions[1].face == 5);
  CHECK(c.remainder_vertices == std::vector<int>{18});
}

TEST_CASE("N: the file's wins over the default, the forced one over the file's", "[constraints_io]") {
  CHECK(parse(R"({"N": 6})").N == 6);
  CHECK(parse("{}", 2).N == 2);
  CHECK(parse(R"({"N": 6})", 4, true).N == 4);
  // Indices are read against the N in force.
  CHECK(parse(R"({"N": 2, "singularities": [{"vertex": 6, "index": "1/2"}]})").singularities[0].numerator == 1);
  CHECK_THROWS_AS(parse(R"({"N": 2, "singularities": [{"vertex": 6, "index": "1/4"}]})"), InputError);
  CHECK(error_of("{}", 13).find("not in 1..12") != std::string::npos);
}

TEST_CASE("remainder vertices come as one number or a list", "[constraints_io]") {
  CHECK(parse(R"({"remainder_vertices": [3, 7]})").remainder_vertices == std::vector<int>{3, 7});
  CHECK(parse(R"({"remainder_vertex": 2, "remainder_vertices": [3]})").remainder_vertices == std::vector<int>{2, 3});
}

TEST_CASE("positions snap to the nearest surface vertex and the face under the closest point", "[constraints_io]") {
  // Above the grid near vertex (1, 2) = 11; above the centre of quad (2, 1), whose first triangle
  // (a, b, c) = (7, 8, 13) is face 2 * (4 * 1 + 2) = 12.
  const auto c = parse(R"({"singularities": [{"position": [1.1, 1.8, 0.7], "index": "1/4"}],
                           "directions": [{"position": [2.8, 1.2, -0.3], "direction": [0, 1, 0]}]})");
  REQUIRE(c.singularities.size() == 1);
  CHECK(c.singularities[0].vertex == 11);
  REQUIRE(c.directions.size() == 1);
  CHECK(c.directions[0].face == 12);

  // On a closed sphere, points off the surface at every vertex snap back to that vertex.
  const qr::TriMesh sphere = qr::make_sphere(2);
  for (int v = 0; v < static_cast<int>(sphere.n_vertices()); v += 17) {
    const qr::Vec3 p = sphere.point(sphere.vertex_handle(v)) * 1.02;
    const std::string text = R"({"singularities": [{"position": [)" + std::to_string(p[0]) + "," +
                             std::to_string(p[1]) + "," + std::to_string(p[2]) + R"(], "index": 0.25}]})";
    CHECK(qr::parse_constraints(text, "s.json", sphere, 4).singularities.at(0).vertex == v);
  }
  // The face under a face's centroid, lifted along its normal, is that face.
  for (const auto f : sphere.faces()) {
    if (f.idx() % 29) continue;
    const qr::Vec3 p = sphere.calc_face_centroid(f) + 0.01 * sphere.calc_face_normal(f);
    const std::string text = R"({"directions": [{"position": [)" + std::to_string(p[0]) + "," +
                             std::to_string(p[1]) + "," + std::to_string(p[2]) + R"(], "direction": [1, 2, 3]}]})";
    CHECK(qr::parse_constraints(text, "s.json", sphere, 4).directions.at(0).face == f.idx());
  }
}

TEST_CASE("positions on a data mesh snap to the vertex and face they are at", "[constraints_io]") {
  const qr::TriMesh torus = qr::load_mesh(QR_DATA_DIR "/torus.obj");
  std::string singular, directions;
  std::vector<int> vertices, faces;
  auto coordinates = [](const qr::Vec3& p) {
    std::ostringstream text;
    text.precision(17);
    text << "[" << p[0] << ", " << p[1] << ", " << p[2] << "]";
    return text.str();
  };
  for (int v = 5; v < static_cast<int>(torus.n_vertices()); v += 211) {
    // Slightly off the surface along the normal, as a click in a viewer would be.
    const auto vh = torus.vertex_handle(v);
    qr::Vec3 normal(0, 0, 0);  // (calc_vertex_normal needs the face normal property)
    for (const auto f : torus.vf_range(vh)) normal += torus.calc_face_normal(f);
    const qr::Vec3 p = torus.point(vh) + 1e-3 * normal.normalized();
    singular += std::string(singular.empty() ? "" : ", ") + R"({"position": )" + coordinates(p) + R"(, "index": 0})";
    vertices.push_back(v);
  }
  for (int f = 3; f < static_cast<int>(torus.n_faces()); f += 397) {
    const auto fh = torus.face_handle(f);
    const qr::Vec3 p = torus.calc_face_centroid(fh) - 1e-3 * torus.calc_face_normal(fh);
    directions += std::string(directions.empty() ? "" : ", ") + R"({"position": )" + coordinates(p) +
                  R"(, "direction": [0.3, 0.4, 0.5]})";
    faces.push_back(f);
  }
  const auto c = qr::parse_constraints(R"({"singularities": [)" + singular + R"(], "directions": [)" + directions + "]}",
                                       "torus.json", torus, 4);
  REQUIRE(c.singularities.size() == vertices.size());
  for (std::size_t i = 0; i < vertices.size(); ++i) CHECK(c.singularities[i].vertex == vertices[i]);
  REQUIRE(c.directions.size() == faces.size());
  for (std::size_t i = 0; i < faces.size(); ++i) CHECK(c.directions[i].face == faces[i]);
}

TEST_CASE("malformed JSON names the byte", "[constraints_io]") {
  check_error(R"({"N": 4,, })", "malformed JSON at byte 9");
  check_error("", "malformed JSON");
  check_error(R"({"directions": [{"face": 1, "direction": [1e999, 0, 0]}]})", "malformed JSON");
}

TEST_CASE("wrong types are refused", "[constraints_io]") {
  check_error("[1, 2]", "expected an object");
  check_error(R"({"N": "4"})", "N: expected an integer");
  check_error(R"({"N": 4.5})", "N: expected an integer");
  check_error(R"({"singularities": {"vertex": 1}})", "singularities: expected an array");
  check_error(R"({"singularities": [3]})", "singularities[0]: expected an object");
  check_error(R"({"singularities": [{"vertex": "3", "index": "1/4"}]})", "singularities[0].vertex: expected an integer");
  check_error(R"({"singularities": [{"vertex": 3.0, "index": "1/4"}]})", "singularities[0].vertex: expected an integer");
  check_error(R"({"singularities": [{"vertex": 6, "index": [1]}]})", "singularities[0].index: expected a fraction");
  check_error(R"({"singularities": [{"position": [1, 2], "index": 1}]})", "position: expected an array of 3 numbers");
  check_error(R"({"singularities": [{"position": [null, 0, 0], "index": 1}]})", "position: expected an array of 3 numbers");
  check_error(R"({"directions": [{"face": 1, "direction": "x"}]})", "directions[0].direction: expected an array");
  check_error(R"({"remainder_vertices": 3})", "remainder_vertices: expected an array");
}

TEST_CASE("unknown keys are named", "[constraints_io]") {
  check_error(R"({"N": 4, "singularity": []})", "unknown key \"singularity\"");
  check_error(R"({"singularities": [{"vertex": 6, "index": "1/4", "weight": 2}]})",
              "singularities[0]: unknown key \"weight\"");
  check_error(R"({"directions": [{"face": 2, "dir": [1, 0, 0]}]})", "directions[0]: unknown key \"dir\"");
}

TEST_CASE("missing or doubled locations and values are refused", "[constraints_io]") {
  check_error(R"({"singularities": [{"index": "1/4"}]})", "singularities[0]: missing \"vertex\" or \"position\"");
  check_error(R"({"singularities": [{"vertex": 6, "position": [0, 0, 0], "index": "1/4"}]})", "give only one of");
  check_error(R"({"singularities": [{"vertex": 6}]})", "singularities[0]: missing \"index\"");
  check_error(R"({"directions": [{"face": 2}]})", "directions[0]: missing \"direction\"");
}

TEST_CASE("unknown vertices and faces are refused", "[constraints_io]") {
  check_error(R"({"singularities": [{"vertex": 25, "index": "1/4"}]})", "vertex 25 does not exist (the mesh has 25");
  check_error(R"({"singularities": [{"vertex": -1, "index": "1/4"}]})", "vertex -1 does not exist");
  check_error(R"({"directions": [{"face": 32, "direction": [1, 0, 0]}]})", "face 32 does not exist (the mesh has 32");
  check_error(R"({"remainder_vertex": 99})", "remainder_vertex: vertex 99 does not exist");
}

TEST_CASE("indices must be multiples of 1/N", "[constraints_io]") {
  check_error(R"({"singularities": [{"vertex": 6, "index": "1/3"}]})",
              "singularities[0].index: index \"1/3\" is not a multiple of 1/4");
  check_error(R"({"singularities": [{"vertex": 6, "index": 0.1}]})", "is not a multiple of 1/4");
}

TEST_CASE("directions must be non-zero and not normal to their face", "[constraints_io]") {
  check_error(R"({"directions": [{"face": 2, "direction": [0, 0, 0]}]})", "directions[0].direction: the direction is the zero vector");
  check_error(R"({"directions": [{"face": 2, "direction": [0, 0, 3]}]})", "the direction is normal to face 2");
}

TEST_CASE("nothing may be constrained twice", "[constraints_io]") {
  check_error(R"({"directions": [{"face": 12, "direction": [1, 0, 0]}, {"position": [2.8, 1.2, 0], "direction": [0, 1, 0]}]})",
              "directions[1]: face 12 is already constrained by directions[0]");
  check_error(R"({"singularities": [{"vertex": 11, "index": "1/4"}, {"position": [1.1, 1.8, 0], "index": "-1/4"}]})",
              "singularities[1]: vertex 11 already has a singularity (from singularities[0])");
  check_error(R"({"singularities": [{"vertex": 11, "index": "1/4"}], "remainder_vertex": 11})",
              "remainder_vertex: vertex 11 has a prescribed singularity");
  check_error(R"({"remainder_vertices": [3, 3]})", "remainder_vertices[1]: vertex 3 is listed twice");
}

TEST_CASE("N must be in 1..12", "[constraints_io]") {
  check_error(R"({"N": 0})", "N = 0 is not in 1..12");
  check_error(R"({"N": 13})", "N = 13 is not in 1..12");
  CHECK(parse(R"({"N": 12})").N == 12);
  CHECK(parse(R"({"N": 1, "singularities": [{"vertex": 6, "index": 1}]})").singularities[0].numerator == 1);
}

TEST_CASE("read_constraints names a missing file", "[constraints_io]") {
  CHECK_THROWS_WITH(qr::read_constraints("/nonexistent/c.json", grid(), 4),
                    "/nonexistent/c.json: cannot open the constraints file");
  CHECK_THROWS_WITH(qr::read_constraints(QR_DATA_DIR, grid(), 4), QR_DATA_DIR ": is a directory, not a constraints file");
}
