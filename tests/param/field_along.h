// Test helpers shared by the parameterization tests.
#pragma once
#include "field/field.h"
#include "field/frames.h"
#include <cmath>

namespace qr {

// A field following `direction(centroid)` in every face, with the principal matching.
template <class Direction>
DirectionField field_along(const TriMesh& mesh, const Frames& frames, Direction direction) {
  DirectionField field;
  field.N = 4;
  for (auto f : mesh.faces()) field.theta.push_back(angle_in_face(frames, f.idx(), direction(mesh.calc_face_centroid(f))));
  field.period_jump = principal_period_jumps(mesh, frames, field.theta, 4);
  return field;
}

inline double distance_to_integer(double x) { return std::abs(x - std::round(x)); }

}  // namespace qr
