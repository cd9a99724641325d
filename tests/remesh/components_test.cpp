// Quads placed on and judged against their own component of the surface (remesh/components.h):
// two plates facing each other across a gap, quads lifted off their own plate towards the other.
#include "field/mesh.h"
#include "remesh/components.h"
#include "remesh/metrics.h"
#include "remesh/project.h"

#include <catch2/catch.hpp>
#include "tests/remesh/quad_grid.h"

using namespace qr;

namespace {

constexpr int kCells = 4;
constexpr double kGap = 0.1;     // between the plates
constexpr double kLift = 0.07;   // of the lower plate's quads: nearer the upper plate than their own

// Two components: the square [-1, n + 1]^2 at z = 0 facing +z, and the same at z = kGap facing -z.
TriMesh plates() {
  TriMesh m;
  for (const double z : {0.0, kGap}) {
    const auto a = m.add_vertex(Vec3(-1, -1, z)), b = m.add_vertex(Vec3(kCells + 1, -1, z)),
               c = m.add_vertex(Vec3(kCells + 1, kCells + 1, z)), d = m.add_vertex(Vec3(-1, kCells + 1, z));
    if (z == 0) m.add_face(a, b, c), m.add_face(a, c, d);
    else m.add_face(a, c, b), m.add_face(a, d, c);
  }
  return m;
}

// The quads of both plates: the lower grid lifted by kLift (facing +z, as placed by a coarse map),
// then the upper one on its plate, facing -z.
QuadMesh plate_quads() {
  QuadMesh q = test::quad_grid(kCells);
  for (Vec3& p : q.points) p[2] = kLift;
  const QuadMesh upper = test::quad_grid(kCells);
  const int offset = int(q.points.size());
  for (Vec3 p : upper.points) q.points.push_back(Vec3(p[0], p[1], kGap));
  for (const auto& face : upper.faces)
    q.faces.push_back({face[0] + offset, face[3] + offset, face[2] + offset, face[1] + offset});
  return q;
}
}  // namespace

TEST_CASE("components: each quad component lies on the surface component it stands for", "[components]") {
  const TriMesh input = plates();
  const SurfaceTree whole(input);
  const SurfaceComponents parts = surface_components(input);
  REQUIRE(parts.meshes.size() == 2);
  CHECK(parts.face_component == std::vector<int>{0, 0, 1, 1});
  const QuadMesh quads = plate_quads();
  const QuadComponents components = quad_components(quads);
  REQUIRE(components.count == 2);
  // Lifted by kLift the lower grid's vertices are all nearer the upper plate: both grids vote for
  // it, no correspondence, and the whole surface serves.
  CHECK(components_lying_on(quads, components, whole, parts).empty());
  // Lifted by less than half the gap the lower grid is nearer its own plate: one for one.
  QuadMesh near = quads;
  for (std::size_t v = 0; v < test::quad_grid(kCells).points.size(); ++v) near.points[v][2] = 0.3 * kGap;
  CHECK(components_lying_on(near, quad_components(near), whole, parts) == std::vector<int>{0, 1});
}

TEST_CASE("components: quads are judged against, and projected onto, their own component", "[components]") {
  const TriMesh input = plates();
  const SurfaceTree whole(input);
  const SurfaceComponents parts = surface_components(input);
  // The lower grid at 0.3 gap, the corners of its cell (1, 1) lifted to 0.9 gap: that cell's centroid
  // and those of the four cells beside it are nearer the upper plate, which faces them.
  QuadMesh quads = plate_quads();
  const std::size_t lower = test::quad_grid(kCells).points.size();
  for (std::size_t v = 0; v < lower; ++v) quads.points[v][2] = 0.3 * kGap;
  const std::vector<int> lifted{1 * (kCells + 1) + 1, 1 * (kCells + 1) + 2, 2 * (kCells + 1) + 1, 2 * (kCells + 1) + 2};
  for (const int v : lifted) quads.points[v][2] = 0.9 * kGap;
  int flipped_on_whole = 0;
  for (const auto& face : quads.faces) flipped_on_whole += flipped_face(quads, face, whole);
  CHECK(flipped_on_whole == 5);
  const std::vector<const SurfaceTree*> judged = face_surfaces(quads, whole, parts);
  for (std::size_t f = 0; f < quads.faces.size(); ++f) CHECK(judged[f] == &parts.trees[f < kCells * kCells ? 0 : 1]);
  CHECK(quad_metrics(quads, &input).flipped_faces == 0);

  // Through the whole tree the lifted vertices would land on the upper plate; per component they go
  // back to their own.
  for (const int v : lifted) CHECK(whole.closest_point(quads.points[v])[2] == Approx(kGap));
  const QuadComponents components = quad_components(quads);
  const std::vector<int> lying_on = components_lying_on(quads, components, whole, parts);
  REQUIRE(lying_on == std::vector<int>{0, 1});
  for_each_component(quads, components, [&](QuadMesh& piece, const std::vector<int>& vertex, int c) {
    CHECK(piece.points.size() == vertex.size());
    CHECK(piece.faces.size() == std::size_t(kCells * kCells));
    project_onto(piece, parts.trees[lying_on[c]]);
  });
  for (std::size_t v = 0; v < quads.points.size(); ++v)
    CHECK(quads.points[v][2] == Approx(v < lower ? 0.0 : kGap).margin(1e-12));
}

TEST_CASE("components: a surface of one component has no parts and the whole serves", "[components]") {
  const QuadMesh grid = test::quad_grid(3);
  TriMesh plane;
  const auto a = plane.add_vertex(Vec3(-1, -1, 0)), b = plane.add_vertex(Vec3(4, -1, 0));
  const auto c = plane.add_vertex(Vec3(4, 4, 0)), d = plane.add_vertex(Vec3(-1, 4, 0));
  plane.add_face(a, b, c);
  plane.add_face(a, c, d);
  const SurfaceTree whole(plane);
  const SurfaceComponents parts = surface_components(plane);
  CHECK(parts.meshes.empty());
  for (const SurfaceTree* t : face_surfaces(grid, whole, parts)) CHECK(t == &whole);
}
