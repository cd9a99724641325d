// An N-symmetry direction field in the period-jump representation of §3.1.
#pragma once
#include "field/frames.h"
#include "field/topology.h"
#include <vector>

namespace qr {

struct DirectionField {
  int N = 4;
  std::vector<double> theta;      // per face: angle of the representative u0 from d0 (frames.h)
  std::vector<int> period_jump;   // per edge (for halfedge h0, negated for h1); 0 on borders
};

// A vertex where the field is singular: index = numerator / N.
struct Singularity {
  int vertex = -1;
  int numerator = 0;
};

// Period jump of the dual edge of halfedge h (sign follows the orientation).
int period_jump(const TriMesh& mesh, const DirectionField& field, OpenMesh::HalfedgeHandle h);

// Field curvature kappa_d along the dual edge of h: kappa0 + theta(end) - theta(start) + 2 pi p / N (eq. 9).
double field_curvature(const TriMesh& mesh, const Frames& frames, const DirectionField& field,
                       OpenMesh::HalfedgeHandle h);

// Principal matching: the period jumps that make every |kappa_d| <= pi / N, from the angles alone.
std::vector<int> principal_period_jumps(const TriMesh& mesh, const Frames& frames,
                                        const std::vector<double>& theta, int N);

// N * I(v) at an interior vertex (eq. 11): N I0(v) + sum of period jumps around v. Whole-number
// indices (e.g. +1 at the poles of a latitude–longitude field) are found since p is not taken mod N.
int vertex_index(const TriMesh& mesh, const Frames& frames, const DirectionField& field,
                 OpenMesh::VertexHandle v);

// Every interior vertex with a non-zero index, in vertex order.
std::vector<Singularity> singularities(const TriMesh& mesh, const Frames& frames,
                                       const DirectionField& field);

// N * T(gamma) for a dual cycle (eq. 10); an integer since T is a multiple of 1/N.
int turning_number(const TriMesh& mesh, const Frames& frames, const DirectionField& field,
                   const DualCycle& cycle);

// Smoothness energy (16): sum over dual edges of w(e) kappa_d(e)^2, with w the given per-edge
// weights (empty = uniform).
double field_energy(const TriMesh& mesh, const Frames& frames, const DirectionField& field,
                    const std::vector<double>& weights = {});

// The N unit vectors of face f, counterclockwise about the normal, the representative first.
std::vector<Vec3> face_directions(const Frames& frames, const DirectionField& field, int f);

}  // namespace qr
