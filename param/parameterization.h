// The contract between the parameterization (param/) and quad extraction (remesh/).
//
// Every face f carries its own chart: (u, v) real numbers at its three corners, stored per
// halfedge h of f as the coordinates of to_vertex(h) seen from face(h). Inside a face the map is
// linear. Across the interior edge of halfedge h0 = halfedge(e, 0), the chart of g = face(h1) is
// obtained from the chart of f = face(h0) by an exact grid symmetry:
//     x_g = R^r x_f + t,    R = rotation by +90° ((u, v) -> (-v, u)),  r in {0,1,2,3},  t in Z^2,
// so the corner coordinates of the shared edge agree up to that transition (to ~1e-9 of the
// coordinates) and integer iso-lines continue across edges. Faces flagged `singular` (around field
// singularities, or where the periodic coordinates could not be made consistent) obey none of
// this inside; extraction treats them on its own.
#pragma once
#include "field/mesh.h"
#include <array>
#include <vector>

namespace qr {

struct UV {
  double u = 0, v = 0;
};

struct Transition {
  int r = 0;                  // quarter turns
  std::array<int, 2> t{0, 0};  // integer translation
};

struct Parameterization {
  std::vector<UV> halfedge_uv;         // per halfedge (unused on border halfedges)
  std::vector<Transition> transition;  // per edge, from face(h0)'s chart to face(h1)'s; identity on borders
  std::vector<bool> singular;          // per face
  double edge_length = 0;              // the grid spacing h in model units: one unit of (u, v) is h
};

// Applies the transition of edge e in the direction of halfedge h (inverse when h is h1).
UV apply_transition(const Transition& t, const UV& x, bool inverse);

}  // namespace qr
