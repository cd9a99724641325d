// The all-quads pass (remesh/quadrangulate.h, make_all_quads) on planted odd faces: every face a
// quad, the topology kept, no face turned against the surface.
#include "field/mesh.h"
#include "remesh/metrics.h"
#include "remesh/project.h"
#include "remesh/quad_io.h"
#include "remesh/quadrangulate.h"
#include "remesh/subdivision.h"

#include <catch2/catch.hpp>
#include "tests/remesh/quad_grid.h"
#include <algorithm>
#include <cmath>

using namespace qr;

namespace {

int non_quads(const QuadMesh& q) {
  return int(std::count_if(q.faces.begin(), q.faces.end(), [](const auto& f) { return f.size() != 4; }));
}

// Faces whose Newell normal points against `outward` at their centroid.
int turned(const QuadMesh& q, const std::function<Vec3(const Vec3&)>& outward) {
  int count = 0;
  for (const auto& f : q.faces) count += OpenMesh::dot(polygon_normal(q, f), outward(polygon_centroid(q, f))) <= 0;
  return count;
}

// The checks every case shares: all quads, chi, borders, components kept, manifold, nothing
// degenerate, OpenSubdiv accepts it.
void check_all_quads(const QuadMesh& q, const QuadMetrics& before, const AllQuadsStats& stats) {
  const QuadMetrics m = quad_metrics(q);
  CHECK(non_quads(q) == 0);
  CHECK(stats.left == 0);
  CHECK(m.euler == before.euler);
  CHECK(m.borders == before.borders);
  CHECK(m.components == before.components);
  CHECK(m.nonmanifold_edges == 0);
  CHECK(m.degenerate_faces == 0);
  CHECK(check_subdivision_topology(q).valid);
}
}  // namespace

TEST_CASE("all quads: a triangle and a pentagon three quads apart are joined by one path", "[all_quads]") {
  const int n = 10, k = 6;
  QuadMesh q = test::quad_grid(n);
  auto L = [&](int j) { return j * (n + 1) + 5; };
  auto R = [&](int j) { return j * (n + 1) + 6; };
  // Column 5, cells 1..k, cut along slanted diagonals: a pentagon, k - 2 quads, a triangle.
  std::vector<std::vector<int>> column{{L(1), R(1), R(2), R(3), L(2)}};
  for (int j = 2; j < k; ++j) column.push_back({L(j), R(j + 1), R(j + 2), L(j + 1)});
  column.push_back({L(k), R(k + 1), L(k + 1)});
  std::vector<int> cells;
  for (int j = 1; j <= k; ++j) cells.push_back(j * n + 5);
  test::replace_cells(q, cells, column);
  const QuadMetrics before = quad_metrics(q);
  REQUIRE(non_quads(q) == 2);
  REQUIRE(before.nonmanifold_edges == 0);
  const AllQuadsStats stats = make_all_quads(q);
  check_all_quads(q, before, stats);
  CHECK(stats.odd_faces == 2);
  CHECK(stats.paths == 1);
  CHECK(stats.merged_pairs == 0);
  CHECK(turned(q, [](const Vec3&) { return Vec3(0, 0, 1); }) == 0);
  // The path's quads are each cut in two; the ends leave their index: one valence 3, one valence 5.
  const QuadMetrics m = quad_metrics(q);
  CHECK(m.interior_valence.count(3));
  CHECK(m.interior_valence.count(5));
  CHECK(m.interior_valence.count(2) == 0);
  CHECK(m.angle_min > 10);  // no sliver (the planted column itself has 45-degree corners)
}

TEST_CASE("all quads: a triangle whose path turns about its valence-5 corner is merged, leaving no irregular vertex there", "[all_quads]") {
  // The column of the first case, three cells from the right border and far from the others: its
  // pentagon (bottom) pairs with the border below; its triangle's corner R(k + 1) has valence 5.
  // The triangle's cheapest way out is to the right border, turning about that corner in the cell
  // above or below it: merged into that cell, the triangle's +1/4 and the corner's -1/4 cancel.
  // (Splitting the path instead, up to the top border, left R(k + 1) at 5 and a 3 at the midpoint.)
  const int n = 14, k = 8, c = n - 3;
  QuadMesh q = test::quad_grid(n);
  auto L = [&](int j) { return j * (n + 1) + c; };
  auto R = [&](int j) { return j * (n + 1) + c + 1; };
  std::vector<std::vector<int>> column{{L(1), R(1), R(2), R(3), L(2)}};
  for (int j = 2; j < k; ++j) column.push_back({L(j), R(j + 1), R(j + 2), L(j + 1)});
  column.push_back({L(k), R(k + 1), L(k + 1)});
  std::vector<int> cells;
  for (int j = 1; j <= k; ++j) cells.push_back(j * n + c);
  test::replace_cells(q, cells, column);
  const QuadMetrics before = quad_metrics(q);
  REQUIRE(non_quads(q) == 2);
  REQUIRE(before.interior_valence.at(5) == 1);  // R(k + 1)
  const Vec3 centre = polygon_centroid(q, column.back());
  const AllQuadsStats stats = make_all_quads(q);
  check_all_quads(q, before, stats);
  CHECK(stats.absorbed_corners == 1);
  CHECK(stats.border_paths == 2);
  CHECK(turned(q, [](const Vec3&) { return Vec3(0, 0, 1); }) == 0);
  // Every vertex within two cells of the triangle is regular (4 faces inside, 2 on the border).
  std::vector<int> faces_at(q.points.size(), 0);
  for (const auto& f : q.faces)
    for (int v : f) ++faces_at[v];
  for (size_t v = 0; v < q.points.size(); ++v) {
    if ((q.points[v] - centre).norm() > 2) continue;
    INFO("vertex " << v << " at " << q.points[v]);
    CHECK(faces_at[v] == 4);
  }
  CHECK(quad_metrics(q).angle_min > 10);
}

