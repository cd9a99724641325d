// The untangling pass (remesh/untangle.h): folded quads unfolded on the surface, borders and fixed
// vertices held, an untangled mesh left as it is.
#include "field/mesh.h"
#include "remesh/metrics.h"
#include "remesh/project.h"
#include "remesh/quad_io.h"
#include "remesh/untangle.h"

#include <catch2/catch.hpp>
#include "tests/remesh/quad_grid.h"
#include <cmath>

using namespace qr;

namespace {

// The plane z = 0 as two triangles covering [-1, n + 1]^2 (normal +z).
TriMesh plane(int n) {
  TriMesh m;
  const auto a = m.add_vertex(Vec3(-1, -1, 0)), b = m.add_vertex(Vec3(n + 1, -1, 0)), c = m.add_vertex(Vec3(n + 1, n + 1, 0)),
             d = m.add_vertex(Vec3(-1, n + 1, 0));
  m.add_face(a, b, c);
  m.add_face(a, c, d);
  return m;
}

int flipped(const QuadMesh& q, const TriMesh& input) { return quad_metrics(q, &input).flipped_faces; }
}  // namespace

TEST_CASE("untangle: a vertex dragged across its neighbour is moved back into its kernel", "[untangle]") {
  const int n = 6;
  QuadMesh q = test::quad_grid(n);
  const TriMesh input = plane(n);
  const SurfaceTree tree(input);
  // Vertex (3, 3) dragged past (4, 3) and (5, 3): two quads fold over.
  const int v = 3 * (n + 1) + 3;
  q.points[v] = Vec3(5.8, 3.4, 0);
  const QuadMesh before = q;
  const int folded = flipped(q, input) + quad_metrics(q).degenerate_faces;
  REQUIRE(folded > 0);
  const UntangleStats stats = untangle(q, tree, input, tree, {});
  CHECK(stats.flipped_before + stats.degenerate_before == folded);
  CHECK(stats.flipped_after == 0);
  CHECK(stats.degenerate_after == 0);
  CHECK(flipped(q, input) == 0);
  CHECK(quad_metrics(q).degenerate_faces == 0);
  CHECK(stats.moved_vertices >= 1);
  // Every vertex stays on the plane; the dragged one came back towards its place.
  for (const Vec3& p : q.points) CHECK(std::abs(p[2]) < 1e-12);
  CHECK((q.points[v] - Vec3(3, 3, 0)).norm() < (before.points[v] - Vec3(3, 3, 0)).norm());
  // The result is the same on a second run from the same start (deterministic).
  QuadMesh again = before;
  untangle(again, tree, input, tree, {});
  CHECK(again.points == q.points);
}

TEST_CASE("untangle: border and fixed vertices do not move", "[untangle]") {
  const int n = 8;
  QuadMesh q = test::quad_grid(n);
  const TriMesh input = plane(n);
  const SurfaceTree tree(input);
  // A border vertex pulled inwards past its inner neighbours, an interior vertex folded and held.
  const int border = 3, held = 5 * (n + 1) + 5;
  q.points[border] = Vec3(3.2, 2.5, 0);
  q.points[held] = Vec3(7.2, 5.4, 0);
  std::vector<bool> fixed(q.points.size(), false);
  fixed[held] = true;
  const QuadMesh before = q;
  REQUIRE(flipped(q, input) > 0);
  const UntangleStats stats = untangle(q, tree, input, tree, fixed);
  CHECK(q.points[border] == before.points[border]);
  CHECK(q.points[held] == before.points[held]);
  for (int i = 0; i <= n; ++i) {
    CHECK(q.points[i] == before.points[i]);  // the bottom border row
    CHECK(q.points[n * (n + 1) + i] == before.points[n * (n + 1) + i]);
  }
  // The neighbours moved instead, and fewer faces are folded.
  CHECK(stats.flipped_after + stats.degenerate_after < stats.flipped_before + stats.degenerate_before);
  CHECK(flipped(q, input) == stats.flipped_after);
}

