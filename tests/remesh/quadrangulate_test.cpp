// Local re-quadrangulation (remesh/quadrangulate.h) on flat quad grids with planted defects.
#include "remesh/metrics.h"
#include "remesh/quadrangulate.h"
#include "remesh/subdivision.h"

#include <catch2/catch.hpp>
#include "tests/remesh/quad_grid.h"
#include <algorithm>
#include <cmath>

using namespace qr;

namespace {

int non_quads(const QuadMetrics& m) { return m.faces - (m.faces_by_size.count(4) ? m.faces_by_size.at(4) : 0); }
}  // namespace

TEST_CASE("a triangle next to a pentagon becomes two quads, the grid regular again", "[quadrangulate]") {
  QuadMesh q = test::quad_grid(6);
  const int n = 6;
  auto id = [n](int i, int j) { return j * (n + 1) + i; };
  // Cells (2, 3) and (3, 3) form a hexagon a b c d e f; cut it into a pentagon and a triangle.
  const int a = id(2, 3), b = id(3, 3), c = id(4, 3), d = id(4, 4), e = id(3, 4), f = id(2, 4);
  test::replace_cells(q, {3 * n + 2, 3 * n + 3}, {{a, b, c, d, e}, {a, e, f}});
  const QuadMetrics before = quad_metrics(q);
  REQUIRE(non_quads(before) == 2);
  QuadrangulateStats stats;
  const std::vector<int> index = improve_quads(q, &stats);
  const QuadMetrics m = quad_metrics(q);
  CHECK(non_quads(m) == 0);
  CHECK(m.faces == n * n);
  CHECK(m.irregular_interior == 0);
  CHECK(m.euler == 1);
  CHECK(m.nonmanifold_edges == 0);
  CHECK(stats.paired_odd_faces == 2);
  CHECK(index.size() == size_t((n + 1) * (n + 1)));
  CHECK(check_subdivision_topology(q).valid);
}

TEST_CASE("a triangle and a pentagon a strip of quads apart are paired through the strip", "[quadrangulate]") {
  QuadMesh q = test::quad_grid(8);
  const int n = 8;
  auto id = [n](int i, int j) { return j * (n + 1) + i; };
  // The column of cells (5, 1)..(5, 4) cut along slanted diagonals: a pentagon, a quad, a triangle
  // and a quad (an iso-line that ends, as PGP dislocations leave them).
  auto L = [&](int j) { return id(5, j); };
  auto R = [&](int j) { return id(6, j); };
  test::replace_cells(q, {4 * n + 5, 3 * n + 5, 2 * n + 5, 1 * n + 5},
          {{L(1), R(1), R(2), R(3), L(2)}, {L(2), R(3), R(4), L(3)}, {L(3), R(4), L(4)}, {L(4), R(4), R(5), L(5)}});
  const QuadMetrics planted = quad_metrics(q);
  REQUIRE(non_quads(planted) == 2);
  REQUIRE(planted.euler == 1);
  REQUIRE(planted.nonmanifold_edges == 0);
  QuadrangulateStats stats;
  improve_quads(q, &stats);
  const QuadMetrics m = quad_metrics(q);
  CHECK(non_quads(m) == 0);
  CHECK(m.irregular_interior == 0);
  CHECK(m.euler == 1);
  CHECK(m.nonmanifold_edges == 0);
  CHECK(m.flipped_faces == 0);
  CHECK(stats.paired_odd_faces == 2);
  CHECK(check_subdivision_topology(q).valid);
}

TEST_CASE("large polygons are cut into quads (an odd one keeps one triangle)", "[quadrangulate]") {
  for (const int hole : {2, 3, 5}) {
    QuadMesh q = test::quad_grid(9);
    const int n = 9;
    auto id = [n](int i, int j) { return j * (n + 1) + i; };
    // The block of hole x hole cells at (2, 2) becomes one polygon of 4 * hole sides.
    std::vector<int> cells, loop;
    for (int j = 2; j < 2 + hole; ++j)
      for (int i = 2; i < 2 + hole; ++i) cells.push_back(j * n + i);
    for (int i = 2; i < 2 + hole; ++i) loop.push_back(id(i, 2));
    for (int j = 2; j < 2 + hole; ++j) loop.push_back(id(2 + hole, j));
    for (int i = 2 + hole; i > 2; --i) loop.push_back(id(i, 2 + hole));
    for (int j = 2 + hole; j > 2; --j) loop.push_back(id(2, j));
    test::replace_cells(q, cells, {loop});
    QuadrangulateStats stats;
    improve_quads(q, &stats);
    const QuadMetrics m = quad_metrics(q);
    INFO("hole " << hole);
    CHECK(non_quads(m) == 0);
    CHECK(m.euler == 1);
    CHECK(m.nonmanifold_edges == 0);
    CHECK(m.flipped_faces == 0);
    CHECK(stats.patches >= 1);
    CHECK(check_subdivision_topology(q).valid);
  }
}

