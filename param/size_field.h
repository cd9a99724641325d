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

// Multiplies `scale` by the factor g that makes sum_f A_f / s_f^2 = sum_f A_f (the quad count of
// the uniform spacing h); returns g.
double normalize_size_field(const Frames& frames, std::vector<double>& scale);

}  // namespace qr
