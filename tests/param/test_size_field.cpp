// Size field: the curvature estimate at the quads' scale, the chordal-error spacing, its
// normalization (the quad count of the uniform spacing), and the integer-grid map following it.
#include "field/auto_field.h"
#include "param/integer_grid_map.h"
#include "param/pgp.h"
#include "param/size_field.h"
#include "tests/param/field_along.h"
#include "tests/shapes.h"
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <string>

using namespace qr;

namespace {

// (u, v) area of face f over its area: quads per unit area, in units of 1 / h^2.
double density(const TriMesh& mesh, const Frames& frames, const Parameterization& param, int f) {
  UV c[3];
  int i = 0;
  for (auto h : mesh.fh_range(mesh.face_handle(f))) c[i++] = param.halfedge_uv[h.idx()];
  const double det = (c[1].u - c[0].u) * (c[2].v - c[0].v) - (c[1].v - c[0].v) * (c[2].u - c[0].u);
  return det / 2 / frames.area[f];
}

double quads_of_uniform_spacing(const Frames& frames, double h) {
  double area = 0;
  for (double a : frames.area) area += a;
  return area / (h * h);
}

}  // namespace

TEST_CASE("size field: curvature at the quads' scale is 1 / radius on a cylinder, 0 on a plane", "[param][size]") {
  const TriMesh cylinder = make_cylinder(48, 24, 0.5, 2.0);
  const Frames frames = compute_frames(cylinder);
  SizeFieldOptions options;
  options.edge_length = 0.2;
  const std::vector<double> k = quad_scale_curvature(cylinder, frames, options);
  for (auto f : cylinder.faces()) {
    const double z = cylinder.calc_face_centroid(f)[2];
    if (z > 0.4 && z < 1.6) CHECK(k[f.idx()] == Approx(2.0).epsilon(0.1));  // the averaging reaches the border by 0.4
  }
  const TriMesh plane = make_grid(10, 10, 1.0, 1.0);
  for (double value : quad_scale_curvature(plane, compute_frames(plane), options)) CHECK(value == 0);
}

TEST_CASE("size field: smaller quads on a bump, the uniform quad count kept", "[param][size]") {
  const TriMesh flat = make_grid(40, 40, 1.0, 1.0);
  SizeFieldOptions options;
  options.edge_length = 0.05;
  const Frames flat_frames = compute_frames(flat);
  for (double s : curvature_size_field(flat, flat_frames, options)) CHECK(s == 1);  // nothing to refine

  TriMesh bump = flat;  // z = 0.1 exp(-r^2 / 0.04) around the centre: |k1| + |k2| = 10 at r = 0
  for (auto v : bump.vertices()) {
    Vec3 p = bump.point(v);
    p[2] = 0.1 * std::exp(-(std::pow(p[0] - 0.5, 2) + std::pow(p[1] - 0.5, 2)) / 0.04);
    bump.set_point(v, p);
  }
  const Frames frames = compute_frames(bump);
  options.tolerance = 0.02;  // sqrt(8 * 0.02 / (10 * 0.05)) = 0.57 at the top, before grading
  const std::vector<double> scale = curvature_size_field(bump, frames, options);
  double centre = 0, corner = 0, quads = 0, smallest = 1e9;
  for (auto f : bump.faces()) {
    const Vec3 c = bump.calc_face_centroid(f);
    const double r = std::hypot(c[0] - 0.5, c[1] - 0.5), s = scale[f.idx()];
    if (r < 0.03) centre = std::max(centre, s);
    if (r > 0.6) corner = std::max(corner, s);
    quads += frames.area[f.idx()] / (s * s * options.edge_length * options.edge_length);
    smallest = std::min(smallest, s);
  }
  std::printf("bump: scale at the centre %.3f, far %.3f, smallest %.3f\n", centre, corner, smallest);
  CHECK(centre < 0.75 * corner);          // refined where the bump bends
  CHECK(smallest >= options.min_scale);   // never below min_scale (the normalization only grows scales)
  CHECK(corner > 1);                      // the flat part gives quads up
  CHECK(quads == Approx(quads_of_uniform_spacing(frames, options.edge_length)).epsilon(1e-9));
}