TEST_CASE("a regular quad mesh is left unchanged", "[quadrangulate]") {
  QuadMesh q = test::quad_grid(5);
  const QuadMesh before = q;
  QuadrangulateStats stats;
  improve_quads(q, &stats);
  CHECK(stats.patches == 0);
  CHECK(q.faces == before.faces);
}

TEST_CASE("a polygon of 802 sides is cut into quads with work linear in its size", "[quadrangulate]") {
  // A strip of 400 unit cells as one polygon: its bottom row left to right, its top row back.
  const int cells = 400;
  QuadMesh q;
  for (int i = 0; i <= cells; ++i) q.points.push_back(Vec3(i, 0, 0));
  for (int i = cells; i >= 0; --i) q.points.push_back(Vec3(i, 1, 0));
  std::vector<int> loop(q.points.size());
  for (size_t i = 0; i < loop.size(); ++i) loop[i] = int(i);
  q.faces.push_back(loop);
  QuadrangulateStats stats;
  improve_quads(q, &stats);
  // Re-costing every ear after every cut measured ~m^2 / 2 polygons per patch, and the same patch
  // once per corner (each corner's star is the polygon): ~2.7e8 here. A few per side now.
  CHECK(stats.measured_polygons < 10 * long(loop.size()));
  const QuadMetrics m = quad_metrics(q);
  CHECK(m.faces == cells);
  CHECK(non_quads(m) == 0);
  CHECK(m.euler == 1);
  CHECK(m.nonmanifold_edges == 0);
  // The polygon is covered once: every face turns counterclockwise, their areas sum to the strip's.
  double area = 0, smallest_angle = M_PI, largest_angle = 0;
  for (const auto& f : q.faces) {
    const size_t n = f.size();
    for (size_t i = 0; i < n; ++i) {
      const Vec3 x = q.points[f[i]], a = q.points[f[(i + n - 1) % n]] - x, b = q.points[f[(i + 1) % n]] - x;
      const double angle = std::atan2(OpenMesh::cross(b, a)[2], OpenMesh::dot(a, b));
      smallest_angle = std::min(smallest_angle, angle);
      largest_angle = std::max(largest_angle, angle);
      area += OpenMesh::cross(q.points[f[i]], q.points[f[(i + 1) % n]])[2] / 2;
    }
  }
  CHECK(area == Approx(cells));
  CHECK(smallest_angle > M_PI / 4);
  CHECK(largest_angle < 3 * M_PI / 4);
  CHECK(check_subdivision_topology(q).valid);
}

TEST_CASE("a polygon folded over itself is left as it is without enumerating its rest", "[quadrangulate]") {
  // A strip of 40 unit cells as one polygon, folded back over itself at its middle column (the
  // second half lies one unit above the first, turned over): its summed normal is about zero, so
  // the quad ears cut from it turn against it and every replacement is refused. The enumeration
  // of the 14 sides left after the ears is then skipped (blade at 5000 quads: a 571-gon closing a
  // folded region, reached by the strips of hundreds of odd faces, spent 44 s CPU there).
  const int cells = 40;
  auto at = [&](int i, double y) {
    return i <= cells / 2 ? Vec3(i, y, 0) : Vec3(cells - i, y, 1);
  };
  QuadMesh q;
  for (int i = 0; i <= cells; ++i) q.points.push_back(at(i, 0));
  for (int i = cells; i >= 0; --i) q.points.push_back(at(i, 1));
  std::vector<int> loop(q.points.size());
  for (size_t i = 0; i < loop.size(); ++i) loop[i] = int(i);
  q.faces.push_back(loop);
  const QuadMesh before = q;
  QuadrangulateStats stats;
  improve_quads(q, &stats);
  CHECK(stats.patches == 0);
  CHECK(q.faces == before.faces);
  // The ears only (a few measurements per side); the enumeration took thousands more.
  CHECK(stats.measured_polygons < 4 * long(loop.size()));
}

