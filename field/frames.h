// Discrete representation of §3.1: per-face reference direction d0, per-dual-edge base curvature
// kappa0 (eq. 9), angle defects and base-field indices (eq. 12).
//
// Conventions used by the whole field library:
//  - the dual edge of halfedge h goes from face(h) to face(opposite(h)); only interior edges have
//    one. Values stored per edge e refer to its halfedge h0 = halfedge(e, 0); the opposite
//    halfedge carries the negated value.
//  - the dual cycle around a vertex v (∂v*) is the sequence of halfedges pointing into v, which
//    walks the faces around v counterclockwise; so a source has index +1.
//  - a direction in face f is an angle about the face normal, measured from d0(f) towards
//    n(f) × d0(f).
#pragma once
#include "field/mesh.h"
#include <vector>

namespace qr {

struct Frames {
  std::vector<Vec3> normal;         // per face, unit
  std::vector<Vec3> d0;             // per face, unit reference direction (first edge of the face)
  std::vector<double> area;         // per face
  std::vector<double> kappa0;       // per edge: angle in (-pi, pi] from d0(face(h0)) to d0(face(h1)), 0 on borders
  std::vector<double> angle_defect; // per vertex: 2pi - sum of corner angles (pi - sum on borders)
  std::vector<int> base_index;      // per interior vertex: I0(v) (eq. 12), an integer; 0 on border vertices
};

// Builds the frames of every face and dual edge. Throws InputError on a degenerate face.
Frames compute_frames(const TriMesh& mesh);

// Angle of the tangent vector v in face f, about the face normal, from d0(f).
double angle_in_face(const Frames& frames, int f, const Vec3& v);

// Unit tangent vector of angle theta in face f.
Vec3 direction_in_face(const Frames& frames, int f, double theta);

// Base curvature of the dual edge of halfedge h (signed by orientation).
double kappa0(const TriMesh& mesh, const Frames& frames, OpenMesh::HalfedgeHandle h);

// Wraps an angle to (-pi, pi].
double wrap_angle(double a);

}  // namespace qr
