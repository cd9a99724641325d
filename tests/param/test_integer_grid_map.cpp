// Integer-grid map: exact grids where the field is integrable, seamless charts with exact integer
// transitions and periods on a torus, singularities on integer points of the grid.
#include "field/auto_field.h"
#include "field/design.h"
#include "field/field.h"
#include "param/integer_grid_map.h"
#include "param/pgp.h"
#include "param/param_quality.h"
#include "tests/param/field_along.h"
#include "tests/shapes.h"
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

using namespace qr;

namespace {

void report(const char* name, const IgmStats& s, const ParamQuality& q) {
  std::printf("%-12s F=%6d cut=%d singular vertices=%d held=%d integers %d -> %d, max rounding %.3f, energy %.4f -> %.4f, "
              "singular faces %d (flipped %d), angle mean %.2f p99 %.2f, spacing [%.3f, %.3f]\n",
              name, s.faces, s.cut_edges, s.singular_vertices, s.held_coordinates, s.integer_variables,
              s.lattice_variables, s.max_rounding_change, s.energy_relaxed, s.energy, s.singular_faces,
              s.flipped_faces, q.angle_mean_deg, q.angle_p99_deg, q.spacing_p1, q.spacing_p99);
}

// How many halfedges' (u, v), and how many edges' transitions, differ between two maps of a mesh.
int different_corners(const Parameterization& a, const Parameterization& b) {
  int different = 0;
  for (std::size_t k = 0; k < a.halfedge_uv.size(); ++k)
    different += a.halfedge_uv[k].u != b.halfedge_uv[k].u || a.halfedge_uv[k].v != b.halfedge_uv[k].v;
  return different;
}
int different_transitions(const Parameterization& a, const Parameterization& b) {
  int different = 0;
  for (std::size_t e = 0; e < a.transition.size(); ++e)
    different += a.transition[e].r != b.transition[e].r || a.transition[e].t != b.transition[e].t;
  return different;
}

// quadremesh's automatic field at spacing h (its curvature not spread, as measured), and
// integer-grid options at h that follow the field's features.
AutoFieldResult field_at(const TriMesh& mesh, double h) {
  AutoFieldOptions field_options;
  field_options.target_edge_length = h;
  field_options.curvature_spread = 0;
  return auto_field(mesh, field_options);
}
IgmOptions options_following(const AutoFieldResult& automatic, double h) {
  IgmOptions options;
  options.edge_length = h;
  options.feature_edge.assign(automatic.features.is_feature.begin(), automatic.features.is_feature.end());
  return options;
}

}  // namespace

TEST_CASE("igm: flat square, constant field: the exact grid of spacing h", "[param][igm]") {
  const TriMesh mesh = make_grid(20, 20, 1.0, 1.0);
  const Frames frames = compute_frames(mesh);
  const double angle = GENERATE(0.0, 0.3);  // along the borders (held) or across them (free)
  const Vec3 dir(std::cos(angle), std::sin(angle), 0), ortho(-dir[1], dir[0], 0);
  const DirectionField field = field_along(mesh, frames, [&](const Vec3&) { return dir; });
  IgmOptions options;
  options.edge_length = 0.1;
  IgmStats stats;
  const Parameterization param = integer_grid_map(mesh, frames, field, options, &stats);
  CHECK(stats.singular_faces == 0);
  CHECK(stats.energy < 1e-12);
  const auto h0 = mesh.halfedge_handle(mesh.face_handle(0));
  const Vec3 p0 = mesh.point(mesh.to_vertex_handle(h0));
  const UV x0 = param.halfedge_uv[h0.idx()];
  double worst = 0;
  for (auto h : mesh.halfedges()) {
    if (mesh.is_boundary(h)) continue;
    const Vec3 d = mesh.point(mesh.to_vertex_handle(h)) - p0;
    const UV x = param.halfedge_uv[h.idx()];
    worst = std::max({worst, std::abs(x.u - x0.u - OpenMesh::dot(d, dir) / 0.1),
                      std::abs(x.v - x0.v - OpenMesh::dot(d, ortho) / 0.1)});
  }
  CHECK(worst < 1e-6);
  for (auto e : mesh.edges()) CHECK(param.transition[e.idx()].r == 0);
  const ParamQuality q = measure_parameterization(mesh, frames, field, param);
  CHECK(q.transition_residual < 1e-9);
  CHECK(q.spacing_p1 == Approx(1).epsilon(1e-6));
  CHECK(q.spacing_p99 == Approx(1).epsilon(1e-6));
  if (angle == 0.0) {
    // Borders along the field are held: the grid's origin is an integer point, the borders are the
    // iso-lines u = 0, 10 and v = 0, 10 exactly.
    CHECK(stats.held_coordinates == 4 * 19 + 4 * 2);  // the corners hold both coordinates
    check_borders_on_integer_lines(mesh, param, 0, 1, 0, 1, 1e-12);
  } else {
    CHECK(stats.held_coordinates == 0);
  }
}

