#include "remesh/extract.h"
#include "remesh/metrics.h"
#include "tests/remesh/synthetic.h"

#include <catch2/catch.hpp>

using namespace qr;

namespace {
Parameterization planar(const TriMesh& mesh, double h, double shift = 0) {
  return test::make_param(
      mesh, [&](int, int v) { const Vec3 p = mesh.point(TriMesh::VertexHandle(v)); return UV{p[0] / h + shift, p[1] / h + shift}; },
      [](int) { return false; }, h);
}
}  // namespace

TEST_CASE("flat square with uv = xy/h gives the exact grid, border kept", "[extract]") {
  for (const double h : {1.0, 0.5, 0.25}) {
    const TriMesh mesh = test::flat_square(8, 1.0);  // grid points on vertices and edges: degenerate
    ExtractStats stats;
    const QuadMesh q = extract_quads(mesh, planar(mesh, h), &stats);
    const int n = int(std::lround(8 / h));
    QuadMetrics m = quad_metrics(q, &mesh);
    INFO("h = " << h);
    CHECK(m.faces_by_size.size() == 1);
    CHECK(m.faces_by_size[4] == n * n);
    CHECK(m.vertices == (n + 1) * (n + 1));
    CHECK(m.irregular_interior == 0);
    CHECK(m.irregular_border == 0);
    CHECK(m.interior_valence[4] == (n - 1) * (n - 1));
    CHECK(m.border_valence[2] == 4);
    CHECK(m.borders == 1);
    CHECK(m.euler == 1);
    CHECK(stats.border_vertices == 4 * n);
    CHECK(m.flipped_faces == 0);
    CHECK(m.quads_to_input < 1e-6);
    CHECK(m.input_to_quads < 1e-4);
    for (const auto& p : q.points) {  // every vertex on a grid point
      CHECK(std::abs(p[0] / h - std::round(p[0] / h)) < 1e-5);
      CHECK(std::abs(p[1] / h - std::round(p[1] / h)) < 1e-5);
    }
  }
}

TEST_CASE("flat square with a grid not fitting the border: border cells are closed, vertices on the border", "[extract]") {
  const TriMesh mesh = test::flat_square(6, 1.0);
  ExtractStats stats;
  const QuadMesh q = extract_quads(mesh, planar(mesh, 0.7, 0.35), &stats);
  QuadMetrics m = quad_metrics(q, &mesh);
  CHECK(m.borders == 1);
  CHECK(m.euler == 1);
  CHECK(m.irregular_interior == 0);
  CHECK(m.nonmanifold_edges == 0);
  CHECK(m.input_to_quads < 1e-6);
  CHECK(stats.lost_borders == 0);
  int on_border = 0;
  for (const auto& p : q.points)
    on_border += std::min({p[0], p[1], 6 - p[0], 6 - p[1]}) < 1e-9;
  CHECK(on_border == stats.border_vertices);
}

TEST_CASE("torus with integer periods gives a closed regular all-quad grid", "[extract]") {
  for (const bool scramble : {false, true}) {
    for (const auto [n, m, P, Q] : {std::array<int, 4>{24, 12, 12, 6}, {20, 10, 7, 3}, {24, 12, 48, 24}}) {
      const auto shape = test::torus(n, m, P, Q, scramble);
      ExtractStats stats;
      const QuadMesh q = extract_quads(shape.mesh, shape.param, &stats);
      QuadMetrics k = quad_metrics(q, &shape.mesh);
      INFO("torus " << n << "x" << m << " periods " << P << "x" << Q << (scramble ? " scrambled charts" : ""));
      CHECK(k.faces_by_size.size() == 1);
      CHECK(k.faces_by_size[4] == P * Q);
      CHECK(k.vertices == P * Q);
      CHECK(k.irregular_interior == 0);
      CHECK(k.euler == 0);
      CHECK(k.genus == 1);
      CHECK(k.borders == 0);
      CHECK(k.components == 1);
      CHECK(k.nonmanifold_edges == 0);
      CHECK(k.flipped_faces == 0);
      CHECK(stats.unmatched_traces == 0);
    }
  }
}

TEST_CASE("cube: each corner singularity (index 1/4) becomes one valence-3 vertex", "[extract]") {
  for (const auto [k, N] : {std::array<int, 2>{8, 4}, {12, 3}, {10, 5}}) {
    const auto shape = test::cube(k, N);
    ExtractStats stats;
    const QuadMesh q = extract_quads(shape.mesh, shape.param, &stats);
    QuadMetrics m = quad_metrics(q, &shape.mesh);
    INFO("cube " << k << " cells, " << N << " grid units per side");
    CHECK(m.faces_by_size.size() == 1);
    CHECK(m.faces_by_size[4] == 6 * N * N);
    CHECK(m.interior_valence[3] == 8);
    CHECK(m.irregular_interior == 8);
    CHECK(m.euler == 2);
    CHECK(m.nonmanifold_edges == 0);
    CHECK(m.flipped_faces == 0);
    CHECK(stats.singular_regions == 8);
    CHECK(stats.singular_vertices == 8);
    for (const auto& p : q.points)  // corners land on the cube's corners
      CHECK(std::abs(p[0] * N - std::round(p[0] * N)) + std::abs(p[1] * N - std::round(p[1] * N)) +
                std::abs(p[2] * N - std::round(p[2] * N)) < 1e-5);
  }
}