// A point of the plane z = 0 at radius r and angle deg (degrees): the hexagon rings below.
static Vec3 at(double r, double deg) { return Vec3(r * std::cos(deg * M_PI / 180), r * std::sin(deg * M_PI / 180), 0); }

// Rings of six points at radius r, angles 60 i + offset (the hexagon tests' layers).
static void add_ring(QuadMesh& q, double r, double offset) {
  for (int i = 0; i < 6; ++i) q.points.push_back(at(r, 60 * i + offset));
}

TEST_CASE("a hexagon whose corners are regular is cut into two quads with two valence-5 vertices", "[quadrangulate]") {
  // The -2/4 defect of two -1/4 singularities closer than a cell (issue #5): a hexagon v0..v5,
  // on each side a quad, at each corner a quad, so every hexagon corner has valence 4. The
  // hexagon's index is that of two valence-5 vertices: cutting it keeps the defect and leaves
  // quads only. The passes of improve_quads keep it (a hexagon costs 8, its cut 2 x 5).
  QuadMesh q;
  add_ring(q, 1, 0);     // v_i = i
  add_ring(q, 2, -15);   // L_i = 6 + i
  add_ring(q, 2, 15);    // R_i = 12 + i
  add_ring(q, 2.6, 0);   // C_i = 18 + i
  q.faces.push_back({0, 1, 2, 3, 4, 5});
  for (int i = 0; i < 6; ++i) {
    const int j = (i + 1) % 6;
    q.faces.push_back({j, i, 12 + i, 6 + j});       // side quad
    q.faces.push_back({12 + i, i, 6 + i, 18 + i});  // corner quad
  }
  const QuadMetrics before = quad_metrics(q);
  REQUIRE(non_quads(before) == 1);
  REQUIRE(before.irregular_interior == 0);
  improve_quads(q);
  REQUIRE(non_quads(quad_metrics(q)) == 1);
  const std::vector<Vec3> points = q.points;
  CHECK(cut_hexagons(q) == 1);
  const QuadMetrics m = quad_metrics(q);
  CHECK(non_quads(m) == 0);
  CHECK(m.faces == 14);
  CHECK(m.irregular_interior == 2);
  CHECK((m.interior_valence.count(5) && m.interior_valence.at(5) == 2));
  CHECK(m.euler == before.euler);
  CHECK(m.flipped_faces == 0);
  CHECK(q.points == points);  // no vertex moved, appeared or vanished
  CHECK(check_subdivision_topology(q).valid);
}

TEST_CASE("a hexagon whose cut would raise valences past 5 is kept", "[quadrangulate]") {
  // Same ring, but every hexagon corner already has valence 5 (its corner quad split in two by an
  // edge to the outside): a cut would make two valence-6 vertices, so it stays.
  QuadMesh q;
  add_ring(q, 1, 0);
  add_ring(q, 2, -20);
  add_ring(q, 2, 20);
  add_ring(q, 2.6, -10);  // C_i = 18 + i
  add_ring(q, 2.6, 10);   // D_i = 24 + i
  add_ring(q, 3.0, 0);    // E_i = 30 + i
  q.faces.push_back({0, 1, 2, 3, 4, 5});
  for (int i = 0; i < 6; ++i) {
    const int j = (i + 1) % 6;
    q.faces.push_back({j, i, 12 + i, 6 + j});
    q.faces.push_back({i, 6 + i, 18 + i, 30 + i});  // the corner split by the edge v_i E_i
    q.faces.push_back({12 + i, i, 30 + i, 24 + i});
  }
  const QuadMetrics before = quad_metrics(q);
  REQUIRE(non_quads(before) == 1);
  REQUIRE((before.interior_valence.count(5) && before.interior_valence.at(5) == 6));
  CHECK(cut_hexagons(q) == 0);
  const QuadMetrics m = quad_metrics(q);
  CHECK(m.faces_by_size.count(6));
  CHECK(m.irregular_interior == 6);
  CHECK(m.euler == before.euler);
}
