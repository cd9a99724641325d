// Periodic global parameterization: exact grids where the field is integrable, seamless charts
// with Z4 x Z^2 transitions on closed surfaces, borders held on integer iso-lines, few singular or
// flipped triangles on designed fields of real meshes.
#include "field/design.h"
#include "field/field.h"
#include "param/param_obj.h"
#include "param/param_quality.h"
#include "param/parallel_chunks.h"
#include "param/pgp.h"
#include "tests/param/field_along.h"
#include "tests/shapes.h"
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <fstream>
#include <string>

using namespace qr;

namespace {

// A field following `direction(centroid)` in every face, with the principal matching.
struct Run {
  Parameterization param;
  PgpStats stats;
  ParamQuality quality;
};

Run parameterize(const TriMesh& mesh, const DesignResult& design, double h) {
  PgpOptions options;
  options.edge_length = h;
  Run run;
  run.param = periodic_parameterization(mesh, design.frames, design.field, options, &run.stats);
  run.quality = measure_parameterization(mesh, design.frames, design.field, run.param);
  return run;
}

void report(const std::string& name, const TriMesh& mesh, const Run& run) {
  const auto& s = run.stats;
  const auto& q = run.quality;
  double total = 0;
  for (const auto& t : s.times) total += t.seconds;
  std::printf("%-22s F=%6zu singular=%5d (field %d, phase %d, flipped %d, seam %d) held=%d angle mean %.2f p99 %.2f deg, "
              "spacing mean %.3f [p1 %.3f, p99 %.3f], within 10%% away: %.1f%%, curl %.4f -> %.4f, %.3f s\n",
              name.c_str(), mesh.n_faces(), s.singular_faces, s.field_singular_faces, s.phase_singular_faces,
              s.flipped_faces, s.seam_faces, s.held_vertices, q.angle_mean_deg, q.angle_p99_deg, q.spacing_mean, q.spacing_p1,
              q.spacing_p99, 100 * q.away_within_10pct, s.curl_before, s.curl_after, total);
}

}  // namespace

TEST_CASE("apply_transition: R^r x + t and its inverse", "[param]") {
  const UV x{0.25, 1.5};
  for (int r = 0; r < 4; ++r) {
    const Transition t{r, {3, -2}};
    const UV y = apply_transition(t, x, false), z = apply_transition(t, y, true);
    CHECK(z.u == Approx(x.u));
    CHECK(z.v == Approx(x.v));
  }
  const UV y = apply_transition(Transition{1, {0, 0}}, x, false);
  CHECK(y.u == Approx(-1.5));
  CHECK(y.v == Approx(0.25));
}

TEST_CASE("edge_length_for_quads: area / h^2 quads", "[param]") {
  const TriMesh grid = make_grid(4, 4, 2.0, 2.0);
  CHECK(edge_length_for_quads(grid, 400) == Approx(0.1));
  CHECK_THROWS_AS(edge_length_for_quads(grid, 0), InputError);
}

TEST_CASE("flat square, constant field: the exact grid of spacing h", "[param]") {
  const TriMesh mesh = make_grid(20, 20, 1.0, 1.0);
  const Frames frames = compute_frames(mesh);
  const double angle = GENERATE(0.0, 0.3);  // the grid follows the field, aligned with the square or not
  const Vec3 dir(std::cos(angle), std::sin(angle), 0);
  const DirectionField field = field_along(mesh, frames, [&](const Vec3&) { return dir; });
  PgpOptions options;
  options.edge_length = 0.1;
  options.curl_correction = angle == 0.0;  // a constant field is curl-free: the correction must not hurt
  PgpStats stats;
  const Parameterization param = periodic_parameterization(mesh, frames, field, options, &stats);
  CHECK(stats.singular_faces == 0);
  CHECK(stats.matching_residual < 1e-9);
  const Vec3 ortho(-dir[1], dir[0], 0);
  // u h = x . dir + c, v h = x . ortho + c' up to integers, with one (c, c') for the whole square.
  const Vec3 p0 = mesh.point(mesh.to_vertex_handle(mesh.halfedge_handle(mesh.face_handle(0))));
  const UV x0 = param.halfedge_uv[mesh.halfedge_handle(mesh.face_handle(0)).idx()];
  double worst = 0;
  for (auto h : mesh.halfedges()) {
    if (mesh.is_boundary(h)) continue;
    const Vec3 d = mesh.point(mesh.to_vertex_handle(h)) - p0;
    const UV x = param.halfedge_uv[h.idx()];
    worst = std::max(worst, distance_to_integer(x.u - x0.u - OpenMesh::dot(d, dir) / 0.1));
    worst = std::max(worst, distance_to_integer(x.v - x0.v - OpenMesh::dot(d, ortho) / 0.1));
  }
  CHECK(worst < 1e-6);
  for (auto e : mesh.edges()) CHECK(param.transition[e.idx()].r == 0);
  const ParamQuality q = measure_parameterization(mesh, frames, field, param);
  CHECK(q.transition_residual < 1e-9);
  CHECK(q.angle_p99_deg < 1e-4);
  CHECK(q.spacing_p1 == Approx(1).epsilon(1e-6));
  CHECK(q.spacing_p99 == Approx(1).epsilon(1e-6));
  if (angle == 0.0) {
    // Aligned with the borders: they are held on integer iso-lines.
    CHECK(stats.held_vertices == 80);
    check_borders_on_integer_lines(mesh, param, 0, 1, 0, 1, 1e-12);
  }
}

