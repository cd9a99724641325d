// Test helpers shared by the parameterization tests.
#pragma once
#include "field/field.h"
#include "field/frames.h"
#include "param/parameterization.h"
#include <catch2/catch.hpp>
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

// Checks that the borders x = x0, x1 of a flat axis-aligned rectangle lie on integer lines of u and
// its borders y = y0, y1 on integer lines of v (within `tolerance` grid units), corner by corner.
inline void check_borders_on_integer_lines(const TriMesh& mesh, const Parameterization& param, double x0, double x1,
                                           double y0, double y1, double tolerance) {
  for (auto h : mesh.halfedges()) {
    if (mesh.is_boundary(h)) continue;
    const Vec3 p = mesh.point(mesh.to_vertex_handle(h));
    const UV x = param.halfedge_uv[h.idx()];
    if (p[0] == x0 || p[0] == x1) CHECK(distance_to_integer(x.u) < tolerance);
    if (p[1] == y0 || p[1] == y1) CHECK(distance_to_integer(x.v) < tolerance);
  }
}

}  // namespace qr
