// The smoothest N-direction field with optional soft alignment and hard directions, globally, in
// the power representation of Knöppel, Crane, Pinkall and Schröder (2013, "Globally optimal
// direction fields"): per face one complex number u_f = exp(i N theta_f) in the face frame, so the
// N directions become one and the problem is linear. Energy
//   E(u) = sum_e w_e |u_g - r_e u_f|^2  +  (lambda / A) sum_f A_f a_f |u_f - q_f|^2
// with r_e = exp(-i N kappa0(e)) the transport across the dual edge f -> g (a parallel field has
// theta_g = theta_f - kappa0, frames.h), q_f = exp(i N phi_f) the wanted direction, a_f in [0, 1]
// its weight, A the total area (so lambda is scale-free: the field follows q over lengths beyond
// about sqrt(A / lambda)). Hard directions fix u_f. The minimizer x has |x| ~ 1 where the
// alignment binds; where it is weak (or absent: then x = 0) the smoothest field takes over: the
// smallest eigenvector of the same matrix (|u| = 1 on average; restarted Lanczos on the same
// factorization), phase-matched to x, is added with weight 1 - rms|x| per component. The result's singularities are where |u| vanishes, read off by principal
// matching of theta_f = arg(u_f) / N.
#pragma once
#include "field/design.h"
#include <vector>

namespace qr {

struct SmoothFieldInput {
  int N = 4;
  std::vector<double> align_angle, align_weight;  // per face phi_f and a_f (empty = none)
  double lambda = 0;                               // alignment strength
  std::vector<DirectionConstraint> hard;           // fixed faces
  EdgeWeights weights = EdgeWeights::geometric;
};

struct SmoothField {
  std::vector<double> theta;      // per face, theta_f = arg(u_f) / N
  std::vector<double> magnitude;  // per face |u_f| (small near singularities)
  bool eigenvector = false;       // the smallest eigenvector was blended in (weak or no alignment)
  int eigen_iterations = 0;       // back-substitutions of the Lanczos iteration until its residual was small
  double eigenvalue = 0;          // its Rayleigh quotient (mass: face area / mean face area)
  double seconds_factorize = 0, seconds_solve = 0;
};

// Minimizes E (above) with one sparse Cholesky factorization (CHOLMOD, complex) of the F x F
// Hermitian system.
SmoothField smooth_field(const TriMesh& mesh, const Frames& frames, const SmoothFieldInput& input);

}  // namespace qr
