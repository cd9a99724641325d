// Periodic Global Parameterization (Ray, Lévy, Sheffer, Alliez 2006, "Periodic Global
// Parameterization", ACM TOG 25(4)) guided by a 4-symmetry direction field.
//
// Unknowns: per vertex, the two periodic coordinates as unit complex numbers
// z_u = exp(2 pi i u), z_v = exp(2 pi i v), expressed in a vertex frame (the field of one incident
// face, carried to the other faces around the vertex by the field's matching). Energy (the PGP
// energy, eq. 3 of the paper, discretized per face edge):
//     E(z) = sum_f sum_{(i,j) in f} | P_f,j - exp(2 pi i Delta_f,ij) P_f,i |^2,
//     Delta_f,ij = ((x_j - x_i) . U_f, (x_j - x_i) . V_f) / (h s_f),
// with P_f,i the phases of vertex i rotated into face f's frame (a signed swap and conjugation of
// (z_u, z_v) per quarter turn) and (U_f, V_f) the field's representative and its +90° rotation.
// The quarter-turn transitions make E real-quadratic (not complex-linear): 4 real unknowns per
// vertex, a positive-semidefinite connection Laplacian L.
//
// Solver: the smallest-eigenvector problem of PGP on unit phases (no vertex is locked; the
// solution is defined up to a global translation), by a multiresolution scheme: vertices are
// paired along their strongest coupling into a hierarchy (Galerkin coarse systems P^T A P with
// the field's transport in P), the coarsest level is solved by inverse iteration with per-vertex
// renormalization, x <- normalize((A + sigma D)^-1 (sigma D x + lambda c)) on one CHOLMOD
// factorization (A = L + lambda C, D = vertex degrees, C = held border/feature coordinates), and the
// phases are carried up and smoothed by Gauss-Seidel on unit z_u, z_v at each finer level. Meshes
// with at most `coarse_vertices` vertices are solved by the inverse iteration alone.
// See docs/param.md for the details, the singular-triangle rules and the measured figures.
#pragma once
#include "field/design.h"
#include "param/parameterization.h"
#include <string>
#include <vector>

namespace qr {

struct PgpOptions {
  double edge_length = 0;          // target grid spacing h in model units (> 0)
  std::vector<double> face_scale;  // optional per-face multiplier of h (empty = 1 everywhere)
  std::vector<bool> feature_edge;  // optional per edge: hard features the quads must follow
  bool curl_correction = true;     // rescale U and V per face to make the field closer to integrable
  double curl_scale_limit = 0.1;   // the curl correction changes the spacing by at most this fraction
  double hold_weight = 100;        // weight (relative to the vertex degree) of the held coordinates
  double hold_tolerance = 0.18;    // hold only where the edge is within atan(0.18) ~ 10° of the field
  double shift = 1e-3;             // sigma: step of the inverse iteration (smaller = closer to pure)
  int iterations = 20;             // inverse-iteration steps on the coarsest level's factorization
  int coarse_vertices = 5000;      // the hierarchy stops at this many rows (smaller meshes: no hierarchy)
  int sweeps = 10;                 // Gauss-Seidel sweeps per finer level
  bool quiet = true;               // no progress on stderr
};

struct PgpStats {
  int faces = 0;
  int field_singular_faces = 0;  // faces touching a field singularity (or a non-closing vertex frame)
  int phase_singular_faces = 0;  // faces whose corner phases do not close (a dislocation of u or v)
  int flipped_faces = 0;         // other faces whose lifted (u, v) triangle has det <= 0
  int seam_faces = 0;            // other faces beside an edge whose two shared corners disagree on t
  int singular_faces = 0;        // faces flagged singular in the output (union of the four)
  int held_vertices = 0;         // vertices with a coordinate held at an integer (borders, features)
  double matching_residual = 0;  // max |field curvature - transport - quarter turns|: convention check
  double energy = 0;             // E(z) / sum of weights at the solution
  double curl_before = 0, curl_after = 0;  // RMS per-edge mismatch of the 1-forms (in periods)
  std::vector<StageTime> times;
};

// The parameterization of `mesh` by the field (its representative angles and period jumps). The
// output follows param/parameterization.h: per-halfedge corner (u, v) in each face's chart (in units
// of h), per-edge Z4 x Z^2 transitions, singular faces flagged. Throws InputError on a non-positive
// edge length or option vectors of the wrong size.
Parameterization periodic_parameterization(const TriMesh& mesh, const Frames& frames,
                                           const DirectionField& field, const PgpOptions& options,
                                           PgpStats* stats = nullptr);

// The spacing h giving about `target_quads` quads on the whole surface: sqrt(area / target_quads).
double edge_length_for_quads(const TriMesh& mesh, int target_quads);

// Per edge: the matching r in Z4 of the field, such that the chart of face(h1) is the chart of
// face(h0) rotated by r quarter turns (x_g = R^r x_f); derived from the period jumps through
// field_curvature, whatever the sign convention. `residual` (optional) gets the largest distance of
// kappa_d - transport from a multiple of pi/2 (should be ~1e-12).
std::vector<int> field_matching(const TriMesh& mesh, const Frames& frames, const DirectionField& field,
                                double* residual = nullptr);

}  // namespace qr
