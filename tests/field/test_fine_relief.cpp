// Relief finer than the quads (field/fine_relief.h): sharp lines with parallel neighbours closer than
// relief_spacing * h on both sides, five or more side by side, ridges and valleys, are released as
// features by conditioning; ribs, grooves, chamfers, rims and faceted cylinders are not, nor
// anything on the CAD parts of data/ at 5000 quads.
#include "field/conditioning.h"
#include "field/features.h"
#include "field/fine_relief.h"
#include "tests/shapes.h"
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <string>

namespace {

std::string data(const std::string& name) { return std::string(QR_DATA_DIR) + "/" + name; }

// A washboard: columns i = 0..nx of unit spacing along x, z alternating 0 and 1 (45-degree slopes,
// 90-degree creases along y at every interior column), ny unit rows along y.
qr::TriMesh washboard(int nx, int ny) {
  std::vector<qr::Vec3> points;
  std::vector<std::array<int, 3>> triangles;
  for (int i = 0; i <= nx; ++i)
    for (int j = 0; j <= ny; ++j) points.emplace_back(i, j, i % 2);
  auto at = [&](int i, int j) { return i * (ny + 1) + j; };
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j) qr::shape_detail::add_quad(triangles, at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
  return qr::mesh_from_triangles(points, triangles);
}

// Per crease column of the washboard (1..nx-1): how many of its edges are relief.
std::vector<int> relief_by_column(const qr::TriMesh& mesh, const std::vector<char>& relief, int nx) {
  std::vector<int> count(nx + 1, 0);
  for (auto e : mesh.edges()) {
    if (!relief[e.idx()]) continue;
    const auto he = mesh.halfedge_handle(e, 0);
    const qr::Vec3 a = mesh.point(mesh.from_vertex_handle(he)), b = mesh.point(mesh.to_vertex_handle(he));
    REQUIRE(a[0] == b[0]);  // only the creases along y are sharp
    ++count[static_cast<int>(a[0])];
  }
  return count;
}

// Interior feature edges detect_features finds at quad edge length h (as quadremesh asks for them).
int interior_features(const qr::TriMesh& mesh, double h) {
  qr::FeatureOptions options;
  options.min_line_length = 3 * h;
  options.weak_line_length = 8 * h;
  const qr::Features found = qr::detect_features(mesh, 4, options);
  int n = 0;
  for (int e : found.edges) n += !mesh.is_boundary(mesh.edge_handle(e));
  return n;
}

double area(const qr::TriMesh& mesh) {
  double a = 0;
  for (auto f : mesh.faces()) a += mesh.calc_face_area(f);
  return a;
}

}  // namespace

TEST_CASE("a corrugation finer than the quads is relief, its outer creases and coarser ones are not", "[conditioning]") {
  const int nx = 8, ny = 6;
  const qr::TriMesh mesh = washboard(nx, ny);
  // Neighbouring creases lie sqrt(2) apart: within 1.5 h at h = 1, beyond it at h = 0.5.
  const std::vector<int> fine = relief_by_column(mesh, qr::fine_relief_edges(mesh, 1, 35, 1.5, 0, 0), nx);
  for (int i = 3; i <= nx - 3; ++i) CHECK(fine[i] == ny);
  // Columns 1 and nx - 1 have a crease on one side only (the border beyond is no sharp edge), and
  // columns 2 and nx - 2 have them on one side among those flanked on both.
  for (int i : {1, 2, nx - 2, nx - 1}) CHECK(fine[i] == 0);
  // Lines shorter than the given length (in h) are left alone: the creases are ny long.
  const std::vector<char> long_only = qr::fine_relief_edges(mesh, 1, 35, 1.5, ny + 1, 0);
  CHECK(std::count(long_only.begin(), long_only.end(), 1) == 0);
  const std::vector<int> coarse = relief_by_column(mesh, qr::fine_relief_edges(mesh, 0.5, 35, 1.5, 0, 0), nx);
  CHECK(std::count(coarse.begin(), coarse.end(), 0) == nx + 1);
  // A rib or a groove (three or four close creases) is no relief: each crease has one flanked on
  // both sides on one side at most.
  const qr::TriMesh rib = washboard(5, ny);
  const std::vector<char> rib_relief = qr::fine_relief_edges(rib, 1, 35, 1.5, 0, 0);
  CHECK(std::count(rib_relief.begin(), rib_relief.end(), 1) == 0);
}

TEST_CASE("the facet edges of a coarse cylinder bend one way: no relief", "[conditioning]") {
  // 8 sides of 0.77 at radius 1: 45-degree edges, each flanked by two more within 1.5 h at h = 1.
  const qr::TriMesh prism = qr::make_cylinder(8, 6, 1, 4);
  const std::vector<char> relief = qr::fine_relief_edges(prism, 1, 35, 1.5, 0, 0);
  CHECK(std::count(relief.begin(), relief.end(), 1) == 0);
}

TEST_CASE("the screw's thread is released at 5000 quads, not at 30000, and the mesh is untouched", "[conditioning]") {
  const std::string path = data("m3x10_screw.obj");
  const qr::TriMesh loaded = qr::load_mesh(path);
  qr::ConditioningOptions options;
  options.target_quads = 5000;
  const qr::ConditionedMesh c = qr::load_and_condition(path, options);
  const double h = std::sqrt(area(c.mesh) / 5000);
  // Nothing is moved or renumbered: the thread only stops being a feature.
  REQUIRE(c.mesh.n_vertices() == loaded.n_vertices());
  for (auto v : c.mesh.vertices()) CHECK(c.mesh.point(v) == loaded.point(v));
  CHECK_FALSE(c.report.renumbered);
  const long long released = c.report.count("fine_relief_released");
  const int before = interior_features(loaded, h), after = interior_features(c.mesh, h);
  INFO("released " << released << ", features " << before << " -> " << after);
  CHECK(released > 0);
  CHECK(after < before / 4);
  // At h / 2.5 (about 30000 quads) the flanks (0.37) are 4.3 h wide: the thread can be followed, and
  // is kept (conditioning itself would remesh the screw at that size first).
  const std::vector<char> relief = qr::fine_relief_edges(loaded, h / 2.5, 35, options.relief_spacing,
                                                         options.crease_line_length, options.relief_share);
  CHECK(std::count(relief.begin(), relief.end(), 1) == 0);
}

TEST_CASE("the CAD parts of data/ have no relief finer than 5000 quads", "[conditioning]") {
  for (const char* name : {"fandisk.obj", "cube_meshed.obj", "joint.obj", "couplingdown.obj", "anchor.obj"}) {
    qr::ConditioningOptions options;
    options.target_quads = 5000;
    const qr::ConditionedMesh c = qr::load_and_condition(data(name), options);
    INFO(name);
    CHECK(c.report.count("fine_relief_released") == 0);
  }
}
