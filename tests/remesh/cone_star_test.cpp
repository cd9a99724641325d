// A cone's star reaching past grid points (issue #5): on a coarse cube whose corner cells span
// several grid units, the singular faces around each corner hold grid points. They must stay
// vertices of the grid, so that each corner (index 1/4) becomes one valence-3 vertex and no other
// vertex is irregular.
#include "remesh/extract.h"
#include "remesh/metrics.h"
#include "tests/remesh/synthetic.h"

#include <catch2/catch.hpp>
#include <cmath>

using namespace qr;

TEST_CASE("cube with corner stars wider than a grid cell: 8 valence-3 vertices, all quads", "[extract][cones]") {
  // (cells per side, grid units per side): 2, 7/3 and 2.5 grid units per cell.
  for (const auto [k, N] : {std::array<int, 2>{2, 4}, {3, 7}, {4, 10}}) {
    const auto shape = test::cube(k, N);
    ExtractOptions options;
    for (auto v : shape.mesh.vertices()) {
      const Vec3 p = shape.mesh.point(v);
      if ((p[0] == 0 || p[0] == 1) && (p[1] == 0 || p[1] == 1) && (p[2] == 0 || p[2] == 1))
        options.singularities.push_back({v.idx(), 1});
    }
    REQUIRE(options.singularities.size() == 8);
    ExtractStats stats;
    const QuadMesh q = extract_quads(shape.mesh, shape.param, options, &stats);
    QuadMetrics m = quad_metrics(q, &shape.mesh);
    INFO("cube " << k << " cells, " << N << " grid units per side");
    CHECK(stats.valid);
    CHECK(stats.refined_cones == 8);
    CHECK(m.faces_by_size.size() == 1);
    CHECK(m.faces_by_size[4] == 6 * N * N);
    CHECK(m.irregular_interior == 8);
    CHECK(m.interior_valence[3] == 8);
    CHECK(m.euler == 2);
    CHECK(m.nonmanifold_edges == 0);
    CHECK(m.flipped_faces == 0);
    CHECK(m.degenerate_faces == 0);
    for (const auto& p : q.points)  // every vertex on a grid point of its side, the corners on the cube's
      CHECK(std::abs(p[0] * N - std::round(p[0] * N)) + std::abs(p[1] * N - std::round(p[1] * N)) +
                std::abs(p[2] * N - std::round(p[2] * N)) < 1e-5);
  }
}

TEST_CASE("cone stars are left as they are when they hold no other grid point", "[extract][cones]") {
  const auto shape = test::cube(8, 4);  // half a grid unit per cell: the corner stars hold no grid point
  ExtractOptions options;
  for (auto v : shape.mesh.vertices()) {
    const Vec3 p = shape.mesh.point(v);
    if ((p[0] == 0 || p[0] == 1) && (p[1] == 0 || p[1] == 1) && (p[2] == 0 || p[2] == 1))
      options.singularities.push_back({v.idx(), 1});
  }
  ExtractStats stats;
  const QuadMesh q = extract_quads(shape.mesh, shape.param, options, &stats);
  const QuadMetrics m = quad_metrics(q, &shape.mesh);
  CHECK(stats.refined_cones == 0);
  CHECK(m.faces_by_size.at(4) == 6 * 16);
  CHECK(m.irregular_interior == 8);
}