TEST_CASE("igm: a face scale of 1/2 on half of a square about doubles the grid density there", "[param][size][igm]") {
  const TriMesh mesh = make_grid(40, 40, 1.0, 1.0);
  const Frames frames = compute_frames(mesh);
  const DirectionField field = field_along(mesh, frames, [](const Vec3&) { return Vec3(1, 0, 0); });
  IgmOptions options;
  options.edge_length = 0.1;
  for (auto f : mesh.faces()) options.face_scale.push_back(mesh.calc_face_centroid(f)[0] < 0.5 ? 0.5 : 1.0);
  IgmStats stats;
  const Parameterization param = integer_grid_map(mesh, frames, field, options, &stats);
  CHECK(stats.flipped_faces == 0);
  double fine = 0, coarse = 0, fine_area = 0, coarse_area = 0;
  for (auto f : mesh.faces()) {
    const double x = mesh.calc_face_centroid(f)[0], a = frames.area[f.idx()];
    const double d = density(mesh, frames, param, f.idx());
    if (x < 0.3) fine += d * a, fine_area += a;
    if (x > 0.7) coarse += d * a, coarse_area += a;
  }
  const double ratio = (fine / fine_area) / (coarse / coarse_area);
  std::printf("half-scale square: density ratio %.3f (exact 4)\n", ratio);
  // u follows exactly (its target is a gradient: u = integral of dx / (h s)); v cannot change its
  // spacing along x without curl, so the least squares keeps it at the mean: about 2, not 4.
  CHECK(ratio > 1.8);
  CHECK(ratio < 4.2);
}

TEST_CASE("igm + size field on spot_lowres: denser where curved, quad count within 15 % of the uniform one",
          "[param][size][igm]") {
  const TriMesh mesh = load_mesh(std::string(QR_DATA_DIR) + "/spot_lowres.obj");
  const double h = edge_length_for_quads(mesh, 1000);
  AutoFieldOptions field_options;
  field_options.target_edge_length = h;
  const AutoFieldResult automatic = auto_field(mesh, field_options);
  const Frames& frames = automatic.design.frames;
  SizeFieldOptions size_options;
  size_options.edge_length = h;
  size_options.feature_edge.assign(automatic.features.is_feature.begin(), automatic.features.is_feature.end());
  IgmOptions options;
  options.edge_length = h;
  options.feature_edge = size_options.feature_edge;
  options.face_scale = curvature_size_field(mesh, frames, size_options);
  IgmStats stats;
  const Parameterization param = integer_grid_map(mesh, frames, automatic.design.field, options, &stats);
  std::vector<double> sorted = options.face_scale;  // the finest and the coarsest fifth of the faces
  std::sort(sorted.begin(), sorted.end());
  const double fine_below = sorted[sorted.size() / 5], coarse_above = sorted[4 * sorted.size() / 5];
  double quads = 0, uniform = 0, fine = 0, fine_area = 0, coarse = 0, coarse_area = 0;  // over regular faces
  for (auto f : mesh.faces()) {
    if (param.singular[f.idx()]) continue;
    const double d = density(mesh, frames, param, f.idx()), a = frames.area[f.idx()], s = options.face_scale[f.idx()];
    quads += d * a;
    uniform += a / (h * h);
    if (s < fine_below) fine += d * a, fine_area += a;
    if (s > coarse_above) coarse += d * a, coarse_area += a;
  }
  std::printf("spot_lowres, size field %.3f..%.3f: %.0f quads for %.0f, quads per h^2 where s < %.3f: %.3f, where s > %.3f: %.3f\n",
              sorted.front(), sorted.back(), quads, uniform, fine_below, fine / fine_area * h * h, coarse_above,
              coarse / coarse_area * h * h);
  REQUIRE(fine_area > 0);
  REQUIRE(coarse_area > 0);
  CHECK(std::abs(quads / uniform - 1) < 0.15);
  CHECK(fine / fine_area > 1.3 * coarse / coarse_area);
}