TEST_CASE("igm: torus, field along the principal circles: seamless, exact integer periods, no flips", "[param][igm]") {
  const TriMesh mesh = make_torus(96, 32, 3.0, 1.0);
  const Frames frames = compute_frames(mesh);
  const DirectionField field = field_along(mesh, frames, [](const Vec3& p) { return Vec3(-p[1], p[0], 0); });
  REQUIRE(singularities(mesh, frames, field).empty());
  IgmOptions options;
  options.edge_length = 2 * std::numbers::pi / 8;
  IgmStats stats;
  const Parameterization param = integer_grid_map(mesh, frames, field, options, &stats);
  const ParamQuality q = measure_parameterization(mesh, frames, field, param);
  report("torus 96x32", stats, q);
  CHECK(stats.singular_vertices == 0);
  CHECK(stats.singular_faces == 0);
  CHECK(stats.flipped_faces == 0);
  CHECK(q.transition_residual < 1e-9);
  // Two homology loops, one Z^2 translation each: the only integers left after elimination.
  CHECK(stats.lattice_variables == 4);
  // Periods along a loop of edges around the tube and around the hole: the in-face differences
  // add up to the unwrapped change (the charts differ by translations only, r = 0 here), which must
  // be the sum of the integer translations crossed.
  for (auto e : mesh.edges()) REQUIRE(param.transition[e.idx()].r == 0);
  auto loop_period = [&](auto vertex_at, int n) {
    UV total;
    for (int k = 0; k < n; ++k) {
      const auto h = mesh.find_halfedge(mesh.vertex_handle(vertex_at(k)), mesh.vertex_handle(vertex_at(k + 1)));
      REQUIRE(h.is_valid());
      const UV a = param.halfedge_uv[mesh.prev_halfedge_handle(h).idx()], b = param.halfedge_uv[h.idx()];
      total.u += b.u - a.u, total.v += b.v - a.v;
    }
    return total;
  };
  const UV minor = loop_period([](int k) { return k % 32; }, 32);
  const UV major = loop_period([](int k) { return (k % 96) * 32; }, 96);
  CHECK(distance_to_integer(minor.u) < 1e-9);
  CHECK(distance_to_integer(minor.v) < 1e-9);
  CHECK(distance_to_integer(major.u) < 1e-9);
  CHECK(distance_to_integer(major.v) < 1e-9);
  CHECK(std::abs(std::round(minor.v)) == 8);
  CHECK(std::abs(std::round(minor.u)) == 0);
  CHECK(std::abs(std::round(major.u)) >= 16);
  CHECK(std::abs(std::round(major.u)) <= 32);
}

TEST_CASE("igm: cube with +1/4 at the corners: corners on integer points, no flips", "[param][igm]") {
  const TriMesh mesh = make_cube(12);
  DesignConstraints constraints;
  for (const int v : cube_corners(mesh)) constraints.singularities.push_back({v, 1});
  REQUIRE(constraints.singularities.size() == 8);
  const DesignResult design = design_field(mesh, constraints);
  IgmOptions options;
  options.edge_length = 1.0 / 6;
  IgmStats stats;
  const Parameterization param = integer_grid_map(mesh, design.frames, design.field, options, &stats);
  const ParamQuality q = measure_parameterization(mesh, design.frames, design.field, param);
  report("cube 12", stats, q);
  CHECK(stats.singular_vertices == 8);
  CHECK(stats.flipped_faces == 0);
  int corner_faces = 0;
  for (const Singularity& s : constraints.singularities)
    for (auto f : mesh.vf_range(mesh.vertex_handle(s.vertex))) (void)f, ++corner_faces;
  CHECK(stats.field_singular_faces == corner_faces);
  CHECK(q.transition_residual < 1e-9);
  CHECK(q.angle_mean_deg < 2);
  for (const Singularity& s : constraints.singularities)
    for (auto h : mesh.vih_range(mesh.vertex_handle(s.vertex))) {
      if (mesh.is_boundary(h)) continue;
      const UV x = param.halfedge_uv[h.idx()];
      CHECK(distance_to_integer(x.u) < 1e-12);
      CHECK(distance_to_integer(x.v) < 1e-12);
    }
}

