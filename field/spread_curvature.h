// A connection whose curvature is the mesh's angle defects spread over a length: the field then
// places its singularities by the shape at that scale, not by how the tessellation concentrated
// the curvature at its vertices (a coarse mesh holds a horn's tip, 90-140 degrees, at one vertex,
// a fine one spreads it over dozens). Only kappa0 (the transport across dual edges) and
// angle_defect change; base indices (eq. 12) and so every index formula stay the same.
#pragma once
#include "field/frames.h"

namespace qr {

struct SpreadStats {
  double length = 0;                // the spreading length used (0: not spread)
  double largest_change_deg = 0;    // the largest change of a dual edge's transport
  double largest_defect_deg = 0;    // the largest |angle defect| of an interior vertex, before
  double largest_spread_deg = 0;    // and after
  int held_vertices = 0;            // cones kept whole (too sharp to spread within max_change_deg)
};

// `frames` with the interior vertices' angle defects delta spread by one implicit heat step of
// time length^2, (M + length^2 L) K = delta, delta' = M K (L the cotan Laplacian over the edges
// between interior vertices, negative weights dropped; M the vertex areas; sums kept per part),
// and kappa0 changed by c with sum over each dual cycle c = delta - delta' (eq. 12 keeps its
// integers): c = u(from) - u(to) along each such edge, G u = delta' - delta with G the graph
// Laplacian (the smallest such 1-form). Principal matching must still read the same period
// jumps, so no |c| may exceed max_change_deg: the vertex of larger |delta| of an edge over it keeps
// its defect whole (held; at most 4 rounds of holding more, then `frames` is returned unchanged).
// Two sparse Cholesky factorizations (CHOLMOD), one solve of each per round.
// The default limit: principal matching of the output must still read the design's period jumps,
// whose own turns add a few degrees to the change (spot_lowres at its mean edge: 37 degrees,
// principal matching's largest turn 43).
inline constexpr double kSpreadMaxChangeDeg = 40;

Frames spread_curvature(const TriMesh& mesh, const Frames& frames, double length,
                        double max_change_deg = kSpreadMaxChangeDeg, SpreadStats* stats = nullptr);

}  // namespace qr
