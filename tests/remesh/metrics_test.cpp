// Distances of quad_metrics and max_distance_percent against an input whose distance to the quads
// is known exactly, with the caller's tree of the input and with one built inside.
#include "remesh/metrics.h"
#include "remesh/project.h"
#include "tests/shapes.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

using namespace qr;

namespace {

// n x n quads on the square [0, 4]^2, lifted to z = `lift`.
QuadMesh lifted_grid(int n, double lift) {
  QuadMesh q;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) q.points.push_back(Vec3(4.0 * i / n, 4.0 * j / n, lift));
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i;
      q.faces.push_back({a, a + 1, a + n + 2, a + n + 1});
    }
  return q;
}

}  // namespace

TEST_CASE("quad metrics measure both distances and the mean, with or without the caller's tree", "[metrics]") {
  const TriMesh input = make_grid(12, 12, 4, 4);  // plane z = 0, diagonal 4 sqrt 2
  const double lift = 0.05, percent = 100 * lift / (4 * std::sqrt(2.0));
  const QuadMesh quads = lifted_grid(5, lift);
  const SurfaceTree tree(input);
  const QuadMetrics shared = quad_metrics(quads, &input, &tree);
  const QuadMetrics own = quad_metrics(quads, &input);
  for (const QuadMetrics* m : {&shared, &own}) {
    CHECK(m->quads_to_input == Approx(percent).epsilon(1e-9));
    CHECK(m->input_to_quads == Approx(percent).epsilon(1e-9));
    CHECK(m->mean_input_to_quads == Approx(percent).epsilon(1e-9));
    CHECK(m->flipped_faces == 0);
  }
  CHECK(to_json(shared) == to_json(own));

  // A bump in the quads: the input -> quads maximum sees it, the mean only a share of it.
  QuadMesh bumped = quads;
  bumped.points[3 * 6 + 3][2] += 0.5;
  const QuadMetrics bump = quad_metrics(bumped, &input, &tree);
  CHECK(bump.quads_to_input == Approx(100 * (lift + 0.5) / (4 * std::sqrt(2.0))).epsilon(1e-9));
  CHECK(bump.mean_input_to_quads > percent);
  CHECK(bump.mean_input_to_quads < bump.input_to_quads);

  const std::vector<Vec3> points{Vec3(1, 1, 0.2), Vec3(2, 3, -0.4)};
  CHECK(max_distance_percent(points, input, &tree) == Approx(100 * 0.4 / (4 * std::sqrt(2.0))).epsilon(1e-9));
  CHECK(max_distance_percent(points, input) == max_distance_percent(points, input, &tree));
}

// Attempts are measured without the mean (their input -> quads maximum skipping queries): the same
// figures otherwise, bit for bit, and the mean given apart is the one quad_metrics gives with it. On
// a bumped, twisted grid of a sphere-sized input (enough points for the chunks on the cores).
TEST_CASE("quad metrics without the mean give the same figures, and the mean apart is the same", "[metrics]") {
  const TriMesh input = make_grid(120, 120, 4, 4);
  QuadMesh quads = lifted_grid(30, 0.02);
  for (std::size_t v = 0; v < quads.points.size(); ++v)
    quads.points[v][2] += 0.1 * std::sin(0.7 * double(v)) * std::cos(quads.points[v][0]);
  const SurfaceTree tree(input);
  const QuadMetrics with = quad_metrics(quads, &input, &tree);
  const QuadMetrics without = quad_metrics(quads, &input, &tree, false);
  CHECK(to_json(with) == to_json(without));
  CHECK(without.input_to_quads == with.input_to_quads);
  CHECK(without.quads_to_input == with.quads_to_input);
  CHECK(without.mean_input_to_quads == 0);
  CHECK(with.mean_input_to_quads > 0);
  CHECK(mean_input_to_quads(quads, input) == with.mean_input_to_quads);
  CHECK(mean_input_to_quads(QuadMesh{}, input) == 0);
}

TEST_CASE("the largest distance of many points, queried on the cores, is the largest of their distances", "[metrics]") {
  // Enough points for the chunked queries (kTreeQueriesSerialBelow); the farthest one is put in the
  // last chunk, so a maximum that missed a chunk would not find it.
  const TriMesh input = make_grid(12, 12, 4, 4);
  const SurfaceTree tree(input);
  std::vector<Vec3> points;
  for (int i = 0; i < 3 * int(kTreeQueriesSerialBelow); ++i)
    points.push_back(Vec3(4.0 * (i % 97) / 96, 4.0 * (i % 89) / 88, 0.01 * std::sin(double(i))));
  points[points.size() - 5][2] = 0.3;
  double largest = 0;
  for (const Vec3& p : points) largest = std::max(largest, tree.distance(p));
  CHECK(largest == Approx(0.3).epsilon(1e-12));
  CHECK(max_distance_percent(points, input, &tree) == 100 * largest / (4 * std::sqrt(2.0)));
}

TEST_CASE("border corners are compared with the border valences", "[metrics]") {
  // A 4 x 4 grid of quads: its 4 corners have valence 2, its other border vertices 3.
  const QuadMesh q = lifted_grid(4, 0);
  const QuadMetrics m = quad_metrics(q);
  const std::vector<Singularity> corners{{0, 1}, {4, 1}, {20, 1}, {24, 1}};
  const nlohmann::json exact = border_corner_check(m, corners);
  CHECK(exact["excess"] == 0);
  CHECK(exact["missing"] == 0);
  CHECK(exact["found"] == nlohmann::json{{"2", 4}});
  const nlohmann::json none = border_corner_check(m, {});
  CHECK(none["excess"] == 4);
  CHECK(none["missing"] == 0);
  std::vector<Singularity> concave = corners;
  concave.push_back({2, -1});  // a valence-4 border vertex the quads do not have
  CHECK(border_corner_check(m, concave)["missing"] == 1);
}

TEST_CASE("limit_distance pulls the vertices farther than the bound onto it, towards their closest points", "[metrics][project]") {
  const TriMesh reference = make_grid(12, 12, 4, 4);  // plane z = 0
  const SurfaceTree tree(reference);
  QuadMesh quads = lifted_grid(4, 0.05);
  int far = 0;
  for (std::size_t v = 0; v < quads.points.size(); v += 3) quads.points[v][2] = 0.3, ++far;  // lifted above the bound
  quads.points[1][2] = -0.2, ++far;                                                       // below the plane
  const QuadMesh before = quads;
  CHECK(limit_distance(quads, tree, 0.1) == far);
  for (std::size_t v = 0; v < quads.points.size(); ++v) {
    const Vec3 &p = quads.points[v], &q = before.points[v];
    CHECK(p[0] == Approx(q[0]));  // the closest point of the plane is straight below: only z moves
    CHECK(p[1] == Approx(q[1]));
    CHECK(p[2] == Approx(std::clamp(q[2], -0.1, 0.1)));
  }
  CHECK(limit_distance(quads, tree, 0.1 + 1e-12) == 0);  // nothing left to move
}
