// Fill-reducing orderings for the sparse Cholesky factorizations (given to CHOLMOD as
// CHOLMOD_GIVEN): nested dissection (METIS_NodeND through CHOLMOD's Partition module,
// cholmod_metis) of the graph of the unknowns' groups — e.g. the mesh vertex of each coordinate —
// expanded to the unknowns, each group's unknowns consecutive. Ordering the small group graph costs
// a fraction of ordering the matrix itself (CHOLMOD_METIS on a 1M-unknown map: 16.6 s) and keeps
// nested dissection's smaller factors (docs/param.md, "Nested dissection of the vertex graph").
#pragma once
#include <Eigen/Sparse>
#include <stdexcept>
#include <vector>

namespace qr {

// The elimination order of the unknowns of a symmetric n x n sparse pattern: order[k] = the
// unknown eliminated k-th. `outer` (n + 1 column starts) and `inner` (row numbers) are a
// compressed column pattern holding either triangle or both (the graph is symmetrized);
// group[i] in [0, groups) is unknown i's group. Groups are ordered by METIS nested dissection of
// their graph (groups a and b adjacent when some entry couples an unknown of a with one of b),
// postordered; within a group the unknowns keep their numbering. Deterministic (METIS's fixed
// seed). Throws std::runtime_error when METIS fails.
std::vector<int> grouped_nested_dissection(int n, const int* outer, const int* inner, const std::vector<int>& group,
                                           int groups);

// The same for a compressed Eigen matrix (its pattern only).
template <class Scalar>
std::vector<int> grouped_nested_dissection(const Eigen::SparseMatrix<Scalar>& matrix, const std::vector<int>& group,
                                           int groups) {
  if (!matrix.isCompressed()) throw std::logic_error("grouped_nested_dissection: the matrix is not compressed");
  return grouped_nested_dissection(static_cast<int>(matrix.cols()), matrix.outerIndexPtr(), matrix.innerIndexPtr(), group,
                                   groups);
}

}  // namespace qr
