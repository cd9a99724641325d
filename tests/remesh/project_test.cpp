// Closest points and the snapping of missed input points (remesh/project.h): a polygon's own
// distance bounds the surface distance (what lets the search for missed points skip tree queries),
// and a quad corner pulled off the cube's corner is snapped back onto it.
#include "remesh/project.h"
#include "remesh/quad_io.h"
#include "tests/shapes.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <string>
#include <cmath>
#include <vector>

using namespace qr;

namespace {

// The cube [-1/2, 1/2]^3 as 6 quads: make_cube(1) splits each side into the triangle pair (a, b, c),
// (a, c, d) of quad a-b-c-d.
QuadMesh cube_quads() {
  const TriMesh cube = make_cube(1);
  QuadMesh q;
  for (const auto v : cube.vertices()) q.points.push_back(cube.point(v));
  std::vector<int> corners;
  for (const auto f : cube.faces())
    for (const auto v : cube.fv_range(f)) corners.push_back(v.idx());
  for (size_t t = 0; t + 5 < corners.size(); t += 6)
    q.faces.push_back({corners[t], corners[t + 1], corners[t + 2], corners[t + 5]});
  return q;
}

// Deterministic points in [-1, 1]^3.
std::vector<Vec3> scattered_points(int n) {
  std::vector<Vec3> points;
  unsigned state = 12345;
  auto next = [&] {
    state = state * 1103515245u + 12345u;
    return double((state >> 8) & 0xffff) / 0xffff * 2 - 1;
  };
  for (int i = 0; i < n; ++i) points.push_back(Vec3(next(), next(), next()));
  return points;
}

// Runs of neighbours along a curve about the origin, three times the serial threshold of the
// tree queries' chunks (so that they run on the cores).
std::vector<Vec3> curve_points() {
  std::vector<Vec3> points;
  for (int i = 0; i < 3 * int(kTreeQueriesSerialBelow); ++i) {
    const double t = 0.001 * i;
    points.push_back(Vec3(0.6 * std::cos(t), 0.6 * std::sin(3 * t), 0.3 * std::cos(7 * t)) * (1 + 0.2 * std::sin(11 * t)));
  }
  return points;
}

}  // namespace

TEST_CASE("a polygon's distance bounds the distance to the surface and is it at the closest polygon", "[project]") {
  const QuadMesh quads = cube_quads();
  REQUIRE(quads.faces.size() == 6);
  const TriMesh sphere = make_sphere(2);
  const SurfaceTree quad_tree(quads), sphere_tree(sphere);
  for (const Vec3& p : scattered_points(200)) {
    int closest = -1;
    const double d = (quad_tree.closest_point(p, &closest) - p).norm();
    CHECK(quad_tree.polygon_distance(p, closest) == Approx(d).margin(1e-12));
    for (int f = 0; f < 6; ++f) CHECK(quad_tree.polygon_distance(p, f) >= d - 1e-12);
    const double e = (sphere_tree.closest_point(p, &closest) - p).norm();
    CHECK(sphere_tree.polygon_distance(p, closest) == Approx(e).margin(1e-12));
    for (int f = 0; f < int(sphere.n_faces()); f += 37) CHECK(sphere_tree.polygon_distance(p, f) >= e - 1e-12);
  }
}

// SurfaceTree::max_distance skips the queries a polygon's distance settles: its result must be the
// largest of distances(), bit for bit, on scattered points (few settled) and on runs of neighbours
// along a curve (most settled), above the serial threshold so that the chunks run on the cores, and
// for a far point placed last in a run of near ones.
TEST_CASE("the largest distance with settled queries skipped is the largest of all distances", "[project]") {
  const QuadMesh quads = cube_quads();
  const TriMesh sphere = make_sphere(3);
  const SurfaceTree quad_tree(quads), sphere_tree(sphere);
  std::vector<Vec3> runs = curve_points();
  std::vector<Vec3> far_last = runs;
  far_last.back() = Vec3(3, 0.1, -0.2);
  for (const auto* points : {&runs, &far_last}) {
    for (const SurfaceTree* tree : {&quad_tree, &sphere_tree}) {
      const std::vector<double> all = tree->distances(*points);
      CHECK(tree->max_distance(*points) == *std::max_element(all.begin(), all.end()));
    }
  }
  const std::vector<Vec3> scattered = scattered_points(5000);
  const std::vector<double> all = sphere_tree.distances(scattered);
  CHECK(sphere_tree.max_distance(scattered) == *std::max_element(all.begin(), all.end()));
  CHECK(sphere_tree.max_distance({}) == 0);
}

