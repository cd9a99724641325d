// Measures of a parameterization against its field: flips, alignment, spacing, transitions.
// Used by the tests and the benchmarks; nothing here changes the parameterization.
#pragma once
#include "field/field.h"
#include "param/parameterization.h"
#include <vector>

namespace qr {

struct ParamQuality {
  int measured_faces = 0;          // faces not flagged singular
  int flipped_faces = 0;           // of those, faces whose (u, v) triangle has det <= 0
  double angle_mean_deg = 0;       // angle between grad u and U_f, and between grad v and V_f
  double angle_p99_deg = 0;        //   (both per face), over the measured faces
  double spacing_mean = 0;         // iso-line spacing 1/|grad u|, 1/|grad v| divided by h s_f
  double spacing_p1 = 0, spacing_p99 = 0;
  int away_faces = 0;              // measured faces more than `away_rings` vertex rings from singular faces
  double away_within_10pct = 0;    // fraction of their spacings within 10% of h s_f
  double transition_residual = 0;  // max |x_g - (R^r x_f + t)| at shared corners of regular faces
};

// Measures `param` on `mesh` with the field (frames + representatives) it was computed from.
// face_scale: the per-face multiplier of h the parameterization was asked for (empty = 1).
ParamQuality measure_parameterization(const TriMesh& mesh, const Frames& frames, const DirectionField& field,
                                      const Parameterization& param, const std::vector<double>& face_scale = {},
                                      int away_rings = 2);

}  // namespace qr
