// Integer-grid map (Bommes, Zimmer, Kobbelt 2009, "Mixed-Integer Quadrangulation", ACM TOG 28(3))
// guided by a 4-symmetry direction field: a seamless parameterization whose transitions are exact
// grid symmetries, whose field singularities sit on integer points and whose borders and held
// features lie on integer iso-lines, so that the quads' irregular vertices are the field's
// singularities (no dislocations, unlike PGP).
//
// Method (docs/param.md, "Integer-grid map"):
//  1. the field is combed along a dual spanning tree (BFS from the lowest face of each component):
//     per face a rotation c_f in Z4 such that the combed matching is 0 across tree edges;
//  2. cut graph: the interior edges the tree does not cross, pruned of dangling edges whose tip is
//     an interior vertex that is not singular;
//  3. unknowns (u, v) per vertex in the chart of its first wedge (corners between cut edges); the
//     other wedges follow by x_g = R^r x_f + t across cut edges, t in Z^2 per cut edge;
//  4. energy (MIQ eq. 3): E = sum_f A_f (|grad u - U_f / (h s_f)|^2 + |grad v - V_f / (h s_f)|^2) in
//     the combed charts;
//  5. integer variables: the cut edges' translations, the coordinates of singular vertices, the held
//     coordinates of border and feature vertices; the linear constraints among them (a wedge walk
//     around each vertex must close; a held coordinate is constant along its edge) are eliminated
//     exactly by unimodular column operations (a lattice basis of their integer kernel);
//  6. one CHOLMOD factorization of the whole system with the lattice coordinates last gives both
//     the continuous block's factor and the Schur complement onto the lattice coordinates; the
//     target is rescaled so that the relaxed map covers area / h^2 (the least squares of a
//     non-integrable target shrinks it), then rounded greedily (MIQ §4.3: the variable closest to
//     an integer first, the others updated by the rank-1 conditional) and back-substituted;
//  7. local stiffening (MIQ): where the relaxed map turns faces over, the faces' energies are
//     weighted up by their deviation from the target and the system factored again (at most
//     stiffening_rounds times, while the turned faces get fewer; the best round is kept).
// Steps 1-5, the factorization and the stiffening depend on the mesh, the field and the held edges only; the
// spacing h and the face scale enter through the target, i.e. the right-hand side. So a prepared
// system (prepare_integer_grid_map) is solved at any number of spacings and size fields
// (quadremesh's retries) for the cost of the right-hand side, the rounding and two solves.
#pragma once
#include "field/design.h"
#include "param/parameterization.h"
#include <memory>
#include <stdexcept>
#include <vector>