TEST_CASE("all quads: a lone triangle beside the border ends its path there", "[all_quads]") {
  QuadMesh q = test::quad_grid(6);
  // A triangle glued below the bottom edge of cell (2, 0).
  q.points.push_back(Vec3(2.5, -0.5, 0));
  q.faces.push_back({3, 2, int(q.points.size()) - 1});
  const QuadMetrics before = quad_metrics(q);
  REQUIRE(non_quads(q) == 1);
  const AllQuadsStats stats = make_all_quads(q);
  check_all_quads(q, before, stats);
  CHECK(stats.border_paths == 1);
  CHECK(stats.paths == 0);
  CHECK(turned(q, [](const Vec3&) { return Vec3(0, 0, 1); }) == 0);
}

TEST_CASE("all quads: a patch of triangles inside a quad grid is paired back into the grid's squares", "[all_quads]") {
  const int n = 8;
  QuadMesh q = test::quad_grid(n);
  std::vector<int> cells;
  std::vector<std::vector<int>> triangles;
  for (int j = 2; j < 6; ++j)
    for (int i = 2; i < 6; ++i) {
      const auto& f = q.faces[j * n + i];
      cells.push_back(j * n + i);
      // Alternating diagonals, as a triangulated region comes.
      if ((i + j) % 2) triangles.push_back({f[0], f[1], f[2]}), triangles.push_back({f[0], f[2], f[3]});
      else triangles.push_back({f[0], f[1], f[3]}), triangles.push_back({f[1], f[2], f[3]});
    }
  test::replace_cells(q, cells, triangles);
  const QuadMetrics before = quad_metrics(q);
  REQUIRE(non_quads(q) == 32);
  const AllQuadsStats stats = make_all_quads(q);
  check_all_quads(q, before, stats);
  CHECK(stats.merged_pairs == 16);
  CHECK(stats.edges_split == 0);
  const QuadMetrics m = quad_metrics(q);
  CHECK(m.irregular_interior == 0);
  CHECK(m.faces == n * n);
  CHECK(m.angle_min == Approx(90));
}

TEST_CASE("all quads: a closed prism's two triangle caps are joined through its sides", "[all_quads]") {
  // Three sides of `layers` quads each between two triangles: chi = 2, the caps five faces apart.
  const int layers = 5;
  QuadMesh q;
  for (int l = 0; l <= layers; ++l)
    for (int s = 0; s < 3; ++s) q.points.push_back(Vec3(std::cos(2 * M_PI * s / 3), std::sin(2 * M_PI * s / 3), 0.6 * l));
  auto id = [](int l, int s) { return 3 * l + s % 3; };
  q.faces.push_back({id(0, 0), id(0, 2), id(0, 1)});
  q.faces.push_back({id(layers, 0), id(layers, 1), id(layers, 2)});
  for (int l = 0; l < layers; ++l)
    for (int s = 0; s < 3; ++s) q.faces.push_back({id(l, s), id(l, s + 1), id(l + 1, s + 1), id(l + 1, s)});
  const QuadMetrics before = quad_metrics(q);
  REQUIRE(before.euler == 2);
  REQUIRE(before.borders == 0);
  const AllQuadsStats stats = make_all_quads(q);
  check_all_quads(q, before, stats);
  CHECK(stats.paths == 1);
  CHECK(stats.border_paths == 0);
  // Outward from the prism's axis, or along it on the caps.
  const Vec3 middle(0, 0, 0.3 * layers);
  CHECK(turned(q, [&](const Vec3& c) { return c - middle; }) == 0);
}

TEST_CASE("all quads: the PGP quads of m3x10_screw, new points on its surface, nothing turned", "[all_quads]") {
  const TriMesh input = load_mesh(std::string(QR_DATA_DIR) + "/m3x10_screw.obj");
  const SurfaceTree surface(input);
  QuadMesh q = read_quad_mesh(std::string(QR_DATA_DIR) + "/m3x10_screw_pgp_quads.obj");
  const QuadMetrics before = quad_metrics(q, &input, &surface);
  REQUIRE(non_quads(q) > 0);
  const size_t old_points = q.points.size();
  const AllQuadsStats stats = make_all_quads(q, &surface);
  check_all_quads(q, before, stats);
  REQUIRE(q.points.size() > old_points);
  double far = 0;
  for (size_t v = old_points; v < q.points.size(); ++v) far = std::max(far, surface.distance(q.points[v]));
  CHECK(far < 1e-9 * before.diagonal);
  const QuadMetrics after = quad_metrics(q, &input, &surface);
  CHECK(after.flipped_faces <= before.flipped_faces);
  CHECK(after.quads_to_input <= before.quads_to_input * 1.05);
  CHECK(after.input_to_quads <= before.input_to_quads * 1.05);
}
