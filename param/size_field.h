// Adaptive grid spacing: a per-face scale s_f of the spacing h (IgmOptions::face_scale,
// PgpOptions::face_scale) that shrinks the quads where a quad of side h would cut through the
// surface, normalized so that the number of quads stays what h asks for (docs/param.md, "Size
// field").
//
// Chordal error: an edge of length a on a surface of normal curvature k deviates from it by the
// sagitta k a^2 / 8. Quads whose sagitta at side h would exceed tolerance * h get side
// a = sqrt(8 tolerance h / k) (at least min_scale * h); then every scale is multiplied by one
// factor g >= 1 so that sum_f A_f / (g s_f h)^2 = sum_f A_f / h^2: the quads taken by curved
// regions (tips, fingers, horns, sharp corners) come from the flat ones.
#pragma once
#include "field/frames.h"
#include <vector>

namespace qr {

struct SizeFieldOptions {
  double edge_length = 0;       // h in model units (> 0)
  double tolerance = 0.05;      // allowed sagitta of a quad edge, as a fraction of h (> 0)
  double min_scale = 0.5;       // smallest spacing before normalization, as a fraction of h (0 < . <= 1)
  double grading = 2;            // log s is averaged over this many h (0 = not graded)
  std::vector<bool> feature_edge;  // optional per edge: sharp creases the quads follow (no chordal error across them)
};

// Per-face curvature |k1| + |k2| (Cohen-Steiner and Morvan's integrated shape operator, traced with
// absolute dihedral angles): sum over the face's interior non-feature edges of
// |dihedral| |e| / 2, over the face's area (exact 1 / r on a cylinder, 2 / r on a sphere, which
// overestimates the largest normal curvature: conservative), then averaged over a geodesic radius
// of about h / 2 (area-weighted rounds over edge neighbours, (h / 2 mean edge)^2 of them, at most
// 100) so that it measures the surface at the quads' scale, not the triangulation's noise. Sharp
// creases (feature_edge) are left out: the quads follow them, no chordal error across them.
std::vector<double> quad_scale_curvature(const TriMesh& mesh, const Frames& frames, const SizeFieldOptions& options);

// The per-face scale of h described above: min(1, max(min_scale, sqrt(8 tolerance / (k h)))) for
// k = quad_scale_curvature, its logarithm averaged over `grading` h (a seamless map follows only a
// gradual change of spacing), times the normalization factor g. Throws InputError on bad options.
std::vector<double> curvature_size_field(const TriMesh& mesh, const Frames& frames, const SizeFieldOptions& options);

// Error-driven size field (issue #5): the next scale of a map whose placed quads were measured.
struct ErrorSizeOptions {
  double edge_length = 0;   // h of the measured map, model units (> 0)
  double target = 0;        // allowed distance between quads and input, model units (> 0)
  double min_factor = 0.4;  // a face shrinks by at most this factor per step (0 < . <= 1)
  double exponent = 1;      // the shrink is (target / e)^exponent (> 0; see below)
  double max_growth = 1.25; // faces with slack grow by at most this factor (>= 1)
  double spread = 1;        // a face's shrink reaches this many h around it (its quads' neighbours)
  double grading = 1;       // log s is averaged over this many h (0 = not graded)
};

// From the measured error e_f of each face (the largest distance between quads and input of the
// samples nearest face f, both directions, model units) and the scale s_f the measured map used
// (empty = uniform): the scale of the next map. Where e_f > target the face shrinks by
// (target / e_f)^exponent, at most min_factor. The chordal error of a quad of side a goes as a^2,
// which asks for the exponent 1/2, but a seamless map follows only about half of a change of
// log-spacing (u takes it, v cannot without curl: docs/param.md), hence the default 1. The
// smallest factor within `spread` h is taken (the error of one sample is the quads' around it),
// then log s is averaged over `grading` h. The quads gained are given back by the faces with slack:
// every s_f is multiplied by g^w_f, w_f = 1 where the error (its largest value within `spread` h)
// is at most target / 2, 0 from the target up, linear in between, with the one g in
// [1, max_growth] that keeps sum_f A_f / s_f^2 of the measured map (bisection; max_growth when even
// that cannot, the spacing is then left to the caller's count calibration). Throws InputError on
// bad options or sizes.
std::vector<double> error_size_field(const TriMesh& mesh, const Frames& frames, const std::vector<double>& scale,
                                     const std::vector<double>& error, const ErrorSizeOptions& options);

// Multiplies `scale` by the factor g that makes sum_f A_f / s_f^2 = sum_f A_f (the quad count of
// the uniform spacing h); returns g.
double normalize_size_field(const Frames& frames, std::vector<double>& scale);

}  // namespace qr