namespace qr {

// (prepare): read by prepare_integer_grid_map; (solve): by the solve of a prepared system.
struct IgmOptions {
  double edge_length = 0;          // (solve) target grid spacing h in model units (> 0)
  std::vector<double> face_scale;  // (solve) optional per-face multiplier of h (empty = 1 everywhere)
  std::vector<bool> feature_edge;  // (prepare) optional per edge: hard features the quads must follow
  double hold_tolerance = 0.18;    // (prepare) hold where the edge is within atan(0.18) ~ 10° of the field (as PGP)
  std::vector<bool> released_edge;  // (prepare) optional per edge: border or feature edges never held (collapsed_held_edges)
  double max_relaxed_energy = 0.25;  // (solve) above this (relative) relaxed energy the field is not integrable: throw
  int stiffening_rounds = 3;       // (prepare) at most this many refactorizations with stiffened faces (0 = none)
  double stiffening = 1;           // (prepare) c: a face's weight grows by c x its relative deviation per round
  double stiffening_min_share = 1e-4;  // (prepare) no stiffening when fewer faces than this share are turned over
  bool quiet = true;               // no progress on stderr
};

struct IgmStats {
  int faces = 0;
  int cut_edges = 0;              // edges of the pruned cut graph
  int singular_vertices = 0;      // field singularities and vertices whose wedge walk does not close
  int held_coordinates = 0;       // vertex coordinates held at an integer (borders, features)
  int released_edges = 0;         // border and feature edges the field follows but options.released_edge lets go
  int integer_variables = 0;      // before elimination: 2 per cut edge + singular and held coordinates
  int lattice_variables = 0;      // after elimination: the integers actually rounded
  int continuous_variables = 0;
  int field_singular_faces = 0;   // faces touching a singular vertex (flagged singular)
  int flipped_faces = 0;          // other faces whose (u, v) triangle has det <= 0 (flagged singular)
  int relaxed_flipped_faces = 0;  // the same in the relaxed map (before rounding), after stiffening
  int relaxed_flipped_unstiffened = 0;  // ... in the prepare's relaxed map before any stiffening
  int stiffening_rounds = 0;      // stiffening rounds done (IgmOptions::stiffening_rounds; the best one is kept)
  int stiffening_kept_round = 0;  // the round whose weights are kept (0 = none), below stiffening_rounds when the last turned more
  int singular_faces = 0;         // faces flagged singular in the output
  double max_rounding_change = 0; // largest |value - round(value)| met by the greedy rounding
  double energy_relaxed = 0;      // E / sum_f A_f |target|^2 before rounding
  double energy = 0;              // the same after rounding
  double area_ratio = 1;          // (u, v) area of the relaxed map / (area / h^2), before the target is rescaled by it
  double matching_residual = 0;   // as PgpStats: convention check of the field's matching
  double factor_entries = 0;      // CHOLMOD's count of the whole system's factor entries (its lnz)
  double factor_flops = 0;        // and of the numeric factorization's floating-point operations (its fl)
  std::vector<StageTime> times;
};

// Thrown when the field admits no seamless grid at all (see IgmOptions::max_relaxed_energy): not an
// error of the input, a property of the field (PGP's dislocations are then the only way).
struct NotIntegrable : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The spacing-independent part of the integer-grid map (steps 1-5 and the factorization, with the
// Schur complement and its inverse for the rounding): an opaque value, cheap to copy (shared), that
// refers to the mesh, frames and field it was made from (they must outlive it and stay unchanged).
struct IntegerGridMapSystem {
  struct Data;
  std::shared_ptr<const Data> data;
};

// Prepares the system of `mesh` and the field (options.feature_edge, hold_tolerance; which edges
// are held does not depend on h). `stats` (optional) gets the counts (cut edges, singular
// vertices, held coordinates, integer, lattice and continuous variables, matching residual) and the
// stage times so far. Throws InputError on option vectors of the wrong size or N != 4,
// std::runtime_error when the system is not positive definite.
IntegerGridMapSystem prepare_integer_grid_map(const TriMesh& mesh, const Frames& frames, const DirectionField& field,
                                              const IgmOptions& options, IgmStats* stats = nullptr);

// The integer-grid map of a prepared system at options.edge_length and options.face_scale (the
// other options were the prepare's). `stats` (optional) gets the system's counts and this map's
// figures; the solve's stage times are appended to the times already in *stats (so passing the
// prepare's stats keeps its times first). Throws InputError on a non-positive edge length or a
// face_scale of the wrong size, NotIntegrable as below.
Parameterization integer_grid_map(const IntegerGridMapSystem& system, const IgmOptions& options,
                                  IgmStats* stats = nullptr);

// The held edges of `system` that a wall thinner than a quad collapsed in `param` (a map of that
// system): edges with a face whose (u, v) triangle is flipped or degenerate and touches no field
// singularity. Both sides of such a wall are held on iso-lines of the same coordinate, and the
// rounding, which costs least by giving them the same integer, folds the wall to a line; released
// (IgmOptions::released_edge), the wall is crossed by the quads instead. Per edge of the mesh.
std::vector<bool> collapsed_held_edges(const IntegerGridMapSystem& system, const Parameterization& param);

// The integer-grid map of `mesh` by the field (its representative angles and period jumps; N = 4),
// prepare_integer_grid_map and one solve.
// Output as param/parameterization.h: per-halfedge corner (u, v) in each face's own field chart
// (units of h), per-edge transitions (r = field_matching, t exact integers), faces touching a
// singular vertex and flipped faces flagged singular. Throws InputError on a non-positive edge
// length, option vectors of the wrong size or N != 4; NotIntegrable when the field admits no
// seamless grid (relaxed energy above max_relaxed_energy); std::runtime_error when the system is
// not positive definite.
Parameterization integer_grid_map(const TriMesh& mesh, const Frames& frames, const DirectionField& field,
                                  const IgmOptions& options, IgmStats* stats = nullptr);

}  // namespace qr
