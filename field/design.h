// Field design (Alg. 2, §5): the smoothest N-field with exactly the prescribed singularities and
// the prescribed directions, by Zipping then two least-squares passes over one factorization.
#pragma once
#include "field/field.h"
#include "field/zipping.h"
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace qr {

struct DirectionConstraint {
  int face = -1;
  Vec3 direction;  // any non-zero vector; projected onto the face plane
};

// A prescribed turning number on a dual cycle (Alg. 2 lets the generators' be fixed; Zipping
// alone leaves them free): N * T(cycle) = turning (eq. 10), or with a modulus, N * T = turning
// mod modulus, the design choosing the smoothest such value (modulus N: whole turns, trivial Z_N
// holonomy along the cycle).
struct LoopConstraint {
  DualCycle cycle;
  int turning = 0;
  int modulus = 0;
};

struct DesignConstraints {
  int N = 4;
  std::vector<Singularity> singularities;       // index = numerator / N at interior vertices
  std::vector<DirectionConstraint> directions;  // hard constraints (18)
  std::vector<int> remainder_vertices;          // vertices allowed to take the Poincaré–Hopf remainder
  std::vector<LoopConstraint> loops;            // turning numbers of cycles, e.g. of the homology generators
};

enum class EdgeWeights { uniform, geometric };

struct DesignOptions {
  EdgeWeights weights = EdgeWeights::geometric;
  bool fill_holes = false;  // constrain border vertices too (§4.3, last paragraph)
  // Optional per-face angles of a field to follow when choosing which of the N representatives
  // a direction constraint takes (used when there are many constraints); empty = choose by pass 1.
  std::vector<double> reference_theta;
  // Optional soft alignment: per-face target angle (mod 2pi/N) and weight (0 = none).
  std::vector<double> align_theta, align_weight;
  // The Laplacian smoothing term near constrained directions (§5.2, last paragraph): weight of
  // (Laplacian of theta)^2 on the faces within `constraint_smoothing_rings` of a constrained face.
  double constraint_smoothing = 0;
  int constraint_smoothing_rings = 3;
  // Optional per-edge transport for the smoothness energy in place of the frames' kappa0 (a
  // connection with the curvature spread, spread_curvature.h); indices, loop turning numbers and
  // the result's frames stay the mesh's own. Empty = kappa0. Not with fill_holes.
  std::vector<double> connection;
  bool quiet = true;
};

struct StageTime {
  std::string stage;
  double seconds = 0;
};

struct DesignResult {
  DirectionField field;
  Frames frames;
  Topology topology;
  Zipping zipping;
  double energy = 0;              // (16) with the chosen weights
  std::vector<StageTime> times;
  // Index the remainder vertices and filled holes took (N * I), for the report.
  std::vector<Singularity> remainder_indices;
  std::vector<int> hole_indices;  // per border loop with fill_holes: N * index of the virtual vertex
  // Per loop constraint: met, or left free because no free period jump could take it (see
  // constrain_cycle_sums in zipping.h).
  std::vector<bool> loops_met;
};

// Designs the field. Throws InputError when the constraints are inconsistent: index not k/N,
// prescribed indices not summing to chi on a closed component (unless a remainder vertex is given),
// a singularity on a border vertex, a face constrained twice, an unknown vertex or face, a zero
// direction, a loop's turning number that the singularities fix to another value.
DesignResult design_field(const TriMesh& mesh, const DesignConstraints& constraints,
                          const DesignOptions& options = {});

// The part of a design that does not depend on the singularities: frames, edge weights, which
// faces are free, the soft terms and the factorized smoothness matrix of the angles (its period
// jump columns and right-hand sides come from Zipping, so they are built per singularity set).
// Cheap to copy (the factorization is shared); the mesh must outlive it.
class PreparedDesign {
 public:
  // Checks and prepares everything but the singularities and loops; constraints.singularities and
  // constraints.loops are ignored (give each set to design_field below). Throws InputError like
  // design_field.
  PreparedDesign(const TriMesh& mesh, const DesignConstraints& constraints, const DesignOptions& options = {});
  // The stages of the preparation (frames, assembly, factorization) and their times.
  const std::vector<StageTime>& times() const;
  struct Data;

 private:
  std::shared_ptr<const Data> data_;
  friend DesignResult design_field(const PreparedDesign& prepared, const std::vector<Singularity>& singularities,
                                   const std::vector<LoopConstraint>& loops, const std::vector<int>& remainder_vertices);
};

// Designs the field with exactly these singularities and loop turning numbers on a prepared
// design: the same result as design_field(mesh, constraints with these singularities and loops
// and, added to its own, these remainder vertices, options), without refactorizing (the matrix
// does not depend on which vertices Zipping constrains). The result's times are this call's
// stages only. Throws InputError as design_field does.
DesignResult design_field(const PreparedDesign& prepared, const std::vector<Singularity>& singularities,
                          const std::vector<LoopConstraint>& loops = {},
                          const std::vector<int>& remainder_vertices = {});

// Per-edge weights: 1 (the paper's) or |e| / |e*| (discretizes the Dirichlet energy, so the
// energy does not depend on how densely the surface is triangulated).
std::vector<double> edge_weights(const TriMesh& mesh, EdgeWeights weights);

}  // namespace qr