TEST_CASE("torus, field along the major circles: a seamless grid with integer periods", "[param]") {
  const TriMesh mesh = make_torus(96, 32, 3.0, 1.0);
  const Frames frames = compute_frames(mesh);
  const DirectionField field = field_along(mesh, frames, [](const Vec3& p) { return Vec3(-p[1], p[0], 0); });
  REQUIRE(singularities(mesh, frames, field).empty());
  PgpOptions options;
  options.edge_length = 2 * std::numbers::pi / 8;  // 8 periods around the tube, 4 edges each
  // The direct solve (3072 vertices), and the multiresolution one down to 200 rows (5 levels).
  options.coarse_vertices = GENERATE(5000, 200);
  PgpStats stats;
  const Parameterization param = periodic_parameterization(mesh, frames, field, options, &stats);
  const ParamQuality q = measure_parameterization(mesh, frames, field, param);
  // The aligned field is not curl-free (the outer circles are twice as long as the inner ones), so
  // a grid of constant spacing needs a few dislocations; they are flagged, and everything else is
  // seamless.
  CHECK(stats.singular_faces <= 0.02 * mesh.n_faces());
  CHECK(stats.flipped_faces <= 0.005 * mesh.n_faces());
  CHECK(q.transition_residual < 1e-9);
  CHECK(q.angle_mean_deg < 5);
  // The curl correction spends up to curl_scale_limit (10 %) of spacing on integrability here (the
  // outer circles are twice the inner ones), so the spacings spread to the band's edge.
  CHECK(q.away_within_10pct > 0.85);
  CHECK(q.spacing_p1 > 0.7);
  CHECK(q.spacing_p99 < 1.45);
  // Periods: summing the coordinate change along a loop of edges around the tube (minor circle) and
  // around the hole (major circle) gives whole numbers, through the transitions.
  auto loop_period = [&](auto vertex_at, int n) {
    double total_u = 0, total_v = 0;
    for (int k = 0; k < n; ++k) {
      const auto h = mesh.find_halfedge(mesh.vertex_handle(vertex_at(k)), mesh.vertex_handle(vertex_at(k + 1)));
      REQUIRE(h.is_valid());
      const auto f = mesh.is_boundary(h) ? mesh.opposite_halfedge_handle(h) : h;
      const UV a = param.halfedge_uv[mesh.prev_halfedge_handle(f).idx()], b = param.halfedge_uv[f.idx()];
      const bool forward = f == h;
      total_u += forward ? b.u - a.u : a.u - b.u;
      total_v += forward ? b.v - a.v : a.v - b.v;
      // Within one chart per edge; a loop without rotations adds differences directly.
    }
    return UV{total_u, total_v};
  };
  // Field matching is the identity everywhere on this torus, so differences add up across charts.
  for (auto e : mesh.edges()) REQUIRE(param.transition[e.idx()].r == 0);
  const UV minor = loop_period([](int k) { return k % 32; }, 32);
  const UV major = loop_period([](int k) { return (k % 96) * 32; }, 96);
  CHECK(distance_to_integer(minor.u) < 1e-9);
  CHECK(distance_to_integer(minor.v) < 1e-9);
  CHECK(distance_to_integer(major.u) < 1e-9);
  CHECK(std::abs(std::round(minor.v)) == 8);
  // Around the hole: between the inner (radius 2) and outer (radius 4) circles' periods.
  CHECK(std::abs(std::round(major.u)) >= 16);
  CHECK(std::abs(std::round(major.u)) <= 32);
  report("torus 96x32, coarsest " + std::to_string(options.coarse_vertices), mesh, Run{param, stats, q});
}

TEST_CASE("chunked_sum: the chunks' in-order sums, added in chunk order, on any machine", "[param]") {
  // Large enough to run on several threads; terms of mixed magnitude so that order shows in the bits.
  const std::size_t n = 100003;
  auto term = [](std::size_t i) { return std::ldexp(1.0 + 1e-7 * static_cast<double>(i % 97), static_cast<int>(i % 61) - 30); };
  double expected = 0;
  for (int c = 0; c < chunk_count; ++c) {
    double s = 0;
    for (std::size_t i = n * c / chunk_count; i < n * (c + 1) / chunk_count; ++i) s += term(i);
    expected += s;
  }
  const double sum = chunked_sum(n, term);
  CHECK(std::memcmp(&sum, &expected, sizeof sum) == 0);
}