// spatial_order is a permutation; SurfaceTree::farther_than skips the queries a polygon's distance
// settles, with and without hints from an earlier call: its points must be exactly those whose
// distance() exceeds the limit, in index order, with distance() and closest_point()'s polygon bit
// for bit, on runs of neighbours and scattered points, in chunks on the cores.
TEST_CASE("the points farther than a limit, with settled queries skipped, are those distances() finds", "[project]") {
  const QuadMesh quads = cube_quads();
  const TriMesh sphere = make_sphere(3);
  const SurfaceTree quad_tree(quads), sphere_tree(sphere);
  std::vector<Vec3> points = curve_points();
  for (const Vec3& p : scattered_points(3000)) points.push_back(p);
  const std::vector<int> order = spatial_order(points);
  std::vector<int> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  for (int i = 0; i < int(points.size()); ++i) REQUIRE(sorted[i] == i);
  for (const SurfaceTree* tree : {&quad_tree, &sphere_tree}) {
    const std::vector<double> all = tree->distances(points);
    std::vector<double> by_size = all;
    std::sort(by_size.begin(), by_size.end());
    std::vector<int> nearest(points.size(), -1);
    for (const double limit : {by_size[by_size.size() / 2], by_size[by_size.size() - 20], by_size.back()}) {
      for (std::vector<int>* hints : {static_cast<std::vector<int>*>(nullptr), &nearest, &nearest}) {
        double largest = -1;
        const std::vector<SurfaceTree::Far> far = tree->farther_than(points, order, limit, hints, &largest);
        std::vector<int> expected;
        for (int i = 0; i < int(points.size()); ++i)
          if (all[i] > limit) expected.push_back(i);
        REQUIRE(far.size() == expected.size());
        for (std::size_t k = 0; k < far.size(); ++k) {
          CHECK(far[k].point == expected[k]);
          CHECK(far[k].distance == all[far[k].point]);
          int polygon = -1;
          tree->closest_point(points[far[k].point], &polygon);
          CHECK(far[k].polygon == polygon);
        }
        if (!far.empty()) CHECK(largest == by_size.back());
        else CHECK(largest <= limit);
      }
    }
  }
}

TEST_CASE("a triangle mesh's tree names each face by its index and gives its unit normal", "[project]") {
  // A TriMesh's tree keeps no face numbers or normals of its own (one triangle per face, in face
  // order): the closest face of a point just off a face's centroid is that face, and its normal
  // is the face's, outwards on the sphere.
  const TriMesh sphere = make_sphere(2);
  const SurfaceTree tree(sphere);
  int named = 0, normals = 0;
  for (const auto f : sphere.faces()) {
    std::vector<Vec3> corner;
    for (const auto v : sphere.fv_range(f)) corner.push_back(sphere.point(v));
    const Vec3 n = OpenMesh::cross(corner[1] - corner[0], corner[2] - corner[0]).normalized();
    const Vec3 centroid = sphere.calc_face_centroid(f);
    int closest = -1;
    tree.closest_point(centroid + n * 1e-3, &closest);
    named += closest == f.idx();
    normals += (tree.normal(f.idx()) - n).norm() < 1e-12 && OpenMesh::dot(tree.normal(f.idx()), centroid) > 0;
  }
  CHECK(named == int(sphere.n_faces()));
  CHECK(normals == int(sphere.n_faces()));
}

TEST_CASE("a quad corner cut off the input's corner is snapped back onto it", "[project]") {
  const TriMesh input = make_cube(8);
  const SurfaceTree input_tree(input);
  QuadMesh quads = cube_quads();
  const int pulled = 0;
  const Vec3 corner = quads.points[pulled];
  quads.points[pulled] = corner * 0.8;  // 0.17 inside, along the diagonal
  const std::vector<bool> fixed(quads.points.size(), false);
  const double tolerance = 0.05;
  CHECK(snap_to_missed_points(quads, input, input_tree, fixed, tolerance) == 1);
  CHECK(quads.points[pulled] == corner);
  const SurfaceTree quad_tree(quads);
  double gap = 0;
  for (const auto v : input.vertices()) gap = std::max(gap, quad_tree.distance(input.point(v)));
  CHECK(gap < 1e-12);
}

TEST_CASE("snapping keeps the quads when every input point is within the tolerance", "[project]") {
  const TriMesh input = make_cube(8);
  const SurfaceTree input_tree(input);
  QuadMesh quads = cube_quads();
  quads.points[0] *= 0.98;  // the corner cut by 0.017, within the tolerance
  const QuadMesh before = quads;
  CHECK(snap_to_missed_points(quads, input, input_tree, std::vector<bool>(quads.points.size(), false), 0.05) == 0);
  CHECK(quads.points == before.points);
}

TEST_CASE("snapping stays quick when the quads lie far from the input", "[project]") {
  // m3x10_screw's PGP quads at 5000 (the session-12 output: 368 faces, a vertex of valence 112,
  // 30 % of the diagonal off the thread): nearly every input point is a gap, and the vertices of
  // the few polygons nearest them were tried for each (82 s; about 4 s with each vertex tried at
  // most 256 times a round: timed by the run, not asserted). The snapping's own checks still hold:
  // the largest gap grows by no move kept.
  const TriMesh input = load_mesh(std::string(QR_DATA_DIR) + "/m3x10_screw.obj");
  const SurfaceTree input_tree(input);
  QuadMesh quads = read_quad_mesh(std::string(QR_DATA_DIR) + "/m3x10_screw_pgp_quads.obj");
  const double h = 0.217557;  // the run's quad edge length
  auto largest_gap = [&] {
    const SurfaceTree quad_tree(quads);
    double gap = 0;
    for (const auto v : input.vertices()) gap = std::max(gap, quad_tree.distance(input.point(v)));
    return gap;
  };
  const double before = largest_gap();
  snap_to_missed_points(quads, input, input_tree, std::vector<bool>(quads.points.size(), false), 0.5 * h);
  CHECK(largest_gap() <= before);
}
