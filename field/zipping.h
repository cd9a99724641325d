// Zipping (Alg. 1, §4): period jumps that give every constrained vertex its prescribed index,
// written as p(e) = p0(e) + c(e) · k_free with integer dependency vectors over the free edges.
#pragma once
#include "field/topology.h"
#include <utility>
#include <vector>

namespace qr {

// Sparse integer vector over the free variables: (free variable, coefficient) pairs, sorted.
using SparseIntVector = std::vector<std::pair<int, int>>;

struct Zipping {
  std::vector<int> p0;                 // per edge (for halfedge h0); 0 on borders
  std::vector<SparseIntVector> c;      // per edge: dependency on the free period jumps
  std::vector<int> free_edges;         // edge of each free variable, in the order they were freed
  std::vector<int> last_vertex;        // per closed component: the vertex v_last that takes the remainder (15)
  std::vector<int> null_edges, dependent_edges;  // counts by class are what reports show
};

// delta_index[v] = N (I_c(v) - I0(v)) (eq. 14) for each vertex; vertices with zipped[v] == false
// (border vertices, the user's remainder vertex) are left unconstrained. On a closed component
// with every vertex zipped, the last vertex reached takes the remainder (15). Linear time.
Zipping zip_period_jumps(const TriMesh& mesh, const std::vector<int>& delta_index,
                         const std::vector<bool>& zipped);

// Turning-number constraints on cycles (Alg. 2; Zipping leaves the generators' turning numbers
// free, §4.2): the period jumps summed along cycle i (oriented as period_jump() does) must equal
// period_sum[i] + modulus[i] t_i for an integer t_i (modulus 0: exactly period_sum[i]). Each
// constraint is solved for one free variable of coefficient +-1 in it, which is substituted into
// every edge's p0 and c and, with a modulus, becomes t_i: what stays free keeps all the
// constraints, and the design's two passes (which choose t_i) need no change. Returns per cycle
// whether it is met: false when no free variable of unit coefficient is left for it (it is then
// left free). Throws InputError when the cycle's sum is fixed (by the vertex indices or earlier
// cycles) to a value the constraint excludes.
std::vector<bool> constrain_cycle_sums(const TriMesh& mesh, const std::vector<DualCycle>& cycles,
                                       const std::vector<int>& period_sum, const std::vector<int>& modulus, Zipping& z);

}  // namespace qr