TEST_CASE("error size field: shrinks around the measured error, the faces with slack give the quads back",
          "[param][size]") {
  // A unit square (h = 0.05, 400 quads): error 2 x target on a disk of radius 0.05 at the centre,
  // just under the target on a ring 0.3-0.35 out, none elsewhere.
  const TriMesh mesh = make_grid(40, 40, 1.0, 1.0);
  const Frames frames = compute_frames(mesh);
  ErrorSizeOptions options;
  options.edge_length = 0.05;
  options.target = 0.01;
  std::vector<double> error(mesh.n_faces(), 0.0), before(mesh.n_faces(), 1.0);
  for (auto f : mesh.faces()) {
    const Vec3 c = mesh.calc_face_centroid(f);
    const double r = std::hypot(c[0] - 0.5, c[1] - 0.5);
    error[f.idx()] = r < 0.05 ? 2 * options.target : r > 0.3 && r < 0.35 ? 0.99 * options.target : 0;
  }
  for (const bool uniform : {true, false}) {
    // Uniform before (empty scale) and a non-uniform one: the result is relative to it.
    if (!uniform)
      for (auto f : mesh.faces()) before[f.idx()] = mesh.calc_face_centroid(f)[0] < 0.5 ? 0.9 : 1.1;
    const std::vector<double> scale =
        error_size_field(mesh, frames, uniform ? std::vector<double>() : before, error, options);
    double centre = 1e9, ring = 0, far = 0, quads = 0, quads_before = 0;
    for (auto f : mesh.faces()) {
      const Vec3 c = mesh.calc_face_centroid(f);
      const double r = std::hypot(c[0] - 0.5, c[1] - 0.5), ratio = scale[f.idx()] / before[f.idx()];
      if (r < 0.02) centre = std::min(centre, ratio);
      if (r > 0.31 && r < 0.34) ring = std::max(ring, ratio);
      if (r > 0.6) far = std::max(far, ratio);
      quads += frames.area[f.idx()] / (scale[f.idx()] * scale[f.idx()]);
      quads_before += frames.area[f.idx()] / (before[f.idx()] * before[f.idx()]);
    }
    std::printf("error size field (%s before): centre x%.3f, ring x%.3f, far x%.3f\n", uniform ? "uniform" : "graded",
                centre, ring, far);
    CHECK(centre == Approx(0.5).epsilon(0.02));  // (target / e)^1 (the spread disk is wider than the grading)
    CHECK(centre >= options.min_factor - 1e-12);
    CHECK(ring == Approx(1.0).epsilon(0.02));        // near the target: does not grow
    CHECK(far > 1.02);                                // slack: grows,
    CHECK(far <= options.max_growth + 1e-12);         // within the bound,
    CHECK(quads == Approx(quads_before).epsilon(1e-6));  // so that the count stays that of `before`
  }
  std::vector<double> fine(mesh.n_faces(), 0.5 * options.target);  // nothing above the target: unchanged
  for (double s : error_size_field(mesh, frames, {}, fine, options)) CHECK(s == 1);
  // Errors up to half the target are all alike (quadremesh's face_errors skips measuring them):
  // the field with them set to 0 is the same, bit for bit.
  std::vector<double> mixed = error, floored = error;
  for (auto f : mesh.faces()) {
    const Vec3 c = mesh.calc_face_centroid(f);
    if (mixed[f.idx()] == 0) mixed[f.idx()] = 0.5 * options.target * (0.5 + 0.5 * std::sin(37 * c[0] + 11 * c[1]));
  }
  CHECK(error_size_field(mesh, frames, before, mixed, options) == error_size_field(mesh, frames, before, floored, options));
  CHECK_THROWS_AS(error_size_field(mesh, frames, {}, std::vector<double>(3, 0.0), options), InputError);
  options.target = 0;
  CHECK_THROWS_AS(error_size_field(mesh, frames, {}, fine, options), InputError);
}

TEST_CASE("size field: bad options are refused", "[param][size]") {
  const TriMesh mesh = make_grid(2, 2, 1.0, 1.0);
  const Frames frames = compute_frames(mesh);
  SizeFieldOptions options;
  CHECK_THROWS_AS(curvature_size_field(mesh, frames, options), InputError);
  options.edge_length = 0.1;
  options.min_scale = 0;
  CHECK_THROWS_AS(curvature_size_field(mesh, frames, options), InputError);
  options.min_scale = 0.5;
  options.feature_edge = {true};
  CHECK_THROWS_AS(curvature_size_field(mesh, frames, options), InputError);
}