TEST_CASE("igm: bad options are refused", "[param][igm]") {
  const TriMesh mesh = make_grid(2, 2, 1.0, 1.0);
  const Frames frames = compute_frames(mesh);
  const DirectionField field = field_along(mesh, frames, [](const Vec3&) { return Vec3(1, 0, 0); });
  IgmOptions options;
  CHECK_THROWS_AS(integer_grid_map(mesh, frames, field, options), InputError);
  options.edge_length = 0.1;
  options.feature_edge = {true};
  CHECK_THROWS_AS(integer_grid_map(mesh, frames, field, options), InputError);
}

TEST_CASE("igm: a prepared system solved at other spacings and face scales is the one-shot map", "[param][igm]") {
  // The spacing and the face scale only change the right-hand side, so one prepared system (one
  // factorization) serves quadremesh's retries; each solve must be exactly the map made from scratch.
  const TriMesh mesh = make_cube(8);
  DesignConstraints constraints;
  for (const int v : cube_corners(mesh)) constraints.singularities.push_back({v, 1});
  const DesignResult design = design_field(mesh, constraints);
  IgmOptions options;
  IgmStats prepared_stats;
  const IntegerGridMapSystem system = prepare_integer_grid_map(mesh, design.frames, design.field, options, &prepared_stats);
  const std::size_t prepare_stages = prepared_stats.times.size();
  CHECK(prepare_stages > 0);
  std::vector<double> scale(mesh.n_faces());
  for (auto f : mesh.faces()) scale[f.idx()] = mesh.calc_face_centroid(f)[0] > 0 ? 0.7 : 1.2;
  for (const auto& [h, face_scale] : {std::pair{1.0 / 4, std::vector<double>{}}, std::pair{1.0 / 6, std::vector<double>{}},
                                      std::pair{1.0 / 4, scale}}) {
    options.edge_length = h;
    options.face_scale = face_scale;
    IgmStats solved = prepared_stats, direct;
    const Parameterization a = integer_grid_map(system, options, &solved);
    const Parameterization b = integer_grid_map(mesh, design.frames, design.field, options, &direct);
    CHECK(solved.times.size() == direct.times.size());  // the prepare's stages first, then the solve's
    CHECK(solved.energy == direct.energy);
    CHECK(solved.lattice_variables == direct.lattice_variables);
    REQUIRE(a.halfedge_uv.size() == b.halfedge_uv.size());
    CHECK(different_corners(a, b) == 0);
    CHECK(a.singular == b.singular);
    CHECK(different_transitions(a, b) == 0);
  }
  options.edge_length = 0;
  CHECK_THROWS_AS(integer_grid_map(system, options), InputError);
  CHECK_THROWS_AS(integer_grid_map(IntegerGridMapSystem{}, options), std::logic_error);
}

