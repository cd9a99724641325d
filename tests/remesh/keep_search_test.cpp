// The search for the input faces to keep (remesh/extract.cpp, search_kept_faces): where no map
// covers every handle, attempt 3 (the regions that are not disks keep the input's faces) loses
// the handles the grid does not see, and attempt 4 keeps every face of a component of genus > 0
// (its grid piece is never a disk). The search keeps the input's faces only in blocks around the
// places that fail, so the output keeps the input's topology with the map's quads elsewhere.
#include "remesh/extract.h"
#include "remesh/metrics.h"
#include "tests/remesh/param_obj.h"
#include "field/topology.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <functional>

using namespace qr;

TEST_CASE("handles thinner than a quad keep the input's faces only around them", "[extract][keep]") {
  // A patch of boot.obj's integer-grid map at 5000 quads (2281 faces within 0.03 of a group of lace
  // eyelets, h = 0.0055; genus 5, 3 border loops, chi -11; `data/boot_thin_handles.obj`). Before the
  // search: the map alone gives no faces, attempt 3 `chi -11 -> -6; border loops 3 -> 2`, attempt 4
  // is valid but all 2281 faces are the input's triangles (no quad).
  const test::Shape shape = test::read_param_obj(std::string(QR_DATA_DIR) + "/boot_thin_handles.obj");
  const Topology input = compute_topology(shape.mesh);
  REQUIRE(input.components.size() == 1);
  REQUIRE(input.components[0].genus == 5);
  ExtractOptions options;
  ExtractStats before;
  extract_quads(shape.mesh, shape.param, options, &before);
  CHECK_FALSE(before.valid);

  options.keep_input_faces = true;
  ExtractStats stats;
  const QuadMesh q = extract_quads(shape.mesh, shape.param, options, &stats);
  QuadMetrics k = quad_metrics(q, &shape.mesh);
  CHECK(stats.valid);
  CHECK(stats.failure.empty());
  CHECK(k.euler == input.components[0].euler);
  CHECK(k.genus == 5);
  CHECK(k.borders == 3);
  CHECK(k.components == 1);
  CHECK(k.nonmanifold_edges == 0);
  // The map's quads stay away from the kept blocks: at least 100 quads (attempt 4: none), and at most
  // half the input's faces kept as they are.
  CHECK(k.faces_by_size[4] >= 100);
  CHECK(stats.kept_input_faces > 0);
  CHECK(stats.kept_input_faces <= int(shape.mesh.n_faces()) / 2);
  // The kept faces' vertices, in increasing order: at least a triangle's, at most every vertex of
  // the kept faces (3 each); none where nothing is kept.
  const std::vector<int>& kept = stats.kept_input_vertices;
  CHECK(kept.size() >= 3);
  CHECK(int(kept.size()) <= 3 * stats.kept_input_faces);
  CHECK(std::adjacent_find(kept.begin(), kept.end(), std::greater_equal<int>()) == kept.end());
  CHECK(kept.front() >= 0);
  CHECK(kept.back() < int(shape.mesh.n_vertices()));
  CHECK(before.kept_input_vertices.empty());
  // Deterministic: the same input gives the same mesh.
  ExtractStats again;
  const QuadMesh r = extract_quads(shape.mesh, shape.param, options, &again);
  CHECK(r.faces == q.faces);
  CHECK(r.points == q.points);
}

namespace {
// Two shapes side by side as one mesh (b's vertices moved by `shift`), each face with its own map.
test::Shape side_by_side(const test::Shape& a, const test::Shape& b, const Vec3& shift) {
  test::Shape s;
  for (auto v : a.mesh.vertices()) s.mesh.add_vertex(a.mesh.point(v));
  for (auto v : b.mesh.vertices()) s.mesh.add_vertex(b.mesh.point(v) + shift);
  const int na = int(a.mesh.n_vertices()), fa = int(a.mesh.n_faces());
  for (const test::Shape* part : {&a, &b})
    for (auto f : part->mesh.faces()) {
      std::vector<TriMesh::VertexHandle> corners;
      for (auto v : part->mesh.fv_range(f)) corners.push_back(TriMesh::VertexHandle(v.idx() + (part == &b ? na : 0)));
      s.mesh.add_face(corners);
    }
  auto uv_at = [&](int f, int v) {
    const test::Shape& part = f < fa ? a : b;
    const auto face = OpenMesh::FaceHandle(f < fa ? f : f - fa);
    for (auto h : part.mesh.fh_range(face))
      if (h.to().idx() == (f < fa ? v : v - na)) return part.param.halfedge_uv[h.idx()];
    throw std::logic_error("vertex not in face");
  };
  s.param = test::make_param(s.mesh, uv_at, [&](int f) { return f < fa ? a.param.singular[f] : b.param.singular[f - fa]; },
                             a.param.edge_length);
  return s;
}
}  // namespace

TEST_CASE("a component whose cells wrap its tube keeps its faces, the other its quads", "[extract][keep]") {
  // A torus with a 12 x 6 grid, and beside it (10 units along x) one whose tube is one grid unit
  // around: its cells wrap the tube and the face walk loses it (components 2 -> 1, at every attempt
  // before the input's faces are kept). Attempt 4 keeps every face of both (each is a grid piece of
  // genus 1, not a disk): valid, no quad. The search keeps faces of the thin torus only.
  const test::Shape shape =
      side_by_side(test::torus(24, 12, 12, 6, true), test::torus(24, 12, 12, 1, true), Vec3(10, 0, 0));
  ExtractOptions options;
  ExtractStats before;
  extract_quads(shape.mesh, shape.param, options, &before);
  CHECK(before.failure == "components 2 -> 1");

  options.keep_input_faces = true;
  ExtractStats stats;
  const QuadMesh q = extract_quads(shape.mesh, shape.param, options, &stats);
  QuadMetrics k = quad_metrics(q, &shape.mesh);
  CHECK(stats.valid);
  CHECK(k.euler == 0);
  CHECK(k.components == 2);
  CHECK(k.borders == 0);
  CHECK(k.nonmanifold_edges == 0);
  CHECK(stats.kept_input_faces > 0);
  CHECK(stats.kept_input_faces <= 576);  // the thin torus's faces at most
  // The torus with room for quads is its 12 x 6 grid, exactly as extracted alone.
  int near = 0, near_quads = 0;
  for (const auto& f : q.faces) {
    double x = 0;
    for (int v : f) x += q.points[v][0] / double(f.size());
    if (x > 5) continue;
    ++near;
    near_quads += f.size() == 4;
  }
  CHECK(near == 12 * 6);
  CHECK(near_quads == 12 * 6);
}
