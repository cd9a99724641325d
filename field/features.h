// Sharp features as hard direction constraints: edges whose dihedral angle exceeds a threshold, and
// border edges, constrain the faces beside them to follow the edge. Where feature lines meet at an
// angle far from a multiple of 90 degrees (a cross field cannot follow both), the weaker line gives
// up its constraint on the faces at that corner, and the corner is reported.
#pragma once
#include "field/design.h"
#include <vector>

namespace qr {

struct FeatureOptions {
  double feature_angle_deg = 35;    // an interior edge is sharp when its dihedral angle exceeds this
  bool borders = true;              // border edges are features
  double corner_tolerance_deg = 20; // lines meeting within this of a multiple of 360/N degrees agree
};

// Where two feature edges meet at an angle an N-field cannot follow exactly.
//  corner: at `vertex` the lines meet far from a multiple of 360/N degrees (e.g. 45): the weaker
//          edge `released_edge` constrains neither of its faces, `kept_edge` does.
//  face:   one face has both edges and can follow only one (they are within the corner tolerance
//          but more than 1 degree off a multiple of 360/N): `released_edge` is not followed in `face`.
struct FeatureConflict {
  enum Kind { corner, face } kind = corner;
  int vertex = -1;
  int kept_edge = -1, released_edge = -1;
  int face_number = -1;  // for face conflicts
  double angle_deg = 0;  // angle between the two edges at the vertex
};

struct Features {
  std::vector<char> is_feature;                 // per edge
  std::vector<int> edges;                       // feature edges, in edge order
  std::vector<DirectionConstraint> directions;  // one per constrained face, in face order
  std::vector<int> constraining_edge;           // per face: the feature edge it follows, or -1
  std::vector<FeatureConflict> conflicts;       // corner conflicts in vertex order, then face ones
  std::vector<char> released;                   // per edge: released at a corner or in a face
};

// Dihedral angle of interior edge e (0 = flat), in radians; pi for a border edge.
double dihedral_angle(const TriMesh& mesh, OpenMesh::EdgeHandle e);

// Finds the feature edges and the direction constraints they give (one per face beside a feature
// edge, along the strongest such edge of the face that is not released at a corner). N is the
// symmetry order the constraints are for (features agree modulo 360/N degrees).
Features detect_features(const TriMesh& mesh, int N, const FeatureOptions& options = {});

}  // namespace qr