TEST_CASE("igm: two held lines closer than half a quad fold their strip; released, it is crossed", "[param][igm]") {
  // A flat square with the field along x and two feature lines y = 0.50 and y = 0.52, 0.2 units of
  // v apart at h = 0.1: both hold v at an integer, and the rounding gives them the same one, which
  // folds the strip between them (blade's rims, thinner than a quad). collapsed_held_edges must
  // name those lines and else only the strip's two border edges (held edges of folded faces); with
  // them released no face flips, and the other borders stay held.
  const int n = 50;
  const TriMesh mesh = make_grid(n, n, 1.0, 1.0);
  const Frames frames = compute_frames(mesh);
  const DirectionField field = field_along(mesh, frames, [](const Vec3&) { return Vec3(1, 0, 0); });
  auto on_line = [&](OpenMesh::SmartEdgeHandle e) {
    const Vec3 a = mesh.point(e.v0()), b = mesh.point(e.v1());
    return std::abs(a[1] - b[1]) < 1e-12 && (std::abs(a[1] - 0.50) < 1e-9 || std::abs(a[1] - 0.52) < 1e-9);
  };
  IgmOptions options;
  options.edge_length = 0.1;
  options.feature_edge.assign(mesh.n_edges(), false);
  int line_edges = 0;
  for (auto e : mesh.edges()) line_edges += (options.feature_edge[e.idx()] = on_line(e));
  REQUIRE(line_edges == 2 * n);
  IgmStats held;
  const IntegerGridMapSystem system = prepare_integer_grid_map(mesh, frames, field, options, &held);
  const Parameterization folded = integer_grid_map(system, options, &held);
  CHECK(held.flipped_faces == 2 * n);  // the strip's faces, flat in (u, v)
  const std::vector<bool> collapsed = collapsed_held_edges(system, folded);
  auto strip_border = [&](OpenMesh::SmartEdgeHandle e) {
    return e.is_boundary() && std::min(mesh.point(e.v0())[1], mesh.point(e.v1())[1]) > 0.50 - 1e-9 &&
           std::max(mesh.point(e.v0())[1], mesh.point(e.v1())[1]) < 0.52 + 1e-9;
  };
  int named = 0, missed = 0, wrong = 0;
  for (auto e : mesh.edges()) {
    named += collapsed[e.idx()];
    missed += on_line(e) && !collapsed[e.idx()];
    wrong += collapsed[e.idx()] && !on_line(e) && !strip_border(e);
  }
  CHECK(missed == 0);
  CHECK(wrong == 0);
  CHECK(named == line_edges + 2);
  options.released_edge = collapsed;
  IgmStats released;
  integer_grid_map(prepare_integer_grid_map(mesh, frames, field, options), options, &released);
  CHECK(released.released_edges == named);
  CHECK(released.flipped_faces == 0);
  // The lines' v released; the strip's border vertices keep u through their other border edge.
  CHECK(released.held_coordinates == held.held_coordinates - 2 * (n + 1));
}

TEST_CASE("igm: stiffening turns fewer faces over in the relaxed map, and changes nothing where none turns",
          "[param][igm]") {
  // Where the relaxed map has no flipped face (the cube with its corner cones), stiffening does
  // nothing: the same bits with and without it.
  {
    const TriMesh mesh = make_cube(8);
    DesignConstraints constraints;
    for (const int v : cube_corners(mesh)) constraints.singularities.push_back({v, 1});
    const DesignResult design = design_field(mesh, constraints);
    IgmOptions plain, stiffened;
    plain.edge_length = stiffened.edge_length = 0.25;
    plain.stiffening_rounds = 0;
    IgmStats a, b;
    const Parameterization pa = integer_grid_map(mesh, design.frames, design.field, plain, &a);
    const Parameterization pb = integer_grid_map(mesh, design.frames, design.field, stiffened, &b);
    CHECK(b.relaxed_flipped_unstiffened == 0);
    CHECK(b.stiffening_rounds == 0);
    CHECK(different_corners(pa, pb) == 0);
  }
  // cheburashka's automatic field at about 500 quads: the least squares of a target the field
  // cannot integrate turns faces over around the ears and arms; stiffened, far fewer, and fewer
  // after the rounding too.
  const TriMesh mesh = load_mesh(std::string(QR_DATA_DIR) + "/cheburashka.obj");
  const double h = edge_length_for_quads(mesh, 500);
  const AutoFieldResult automatic = field_at(mesh, h);
  const IgmOptions stiffened = options_following(automatic, h);
  IgmOptions plain = stiffened;
  plain.stiffening_rounds = 0;
  IgmStats a, b;
  integer_grid_map(mesh, automatic.design.frames, automatic.design.field, plain, &a);
  integer_grid_map(mesh, automatic.design.frames, automatic.design.field, stiffened, &b);
  std::printf("cheburashka at 500 quads, stiffening: relaxed flips %d -> %d (%d rounds), flipped faces %d -> %d, "
              "relaxed energy %.4f -> %.4f\n",
              a.relaxed_flipped_faces, b.relaxed_flipped_faces, b.stiffening_rounds, a.flipped_faces, b.flipped_faces,
              a.energy_relaxed, b.energy_relaxed);
  REQUIRE(a.relaxed_flipped_faces >= 20);
  CHECK(a.stiffening_rounds == 0);
  CHECK(b.relaxed_flipped_unstiffened == a.relaxed_flipped_faces);
  CHECK(b.stiffening_rounds > 0);
  CHECK(4 * b.relaxed_flipped_faces <= a.relaxed_flipped_faces);
  CHECK(b.flipped_faces < a.flipped_faces);
  CHECK(b.energy_relaxed < 1.2 * a.energy_relaxed);  // the map still follows the field as closely
}

