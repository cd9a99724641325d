// Grid points on the input border whose iso-lines run along it, cut out of real maps: a concave
// border corner on a grid point, and a hole squeezed onto an iso-line (a border cusp). The outward
// push of border vertices puts such a point a few 1e-6 units inside, so its iso-lines along the
// border used to be traced inside, parallel to it: the point got four sectors where the surface
// has fewer, one face walk visited it twice, and the output vertex was a border fan plus a closed
// fan of two faces (docs/remesh.md, "Grid points on the border whose iso-lines run along it").
// The extraction's retry (after a failed first attempt) now ends such iso-lines where they meet
// the border and orders the cuts merged into one grid point around it. A third patch: a hole only
// one grid point's iso-lines reach, in a three-sided cell (session 11).
#include "field/topology.h"
#include "remesh/extract.h"
#include "remesh/metrics.h"
#include "remesh/subdivision.h"
#include "tests/remesh/param_obj.h"

#include <catch2/catch.hpp>

using namespace qr;

namespace {

// Extracts the patch and checks that the output is a manifold with the patch's chi, border loops
// and components; returns the stats.
ExtractStats check_patch(const std::string& name, bool keep_input_faces) {
  const test::Shape s = test::read_param_obj(std::string(QR_DATA_DIR) + "/" + name);
  ExtractOptions options;
  options.keep_input_faces = keep_input_faces;
  ExtractStats stats;
  const QuadMesh q = extract_quads(s.mesh, s.param, options, &stats);
  INFO(stats.failure);
  CHECK(stats.valid);
  const QuadMetrics m = quad_metrics(q, &s.mesh);
  const Topology input = compute_topology(s.mesh);
  int euler = 0, borders = 0;
  for (const Component& c : input.components) {
    euler += c.euler;
    borders += c.borders;
  }
  CHECK(m.euler == euler);
  CHECK(m.borders == borders);
  CHECK(m.components == int(input.components.size()));
  CHECK(m.nonmanifold_edges == 0);
  CHECK(check_subdivision_topology(q).valid);
  return stats;
}

}  // namespace

// b9_multicomponent's input-keeping fallback at 5000 quads: input vertex 290, a 270-degree border
// corner on the grid point (4, 44), its border along u = 4 and v = 44 on both sides (a hole whose
// border the map squeezed onto u = 4). Before: `1 non-manifold vertices, the first at (-30.625,
// 11.4219, -5.0845); chi 0 -> 1` even with the grid point merged into the chain vertex.
TEST_CASE("a grid point at a concave border corner is one border fan", "[extract][border]") {
  const ExtractStats stats = check_patch("b9_corner_grid_point.obj", true);
  CHECK(stats.grid_point_chain_vertices > 0);  // the chain vertex at 290 is the grid point
}

// tower_holes' integer-grid map at 5000 quads: a triangular hole whose three vertices lie on the
// iso-line u = 15 (a cusp with a 360-degree (u, v) fan at one of them), the grid points (15, 0) on
// one of its edges and (15, -1) at a 90-degree corner of it. Before: `1 non-manifold vertices, the
// first at (-1.39082, 7.56486, -1.64157); chi 0 -> 1`.
TEST_CASE("a grid point beside a border cusp is one border fan", "[extract][border]") {
  check_patch("tower_border_cusp.obj", false);
}

// tower_holes' map of the first error-size step at 5000 quads (session 11; the 6th map, step 4,
// in session 9): the same triangular hole, not squeezed onto an iso-line there; the grid point
// (19, 7) at its corner 113 is the only one whose iso-lines reach it (two cuts right at 113), and
// the hole lies in a three-sided cell (a quarter turn of holonomy around it), so the cell's face
// walk goes round the hole and through the grid point twice. Before: `1 non-manifold vertices,
// the first at (-1.42251, 7.56906, -1.63804); chi 0 -> 1` (snap_border found no run start on a
// chain all one grid point's, so nothing was merged, and the split at the grid point made a
// triangle on the hole's three vertices, joined to the rest at the point). Now the chain's run
// is merged into the grid point and the cell split by a diagonal beside the hole.
TEST_CASE("a hole only one grid point's iso-lines reach stays a hole in its cell", "[extract][border]") {
  const ExtractStats stats = check_patch("tower_hole_grid_point.obj", false);
  CHECK(stats.grid_point_chain_vertices > 0);  // the corner 113 is the grid point
  CHECK(stats.hole_corner_splits == 1);
}
