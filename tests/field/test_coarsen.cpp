// Coarsening: a mesh much finer than the quads comes out with about the target number of triangles
// per quad, the same topology (chi and borders per component, components), its border edges exactly
// the input's, and a surface within 0.5% of the bounding-box diagonal of the input's, both ways.
#include "field/coarsen.h"
#include "field/mesh.h"
#include "field/topology.h"
#include "tests/distance.h"
#include "tests/shapes.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <set>
#include <string>
#include <vector>

namespace {

using qr::test::max_vertex_distance;

std::string data(const std::string& name) { return std::string(QR_DATA_DIR) + "/" + name; }

double diagonal(const qr::TriMesh& mesh) {
  qr::Vec3 lo(1e300, 1e300, 1e300), hi(-1e300, -1e300, -1e300);
  for (const auto v : mesh.vertices()) lo.minimize(mesh.point(v)), hi.maximize(mesh.point(v));
  return (hi - lo).norm();
}

double area(const qr::TriMesh& mesh) {
  double sum = 0;
  for (const auto f : mesh.faces()) sum += mesh.calc_face_area(f);
  return sum;
}

std::vector<std::pair<int, int>> chi_and_borders(const qr::TriMesh& mesh) {
  std::vector<std::pair<int, int>> result;
  for (const auto& c : qr::compute_topology(mesh).components) result.emplace_back(c.euler, c.borders);
  std::sort(result.begin(), result.end());
  return result;
}

// Border edges as pairs of end positions (lexicographically ordered), to compare across renumbering.
std::set<std::pair<std::array<double, 3>, std::array<double, 3>>> border_edges(const qr::TriMesh& mesh) {
  std::set<std::pair<std::array<double, 3>, std::array<double, 3>>> edges;
  for (const auto e : mesh.edges()) {
    if (!mesh.is_boundary(e)) continue;
    const qr::Vec3 a = mesh.point(e.v0()), b = mesh.point(e.v1());
    std::array<double, 3> pa{a[0], a[1], a[2]}, pb{b[0], b[1], b[2]};
    edges.insert(std::minmax(pa, pb));
  }
  return edges;
}

}  // namespace

// At 400 quads the inputs (about 26k faces) get the cheap first pass and one Lindstrom-Turk pass;
// at 700 quads the first pass (to 25,200 faces, 3 x 12 per quad) and then the two halves, whose
// threads free the first pass's mesh once both are built; at 1000 quads no first pass, and the
// Lindstrom-Turk pass runs on two halves, then on the band along their cut.
TEST_CASE("coarsening keeps topology, borders and the surface", "[coarsen]") {
  for (const std::string name : {"spot_lowres.obj", "hand_lowres_open.obj"})
  for (const double quads : {400.0, 700.0, 1000.0}) {
    INFO(name << " at " << quads << " quads");
    const qr::TriMesh input = qr::subdivide(qr::subdivide(qr::load_mesh(data(name))));
    qr::CoarseningOptions options;
    options.quad_edge_length = std::sqrt(area(input) / quads);
    const qr::CoarseningResult result = qr::coarsen(input, options);
    REQUIRE(result.coarsened);
    CHECK(result.faces_before == int(input.n_faces()));
    CHECK(result.faces_after == int(result.mesh.n_faces()));
    // About 12 triangles per quad; kept border edges can only add to that.
    CHECK(result.mesh.n_faces() < 1.2 * options.target_triangles_per_quad * quads);
    CHECK(result.mesh.n_faces() > 0.9 * options.target_triangles_per_quad * quads);
    CHECK(chi_and_borders(result.mesh) == chi_and_borders(input));
    CHECK(border_edges(result.mesh) == border_edges(input));
    const double limit = 0.005 * diagonal(input);
    CHECK(max_vertex_distance(result.mesh, input) < limit);
    CHECK(max_vertex_distance(input, result.mesh) < limit);
    // The halves run on two threads: the result must not depend on which finishes first.
    const qr::CoarseningResult again = qr::coarsen(input, options);
    REQUIRE(again.mesh.n_vertices() == result.mesh.n_vertices());
    bool same = again.mesh.n_faces() == result.mesh.n_faces();
    for (const auto v : result.mesh.vertices()) same = same && again.mesh.point(v) == result.mesh.point(v);
    CHECK(same);
  }
}

TEST_CASE("coarsening leaves meshes that are not much finer than the quads alone", "[coarsen]") {
  const qr::TriMesh input = qr::load_mesh(data("spot_lowres.obj"));
  qr::CoarseningOptions options;
  options.quad_edge_length = std::sqrt(area(input) / 200);  // about 8 triangles per quad
  const qr::CoarseningResult result = qr::coarsen(input, options);
  CHECK_FALSE(result.coarsened);
  CHECK(result.mesh.n_faces() == 0);
  CHECK(result.faces_after == result.faces_before);
  CHECK(result.skipped.find("fine enough") == 0);
}

TEST_CASE("coarsening refuses a non-positive quad edge length", "[coarsen]") {
  const qr::TriMesh input = qr::load_mesh(data("spot_lowres.obj"));
  CHECK_THROWS_AS(qr::coarsen(input, qr::CoarseningOptions{}), qr::InputError);
}
