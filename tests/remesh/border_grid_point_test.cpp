// Known failures (hidden: run with `test_remesh "[.known-failure]"`), cut out of real maps for the
// next fix: a grid point at a border vertex whose border runs along two of its iso-lines. The
// extractor traces all four iso-lines of such a point as inside ones (the outward push of the
// border puts the point just inside), so its four sectors do not match the surface's fan there and
// one face walk visits it twice; the output vertex is then a border fan plus a closed fan of two
// faces (docs/remesh.md, session 8, "Why tower_holes and b9_multicomponent still fail").
#include "remesh/extract.h"
#include "tests/remesh/param_obj.h"

#include <catch2/catch.hpp>

using namespace qr;

namespace {

ExtractStats extract_patch(const std::string& name, bool keep_input_faces) {
  const test::Shape s = test::read_param_obj(std::string(QR_DATA_DIR) + "/" + name);
  ExtractOptions options;
  options.keep_input_faces = keep_input_faces;
  ExtractStats stats;
  extract_quads(s.mesh, s.param, options, &stats);
  return stats;
}

}  // namespace

// b9_multicomponent's input-keeping fallback at 5000 quads: input vertex 290, a 270-degree border
// corner on the grid point (4, 44). Today: `1 non-manifold vertices, the first at (-30.625, 11.4219,
// -5.0845); chi 0 -> 1` even with the grid point merged into the chain vertex.
TEST_CASE("a grid point at a concave border corner is one border fan", "[.known-failure]") {
  const ExtractStats stats = extract_patch("b9_corner_grid_point.obj", true);
  INFO(stats.failure);
  CHECK(stats.valid);
}

// tower_holes' integer-grid map at 5000 quads: a border vertex with a 360-degree (u, v) fan (a cusp)
// beside the grid point (15, 0). Today: `1 non-manifold vertices, the first at (-1.39082, 7.56486,
// -1.64157); chi 0 -> 1` (valid only with keep_input_faces, which keeps the input's faces there).
TEST_CASE("a grid point beside a border cusp is one border fan", "[.known-failure]") {
  const ExtractStats stats = extract_patch("tower_border_cusp.obj", false);
  INFO(stats.failure);
  CHECK(stats.valid);
}