TEST_CASE("untangle: a mesh without a flipped face is not touched", "[untangle]") {
  const int n = 5;
  QuadMesh q = test::quad_grid(n);
  // An irregular but unfolded grid: every interior vertex jittered by a fixed pattern.
  for (int j = 1; j < n; ++j)
    for (int i = 1; i < n; ++i) q.points[j * (n + 1) + i] += Vec3(0.3 * std::sin(i * 7.0 + j), 0.3 * std::cos(j * 5.0 + i), 0);
  const TriMesh input = plane(n);
  const SurfaceTree tree(input);
  REQUIRE(flipped(q, input) == 0);
  const QuadMesh before = q;
  const UntangleStats stats = untangle(q, tree, input, tree, {});
  CHECK(stats.flipped_before == 0);
  CHECK(stats.moved_vertices == 0);
  CHECK(stats.rounds == 0);
  CHECK(q.points == before.points);
  CHECK(q.faces == before.faces);
}

TEST_CASE("untangle: decimated_knight's quads at 5000 (main's output) lose flipped faces, not distance", "[untangle]") {
  // The quads were placed on conditioning's rounded surface; here the file's facets are both the
  // surface they go back onto and the one they are judged against.
  const TriMesh input = load_mesh(std::string(QR_DATA_DIR) + "/decimated_knight.obj");
  const SurfaceTree tree(input);
  QuadMesh q = read_quad_mesh(std::string(QR_DATA_DIR) + "/decimated_knight_quads_5000.obj");
  const QuadMetrics before = quad_metrics(q, &input, &tree);
  REQUIRE(before.flipped_faces > 0);
  const UntangleStats stats = untangle(q, tree, input, tree, {});
  const QuadMetrics after = quad_metrics(q, &input, &tree);
  CHECK(stats.flipped_before == before.flipped_faces);
  CHECK(stats.flipped_after == after.flipped_faces);
  CHECK(after.flipped_faces < before.flipped_faces);
  CHECK(after.degenerate_faces <= before.degenerate_faces);
  CHECK(std::max(after.quads_to_input, after.input_to_quads) <= std::max(before.quads_to_input, before.input_to_quads) * 1.02);
  CHECK(after.faces_by_size == before.faces_by_size);
  CHECK(after.euler == before.euler);
}

TEST_CASE("untangle: a fold two vertices deep opens by the joint moves", "[untangle]") {
  const int n = 8;
  QuadMesh q = test::quad_grid(n);
  const TriMesh input = plane(n);
  const SurfaceTree tree(input);
  // Vertices (2..4, 4) pulled 1.7 down, below row 3: the quads between the two rows fold over, and
  // each pulled vertex alone cannot go back past row 3 within its move limit while its neighbours
  // stay (the single-vertex moves left 2 of the 2 flipped).
  for (int i = 2; i <= 4; ++i) q.points[4 * (n + 1) + i] += Vec3(0, -1.7, 0);
  const QuadMesh before = q;
  REQUIRE(flipped(q, input) == 2);
  const UntangleStats stats = untangle(q, tree, input, tree, {});
  CHECK(stats.flipped_before == 2);
  CHECK(stats.flipped_after == 0);
  CHECK(flipped(q, input) == 0);
  CHECK(quad_metrics(q).degenerate_faces == 0);
  // No corner folded (no bowtie left or made), every vertex on the plane, borders where they were.
  for (const auto& face : q.faces)
    for (std::size_t at = 0; at < face.size(); ++at) {
      const Vec3 v = q.points[face[at]], next = q.points[face[(at + 1) % 4]], prev = q.points[face[(at + 3) % 4]];
      CHECK(OpenMesh::cross(next - v, prev - v)[2] > 0);
    }
  for (const Vec3& p : q.points) CHECK(std::abs(p[2]) < 1e-12);
  for (int i = 0; i <= n; ++i) CHECK(q.points[i] == before.points[i]);
  QuadMesh again = before;
  untangle(again, tree, input, tree, {});
  CHECK(again.points == q.points);
}
