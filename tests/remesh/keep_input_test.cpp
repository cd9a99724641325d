// The last fallbacks of extraction (ExtractOptions::keep_input_faces): singular regions that are not
// disks, then all regions, keep the input's own faces, so the output has the input's topology
// whatever the map. Before, such a region (a band around a handle: features or cones closer than a
// quad apart on a CAD part) was grown and closed by a disk, which changed the genus, or swallowed
// the whole surface and nothing was extracted.
#include "remesh/extract.h"
#include "remesh/metrics.h"
#include "tests/remesh/synthetic.h"

#include <catch2/catch.hpp>

using namespace qr;

namespace {
// The torus of test::torus (24 x 12 cells, 12 x 6 grid units) with the faces of the cells
// `singular(i, j)` flagged singular (faces are made cell by cell, two per cell, i fastest).
test::Shape torus_with(const std::function<bool(int i, int j)>& singular) {
  test::Shape s = test::torus(24, 12, 12, 6, true);
  for (auto f : s.mesh.faces()) {
    const int cell = f.idx() / 2;
    s.param.singular[f.idx()] = singular(cell % 24, cell / 24);
  }
  return s;
}

void check_topology(const QuadMesh& q, const TriMesh& input, const ExtractStats& stats) {
  const QuadMetrics k = quad_metrics(q, &input);
  CHECK(stats.valid);
  CHECK(k.euler == 0);
  CHECK(k.genus == 1);
  CHECK(k.borders == 0);
  CHECK(k.components == 1);
  CHECK(k.nonmanifold_edges == 0);
  CHECK(k.flipped_faces == 0);
}
}  // namespace

TEST_CASE("a singular band around a torus's tube keeps the genus with the input's faces", "[extract][keep]") {
  // Cells 5..6 around the tube: an annulus no disk can close (and no growth makes a disk).
  const auto shape = torus_with([](int i, int) { return i == 5 || i == 6; });
  ExtractOptions options;
  ExtractStats before;
  extract_quads(shape.mesh, shape.param, options, &before);
  CHECK_FALSE(before.valid);  // joins and polygons: the genus is lost
  // The failure names the checks: grown around the tube until it covers the torus, the band leaves no face.
  CHECK(before.failure == "no faces; components 1 -> 0");

  options.keep_input_faces = true;
  ExtractStats stats;
  const QuadMesh q = extract_quads(shape.mesh, shape.param, options, &stats);
  check_topology(q, shape.mesh, stats);
  CHECK(stats.input_regions == 1);
  // The grid away from the band stays: 12 x 6 units over 24 x 12 cells, the band 2 cells = 1 unit
  // wide, so at least 10 x 6 quads remain, and the band's 48 triangles are kept (with the cuts of
  // the iso-lines on their sides).
  QuadMetrics k = quad_metrics(q, &shape.mesh);
  CHECK(k.faces_by_size[4] >= 10 * 6);
  int polygons = 0;
  for (const auto& [size, count] : k.faces_by_size) polygons += size != 4 ? count : 0;
  CHECK(polygons >= 48);
}

TEST_CASE("a singular band along the tube and one around it (a cross) keep the genus", "[extract][keep]") {
  const auto shape = torus_with([](int i, int j) { return i == 5 || j == 3; });
  ExtractOptions options;
  options.keep_input_faces = true;
  ExtractStats stats;
  const QuadMesh q = extract_quads(shape.mesh, shape.param, options, &stats);
  check_topology(q, shape.mesh, stats);
  CHECK(stats.input_regions >= 1);
}

TEST_CASE("a wholly singular surface comes out as its own faces, not empty", "[extract][keep]") {
  const auto shape = torus_with([](int, int) { return true; });
  ExtractOptions options;
  ExtractStats before;
  CHECK(extract_quads(shape.mesh, shape.param, options, &before).faces.empty());
  CHECK(before.failure == "no faces; components 1 -> 0");

  options.keep_input_faces = true;
  ExtractStats stats;
  const QuadMesh q = extract_quads(shape.mesh, shape.param, options, &stats);
  check_topology(q, shape.mesh, stats);
  CHECK(q.faces.size() == shape.mesh.n_faces());
  CHECK(q.points.size() == shape.mesh.n_vertices());
}

TEST_CASE("a valid map is extracted the same with keep_input_faces", "[extract][keep]") {
  const auto shape = torus_with([](int, int) { return false; });
  ExtractOptions options;
  options.keep_input_faces = true;
  ExtractStats stats;
  const QuadMesh q = extract_quads(shape.mesh, shape.param, options, &stats);
  check_topology(q, shape.mesh, stats);
  CHECK(stats.input_regions == 0);
  CHECK(stats.failure.empty());
  CHECK(q.faces.size() == 12 * 6);
}

TEST_CASE("a part smaller than a cell keeps its own face when regions keep the input's faces", "[extract][keep]") {
  // The torus with a band around its tube (a region kept as the input's faces) and a lone triangle
  // of 0.06 cells beside it with its grid point at a corner (b9_multicomponent --no-conditioning).
  // It made no whole cell and was lost (components 2 -> 1), so every region, the torus's grid
  // too, kept the input's faces (no quads); now the triangle is kept as it is.
  test::Shape s = torus_with([](int i, int) { return i == 5 || i == 6; });
  const auto a = s.mesh.add_vertex(Vec3(5, 0, 0)), b = s.mesh.add_vertex(Vec3(4.5, 0, 0)),
             c = s.mesh.add_vertex(Vec3(4.5, -0.3, 0));
  const auto f = s.mesh.add_face(a, b, c);
  s.param.halfedge_uv.resize(s.mesh.n_halfedges());
  s.param.transition.resize(s.mesh.n_edges());
  s.param.singular.push_back(false);
  for (auto h : s.mesh.fh_range(f)) {
    const auto v = s.mesh.to_vertex_handle(h);
    s.param.halfedge_uv[h.idx()] = v == a ? UV{0.45, 0} : v == b ? UV{0, 0} : UV{0, -0.28};
  }
  ExtractOptions options;
  options.keep_input_faces = true;
  ExtractStats stats;
  const QuadMesh q = extract_quads(s.mesh, s.param, options, &stats);
  CHECK(stats.valid);
  CHECK(stats.failure.empty());
  QuadMetrics k = quad_metrics(q, &s.mesh);
  CHECK(k.components == 2);
  CHECK(k.euler == 1);
  CHECK(k.borders == 1);
  CHECK(k.faces_by_size[3] >= 1);
  CHECK(k.faces_by_size[4] >= 10 * 6);  // the torus's grid away from the band stays quads
}
