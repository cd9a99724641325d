// load_mesh: what it accepts (file order kept, polygons triangulated) and what it refuses, with a
// one-line message naming the file and the problem. The hand-written corpus is tests/bad_inputs/.
#include "field/mesh.h"
#include <catch2/catch.hpp>
#include <algorithm>
#include <fstream>
#include <string>
#include <vector>

namespace {

std::string bad_input(const std::string& name) { return std::string(QR_TESTS_DIR) + "/bad_inputs/" + name; }
std::string data(const std::string& name) { return std::string(QR_DATA_DIR) + "/" + name; }

// The message load_mesh refuses `path` with; fails the test if it loads.
std::string refusal(const std::string& path, const qr::LoadOptions& options = {}) {
  try {
    qr::load_mesh(path, options);
  } catch (const qr::InputError& e) {
    const std::string message = e.what();
    CHECK(message.rfind(path + ": ", 0) == 0);        // names the file first
    CHECK(message.find('\n') == std::string::npos);  // one line
    return message;
  }
  FAIL("loaded " << path << " without complaint");
  return {};
}

// Counts `v` and `f` statements of an OBJ file.
std::pair<int, int> obj_counts(const std::string& path) {
  std::ifstream in(path);
  int v = 0, f = 0;
  for (std::string line; std::getline(in, line);) {
    v += line.rfind("v ", 0) == 0;
    f += line.rfind("f ", 0) == 0;
  }
  return {v, f};
}

bool closed(const qr::TriMesh& mesh) {
  for (auto h : mesh.halfedges())
    if (mesh.is_boundary(h)) return false;
  return true;
}

using Catch::Matchers::Contains;

}  // namespace

TEST_CASE("inputs over the size limit are refused, not loaded", "[mesh_io]") {
  qr::LoadOptions small;
  small.max_faces = 100;
  CHECK_THAT(refusal(data("torus.obj"), small), Contains("4608 faces is more than the limit of 100 faces"));
}

TEST_CASE("missing, unreadable and unknown files are refused", "[mesh_io]") {
  CHECK_THAT(refusal(bad_input("no_such_file.obj")), Contains("no such file"));
  CHECK_THAT(refusal(bad_input("")), Contains("is a directory"));
  CHECK_THAT(refusal(bad_input("mesh.xyz")), Contains("unknown mesh format '.xyz'"));
  CHECK_THAT(refusal(bad_input("garbage.obj")), Contains("not a text file"));
  CHECK_THAT(refusal(bad_input("garbage.off")), Contains("not a text file"));
  CHECK_THAT(refusal(bad_input("garbage.stl")), Contains("not an STL file"));
  CHECK_THAT(refusal(bad_input("garbage.ply")), Contains("cannot read as PLY"));
  CHECK_THAT(refusal(bad_input("truncated.off")), Contains("file ends after 2 of 4 faces"));
  CHECK_THAT(refusal(bad_input("ply_binary_no_end_header.ply")), Contains("PLY header has no end_header"));  // once a hang
  // Once a heap corruption in OpenMesh's reader (found by fuzzing).
  CHECK_THAT(refusal(bad_input("ply_binary_unknown_type.ply")),
             Contains("cannot read as PLY (header line 8: not 'property TYPE NAME' with a known TYPE)"));
  CHECK_THAT(refusal(bad_input("truncated.ply")), Contains("cannot read face 0 (file ends early"));
  // Once a hang (9e18 instances of an element that takes no numbers).
  CHECK_THAT(refusal(bad_input("ply_element_without_properties.ply")),
             Contains("PLY element 'junk' has no properties"));
  // Once undefined behaviour (casting 1e300 or -3 to an index or a count).
  CHECK_THAT(refusal(bad_input("ply_huge_index.ply")), Contains("cannot read face 0 (1e+300 is not a vertex number)"));
  CHECK_THAT(refusal(bad_input("ply_negative_list_size.ply")),
             Contains("cannot read the list size of face 0 (-3 is not a list size)"));
  CHECK_THAT(refusal(bad_input("bad_number.obj")), Contains("line 2: cannot read the coordinates of vertex 1"));
}

TEST_CASE("meshes without faces are refused", "[mesh_io]") {
  CHECK_THAT(refusal(bad_input("empty.obj")), Contains("empty mesh: no faces (0 vertices)"));
  CHECK_THAT(refusal(bad_input("only_vertices.obj")), Contains("empty mesh: no faces (3 vertices)"));
}