TEST_CASE("PGP on a mesh large enough for threads and the hierarchy: the same bits every run", "[param]") {
  const TriMesh mesh = make_torus(256, 80, 3.0, 1.0);  // 40960 faces, 20480 vertices
  REQUIRE(mesh.n_faces() > (1u << 15));
  const Frames frames = compute_frames(mesh);
  const DirectionField field = field_along(mesh, frames, [](const Vec3& p) { return Vec3(-p[1], p[0], 0); });
  PgpOptions options;
  options.edge_length = 2 * std::numbers::pi / 20;
  PgpStats first_stats, second_stats;
  const Parameterization first = periodic_parameterization(mesh, frames, field, options, &first_stats);
  const Parameterization second = periodic_parameterization(mesh, frames, field, options, &second_stats);
  REQUIRE(first.halfedge_uv.size() == second.halfedge_uv.size());
  CHECK(std::memcmp(first.halfedge_uv.data(), second.halfedge_uv.data(), first.halfedge_uv.size() * sizeof(UV)) == 0);
  CHECK(first.singular == second.singular);
  CHECK(first_stats.energy == second_stats.energy);
  CHECK(first_stats.curl_after == second_stats.curl_after);
  // And a sound grid, as on the smaller torus.
  CHECK(first_stats.singular_faces <= 0.02 * mesh.n_faces());
}

TEST_CASE("cube with +1/4 at the corners: no flips outside the singular triangles", "[param]") {
  const TriMesh mesh = make_cube(12);
  DesignConstraints constraints;
  for (const int v : cube_corners(mesh)) constraints.singularities.push_back({v, 1});
  REQUIRE(constraints.singularities.size() == 8);
  const DesignResult design = design_field(mesh, constraints);
  const Run run = parameterize(mesh, design, 1.0 / 12);
  report("cube 12", mesh, run);
  CHECK(run.stats.field_singular_faces > 0);
  CHECK(run.stats.field_singular_faces <= 8 * 6);
  CHECK(run.stats.phase_singular_faces <= 8 * 6);
  CHECK(run.stats.flipped_faces == 0);
  CHECK(run.quality.transition_residual < 1e-9);
  CHECK(run.quality.angle_mean_deg < 2);
  CHECK(run.quality.away_within_10pct > 0.9);
}

TEST_CASE("real meshes from data/: few singular and flipped triangles", "[param]") {
  struct Case {
    const char* file;
    int singularities;  // +1/4 each, spread over the surface: chi * 4 of them
    int quads;          // target number of quads: h = sqrt(area / quads), about 3 edges per period
  };
  const Case c = GENERATE(Case{"torus.obj", 0, 400}, Case{"rocker_arm_1250.obj", 0, 120},
                          Case{"spot_lowres.obj", 8, 160}, Case{"bunny_closed_lowres.obj", 8, 350});
  const TriMesh mesh = load_mesh(std::string(QR_DATA_DIR) + "/" + c.file);
  DesignConstraints constraints;
  if (c.singularities > 0)  // spread_vertices (tests/shapes.h) always returns vertex 0
    for (int v : spread_vertices(mesh, c.singularities)) constraints.singularities.push_back({v, 1});
  const DesignResult design = design_field(mesh, constraints);
  const double h = edge_length_for_quads(mesh, c.quads);
  const Run run = parameterize(mesh, design, h);
  report(c.file, mesh, run);
  CHECK(run.quality.transition_residual < 1e-9);
  CHECK(run.stats.flipped_faces <= 0.02 * mesh.n_faces());
  CHECK(run.stats.singular_faces <= 0.12 * mesh.n_faces());  // coarse h: ~3 edges per period
  CHECK(run.quality.angle_mean_deg < 10);
}

TEST_CASE("write_param_obj: one vt per corner, groups by singularity", "[param]") {
  const TriMesh mesh = make_grid(3, 2, 3.0, 2.0);
  const Frames frames = compute_frames(mesh);
  const DirectionField field = field_along(mesh, frames, [](const Vec3&) { return Vec3(1, 0, 0); });
  PgpOptions options;
  options.edge_length = 0.5;
  const Parameterization param = periodic_parameterization(mesh, frames, field, options);
  const std::string path = std::string(QR_BUILD_DIR) + "/tests/param_grid.obj";
  write_param_obj(path, mesh, param);
  std::ifstream in(path);
  std::string line;
  int v = 0, vt = 0, f = 0;
  while (std::getline(in, line)) {
    v += line.rfind("v ", 0) == 0;
    vt += line.rfind("vt ", 0) == 0;
    f += line.rfind("f ", 0) == 0;
  }
  CHECK(v == 12);
  CHECK(vt == 36);
  CHECK(f == 12);
  CHECK_THROWS_AS(write_param_obj("/nonexistent/dir/x.obj", mesh, param), InputError);
}

TEST_CASE("bad options are refused", "[param]") {
  const TriMesh mesh = make_grid(2, 2, 1.0, 1.0);
  const Frames frames = compute_frames(mesh);
  const DirectionField field = field_along(mesh, frames, [](const Vec3&) { return Vec3(1, 0, 0); });
  PgpOptions options;
  CHECK_THROWS_AS(periodic_parameterization(mesh, frames, field, options), InputError);
  options.edge_length = 0.1;
  options.face_scale = {1.0};
  CHECK_THROWS_AS(periodic_parameterization(mesh, frames, field, options), InputError);
}
