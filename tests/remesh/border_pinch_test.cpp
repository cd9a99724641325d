// A border vertex lying exactly on a grid point (an integer-grid map puts hole borders on iso-lines):
// the outward push of border vertices puts the grid point a few 1e-6 grid units inside, and the
// output used to have both the border chain's vertex there and the grid point, one point of the
// surface with a border fan and a closed fan (non-manifold, or chi changed). The patch is a real
// map's (elephant_with_holes at 2000 quads), cut around the vertex that failed validation.
#include "remesh/extract.h"
#include "remesh/metrics.h"
#include "remesh/subdivision.h"
#include "tests/remesh/param_obj.h"

#include <catch2/catch.hpp>

using namespace qr;

TEST_CASE("a border vertex on a grid point is one output vertex: manifold, the input's chi", "[extract][border]") {
  const test::Shape s = test::read_param_obj(std::string(QR_DATA_DIR) + "/elephant_border_pinch.obj");
  const TriMesh& mesh = s.mesh;
  ExtractStats stats;
  const QuadMesh q = extract_quads(mesh, s.param, &stats);
  INFO(stats.failure);
  CHECK(stats.valid);
  CHECK(stats.grid_point_chain_vertices > 0);
  const QuadMetrics m = quad_metrics(q, &mesh);
  CHECK(m.euler == int(mesh.n_vertices()) - int(mesh.n_edges()) + int(mesh.n_faces()));
  CHECK(m.nonmanifold_edges == 0);
  CHECK(m.components == 1);
  CHECK(check_subdivision_topology(q).valid);
}