TEST_CASE("non-finite coordinates are refused, naming the vertex", "[mesh_io]") {
  CHECK_THAT(refusal(bad_input("nan.obj")), Contains("vertex 2 has a non-finite coordinate (nan, 1, 0)"));
  CHECK_THAT(refusal(bad_input("inf.obj")), Contains("vertex 3 has a non-finite coordinate (0, 0, -inf)"));
  CHECK_THAT(refusal(bad_input("nan.off")), Contains("vertex 2 has a non-finite coordinate"));
  CHECK_THAT(refusal(bad_input("nan_binary.stl")), Contains("vertex 4 has a non-finite coordinate (nan, 0, 0)"));
  CHECK_THAT(refusal(bad_input("nan.ply")), Contains("vertex 1 has a non-finite coordinate (nan, 0, 0)"));
  CHECK_THAT(refusal(bad_input("nan_binary.ply")), Contains("vertex 2 has a non-finite coordinate (nan, 1, 0)"));
}

TEST_CASE("extreme but finite scales load; zero area is relative to the mesh size", "[mesh_io]") {
  const qr::TriMesh huge = qr::load_mesh(bad_input("huge_coordinates.obj"));
  CHECK(huge.n_faces() == 4);
  CHECK(huge.point(huge.vertex_handle(3))[2] == 1.5e30);
  const qr::TriMesh tiny = qr::load_mesh(bad_input("tiny_scale.obj"));
  CHECK(tiny.n_faces() == 4);
  CHECK(tiny.point(tiny.vertex_handle(1))[0] == 1e-30);  // read in double precision
  CHECK_THAT(refusal(bad_input("tiny_face.obj")), Contains("face 2 (vertices 4 5 6) has zero area"));
}

TEST_CASE("faces with bad vertex lists are refused, naming the face", "[mesh_io]") {
  CHECK_THAT(refusal(bad_input("repeated_index.obj")), Contains("face 1 (vertices 1 3 1) uses vertex 1 twice"));
  CHECK_THAT(refusal(bad_input("out_of_range.obj")),
             Contains("face 1 (vertices 0 2 8) refers to vertex 8, but vertices are 0..2"));
  CHECK_THAT(refusal(bad_input("index_zero.obj")), Contains("line 4: face index 0"));
  CHECK_THAT(refusal(bad_input("two_vertex_face.obj")), Contains("face 1 (vertices 0 1) has 2 vertices"));
  // A facet with two equal corners, which OpenMesh's own STL reader silently drops.
  CHECK_THAT(refusal(bad_input("degenerate_binary.stl")), Contains("face 4 (vertices 4 4 5) uses vertex 4 twice"));
  CHECK_THAT(refusal(bad_input("repeated_index_binary.ply")), Contains("face 3 (vertices 2 2 3) uses vertex 2 twice"));
}

TEST_CASE("non-manifold and inconsistently oriented inputs are refused", "[mesh_io]") {
  CHECK_THAT(refusal(bad_input("nonmanifold_edge.obj")),
             Contains("non-manifold edge 0-1 (3 faces): face 2 (vertices 0 1 4)"));
  CHECK_THAT(refusal(bad_input("nonmanifold.ply")), Contains("non-manifold edge 0-1 (3 faces)"));
  CHECK_THAT(refusal(bad_input("bowtie.obj")), Contains("non-manifold vertex 2: its faces form 2 separate fans"));
  CHECK_THAT(refusal(bad_input("pinched.obj")), Contains("non-manifold vertex 0: its faces form 2 separate fans"));
  CHECK_THAT(refusal(bad_input("inconsistent_orientation.obj")),
             Contains("inconsistent orientation: face 1 (vertices 0 1 3) and face 0 both use edge 0-1"));
  CHECK_THAT(refusal(bad_input("duplicate_face.obj")), Contains("face 2 (vertices 0 1 2) duplicates face 0"));
}

TEST_CASE("zero-area faces are refused unless allowed", "[mesh_io]") {
  CHECK_THAT(refusal(bad_input("zero_area.obj")),
             Contains("face 1 (vertices 0 3 1) has zero area") && Contains("allow_zero_area"));
  qr::LoadOptions allow;
  allow.allow_zero_area = true;
  CHECK(qr::load_mesh(bad_input("zero_area.obj"), allow).n_faces() == 2);
}