TEST_CASE("igm: a stiffening round that turns more faces over is undone: the map of the round kept, bit for bit",
          "[param][igm]") {
  // cheburashka at 1000 quads turns fewer faces over after two rounds than after three: the third
  // is undone (weights, factor, Schur complement and its inverse all back to the second's), which
  // must give the map of the system stiffened twice and no more.
  const TriMesh mesh = load_mesh(std::string(QR_DATA_DIR) + "/cheburashka.obj");
  const double h = edge_length_for_quads(mesh, 1000);
  const AutoFieldResult automatic = field_at(mesh, h);
  const IgmOptions three = options_following(automatic, h);
  IgmOptions kept = three;
  IgmStats a, b;
  const Parameterization pa = integer_grid_map(mesh, automatic.design.frames, automatic.design.field, three, &a);
  REQUIRE(a.stiffening_rounds == 3);
  REQUIRE(a.stiffening_kept_round < a.stiffening_rounds);  // the case this tests
  kept.stiffening_rounds = a.stiffening_kept_round;
  const Parameterization pb = integer_grid_map(mesh, automatic.design.frames, automatic.design.field, kept, &b);
  CHECK(b.stiffening_kept_round == a.stiffening_kept_round);
  CHECK(b.relaxed_flipped_faces == a.relaxed_flipped_faces);
  CHECK(b.flipped_faces == a.flipped_faces);
  CHECK(different_corners(pa, pb) == 0);
  CHECK(different_transitions(pa, pb) == 0);
}

TEST_CASE("igm: a sliver of height 1e-18 leaves the system positive definite", "[param][igm]") {
  // A flat grid around y = 0 with one of its triangles split at a point 1e-18 above the middle of
  // its horizontal edge: the cap (a, b, v) has matrix entries of about 2e16 against about 1 for the
  // others (a coarsened cap of tower_holes at 2000 quads made CHOLMOD refuse the system). Its weight
  // is capped: the map is the plain grid's, with borders held on integer lines.
  const int n = 20;
  std::vector<Vec3> points;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) points.push_back({double(i) / n, double(j) / n - 0.5, 0});
  auto at = [&](int i, int j) { return j * (n + 1) + i; };
  std::vector<std::array<int, 3>> triangles;
  const int split_i = n / 2, split_j = n / 2;  // the quad whose bottom edge lies on y = 0
  const int v = static_cast<int>(points.size());
  points.push_back({(split_i + 0.5) / n, 1e-18, 0});
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = at(i, j), b = at(i + 1, j), c = at(i + 1, j + 1), d = at(i, j + 1);
      if (i == split_i && j == split_j) {
        triangles.push_back({a, b, v});
        triangles.push_back({a, v, c});
        triangles.push_back({v, b, c});
      } else {
        triangles.push_back({a, b, c});
      }
      triangles.push_back({a, c, d});
    }
  const TriMesh mesh = mesh_from_triangles(points, triangles);
  const Frames frames = compute_frames(mesh);
  const DirectionField field = field_along(mesh, frames, [](const Vec3&) { return Vec3(1, 0, 0); });
  IgmOptions options;
  options.edge_length = 0.1;
  IgmStats stats;
  Parameterization param;
  REQUIRE_NOTHROW(param = integer_grid_map(mesh, frames, field, options, &stats));
  CHECK(stats.energy < 1e-6);
  CHECK(stats.flipped_faces == 0);
  check_borders_on_integer_lines(mesh, param, 0, 1, -0.5, 0.5, 1e-9);
}