TEST_CASE("harmless oddities load", "[mesh_io]") {
  SECTION("isolated vertices are kept, in file order") {
    const qr::TriMesh mesh = qr::load_mesh(bad_input("isolated_vertices.obj"));
    CHECK(mesh.n_vertices() == 6);
    CHECK(mesh.n_faces() == 4);
    CHECK(mesh.is_isolated(mesh.vertex_handle(0)));
    CHECK(mesh.is_isolated(mesh.vertex_handle(5)));
    CHECK(mesh.point(mesh.vertex_handle(5)) == qr::Vec3(-9, -9, -9));
  }
  SECTION("several components") {
    const qr::TriMesh mesh = qr::load_mesh(bad_input("components.obj"));
    CHECK(mesh.n_vertices() == 8);
    CHECK(mesh.n_faces() == 8);
  }
  SECTION("polygons are fan-triangulated in file order") {
    const qr::TriMesh mesh = qr::load_mesh(bad_input("polygons.obj"));
    CHECK(mesh.n_vertices() == 8);
    CHECK(mesh.n_faces() == 12);  // 5 quads + 2 triangles
    CHECK(closed(mesh));      // relative indices and v/vt/vn resolved right
    // face 0 is the first fan triangle of "f 1 4 3 2"
    std::vector<int> corners;
    for (auto v : mesh.fv_range(mesh.face_handle(0))) corners.push_back(v.idx());
    std::rotate(corners.begin(), std::min_element(corners.begin(), corners.end()), corners.end());
    CHECK(corners == std::vector<int>{0, 3, 2});
    const qr::TriMesh off = qr::load_mesh(bad_input("pentagon.off"));
    CHECK(off.n_faces() == 4);
  }
  SECTION("a single face") {
    const qr::TriMesh mesh = qr::load_mesh(bad_input("one_face.obj"));
    CHECK(mesh.n_faces() == 1);
    CHECK(mesh.n_edges() == 3);
  }
}

TEST_CASE("every format reads the same tetrahedron", "[mesh_io]") {
  for (const char* name : {"tetrahedron.off", "tetrahedron.ply", "tetrahedron_binary.ply", "tetrahedron.stl",
                           "tetrahedron_binary.stl"}) {
    CAPTURE(name);
    const qr::TriMesh mesh = qr::load_mesh(bad_input(name));
    CHECK(mesh.n_vertices() == 4);
    CHECK(mesh.n_faces() == 4);
    CHECK(closed(mesh));
    CHECK(mesh.point(mesh.vertex_handle(0)) == qr::Vec3(0, 0, 0));
  }
}

TEST_CASE("the meshes of data/ load with the counts of their files", "[mesh_io]") {
  for (const char* name : {"anchor.obj", "bunny_closed_lowres.obj", "chipped_torus.obj", "cube_meshed.obj",
                           "decimated_knight.obj", "eight.obj", "elephant_with_holes.obj", "fandisk.obj",
                           "hand_lowres_open.obj", "joint.obj", "nefertiti_disk.obj", "rocker_arm_1250.obj",
                           "spot_lowres.obj", "three_holes.obj", "torus.obj"}) {
    CAPTURE(name);
    const auto [v, f] = obj_counts(data(name));
    const qr::TriMesh mesh = qr::load_mesh(data(name));
    CHECK(static_cast<int>(mesh.n_vertices()) == v);
    CHECK(static_cast<int>(mesh.n_faces()) == f);
  }
}

TEST_CASE("the deliberately bad meshes of data/ are refused for their specific fault", "[mesh_io]") {
  CHECK_THAT(refusal(data("suzanne.obj")), Contains("non-manifold edge 138-70 (4 faces): face 270"));
  CHECK_THAT(refusal(data("oblong_misoriented.obj")),
             Contains("inconsistent orientation: face 4 (vertices 10 9 7) and face 3 both use edge 9-7"));
  CHECK_THAT(refusal(data("degenerate_tris.obj")), Contains("face 2 (vertices 3 2 4) has zero area"));
  qr::LoadOptions allow;
  allow.allow_zero_area = true;
  CHECK(qr::load_mesh(data("degenerate_tris.obj"), allow).n_faces() == 8);
}
