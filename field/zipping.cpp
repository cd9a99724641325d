#include "field/zipping.h"

#include <algorithm>
#include <string>

namespace qr {
namespace {
// Adds `scale` * b into a (both sorted by variable).
void add_scaled(SparseIntVector& a, const SparseIntVector& b, int scale) {
  if (b.empty()) return;
  SparseIntVector out;
  out.reserve(a.size() + b.size());
  size_t i = 0, j = 0;
  while (i < a.size() || j < b.size()) {
    if (j == b.size() || (i < a.size() && a[i].first < b[j].first)) out.push_back(a[i++]);
    else if (i == a.size() || b[j].first < a[i].first) out.push_back({b[j].first, scale * b[j].second}), ++j;
    else {
      const int v = a[i].second + scale * b[j].second;
      if (v != 0) out.push_back({a[i].first, v});
      ++i, ++j;
    }
  }
  a = std::move(out);
}
}  // namespace

Zipping zip_period_jumps(const TriMesh& mesh, const std::vector<int>& delta_index,
                         const std::vector<bool>& zipped) {
  const int ne = static_cast<int>(mesh.n_edges()), nf = static_cast<int>(mesh.n_faces());
  Zipping z;
  z.p0.assign(ne, 0);
  z.c.assign(ne, {});
  // 0 = unset, 1 = null (dual spanning tree), 2 = dependent, 3 = free; borders have no dual edge.
  std::vector<char> state(ne, 0);
  for (auto e : mesh.edges())
    if (mesh.is_boundary(e)) state[e.idx()] = 1;
  // Grow the null edges: breadth-first spanning forest of the dual graph.
  std::vector<char> reached(nf, 0);
  std::vector<int> queue;
  for (int seed = 0; seed < nf; ++seed) {
    if (reached[seed]) continue;
    reached[seed] = 1;
    queue.assign(1, seed);
    for (size_t i = 0; i < queue.size(); ++i)
      for (auto h : mesh.fh_range(mesh.face_handle(queue[i]))) {
        const int e = mesh.edge_handle(h).idx();
        if (state[e]) continue;
        const int g = mesh.face_handle(mesh.opposite_halfedge_handle(h)).idx();
        if (reached[g]) continue;
        reached[g] = 1, state[e] = 1, queue.push_back(g);
        z.null_edges.push_back(e);
      }
  }
  // Free edges: the unset edges left out of a spanning forest of the primal graph they form, with
  // every unconstrained vertex merged into one root. Alg. 1 frees "any remaining edge"; taking
  // them all up front this way guarantees a freed edge is never a bridge of the remaining graph.
  // Freeing a bridge would split it and strand a second vertex that cannot be zipped, i.e. a
  // spurious singularity pair. What remains is a forest, so zipping leaves to root sets every
  // constrained vertex but one per closed component (v_last, eq. 15).
  const int nv = static_cast<int>(mesh.n_vertices());
  std::vector<int> root(nv + 1);
  for (int i = 0; i <= nv; ++i) root[i] = i;
  auto find = [&](int x) {
    while (root[x] != x) x = root[x] = root[root[x]];
    return x;
  };
  for (int v = 0; v < nv; ++v)
    if (!zipped[v]) root[v] = nv;
  std::vector<int> unset(nv, 0);
  for (auto e : mesh.edges()) {
    if (state[e.idx()]) continue;
    const auto h = mesh.halfedge_handle(e, 0);
    const int a = find(mesh.from_vertex_handle(h).idx()), b = find(mesh.to_vertex_handle(h).idx());
    if (a == b) {
      state[e.idx()] = 3;
      z.c[e.idx()] = {{static_cast<int>(z.free_edges.size()), 1}};
      z.free_edges.push_back(e.idx());
      continue;
    }
    root[std::max(a, b)] = std::min(a, b);
    ++unset[mesh.from_vertex_handle(h).idx()], ++unset[mesh.to_vertex_handle(h).idx()];
  }
  std::vector<int> vqueue;
  vqueue.reserve(2 * nv);
  for (int v = 0; v < nv; ++v) vqueue.push_back(v);
  std::vector<char> done(nv, 0);
  for (size_t head = 0; head < vqueue.size(); ++head) {
    const int vi = vqueue[head];
    if (!zipped[vi] || done[vi] || unset[vi] != 1) continue;
    const auto v = mesh.vertex_handle(vi);
    // Zip: the one unset dual edge of ∂v* takes what makes the sum of p around v equal delta (14).
    OpenMesh::HalfedgeHandle target;
    int p_sum = 0;
    SparseIntVector c_sum;
    for (auto h : mesh.vih_range(v)) {
      const int e = mesh.edge_handle(h).idx();
      if (!state[e]) { target = h; continue; }
      const int sign = (h.idx() & 1) ? -1 : 1;
      p_sum += sign * z.p0[e];
      add_scaled(c_sum, z.c[e], sign);
    }
    const int e = mesh.edge_handle(target).idx();
    const int sign = (target.idx() & 1) ? -1 : 1;
    z.p0[e] = sign * (delta_index[vi] - p_sum);
    for (auto& entry : c_sum) entry.second *= -sign;
    z.c[e] = std::move(c_sum);
    state[e] = 2;
    z.dependent_edges.push_back(e);
    done[vi] = 1;
    const int w = mesh.from_vertex_handle(target).idx();
    --unset[vi], --unset[w];
    vqueue.push_back(w);
  }
  for (auto v : mesh.vertices())
    if (zipped[v.idx()] && !done[v.idx()] && !mesh.is_isolated(v)) z.last_vertex.push_back(v.idx());
  return z;
}

std::vector<bool> constrain_cycle_sums(const TriMesh& mesh, const std::vector<DualCycle>& cycles,
                                       const std::vector<int>& period_sum, const std::vector<int>& modulus, Zipping& z) {
  std::vector<bool> met(cycles.size(), false);
  for (size_t i = 0; i < cycles.size(); ++i) {
    // The cycle's sum as a + row . k over the current free variables.
    int a = 0;
    SparseIntVector row;
    for (auto h : cycles[i].halfedges) {
      const int e = mesh.edge_handle(h).idx(), sign = (h.idx() & 1) ? -1 : 1;
      a += sign * z.p0[e];
      add_scaled(row, z.c[e], sign);
    }
    if (row.empty()) {
      if (modulus[i] == 0 ? a != period_sum[i] : (a - period_sum[i]) % modulus[i] != 0)
        throw InputError("turning-number constraint " + std::to_string(i) + ": the period jumps along the cycle sum to " +
                         std::to_string(a) + " whatever the design does (the enclosed indices fix it), not " +
                         std::to_string(period_sum[i]) + (modulus[i] ? " mod " + std::to_string(modulus[i]) : ""));
      met[i] = true;
      continue;
    }
    // An earlier exact constraint's pivot has coefficient 0 everywhere now, so it is not in the
    // row; an earlier modular one's (its t) has coefficient modulus, not 1, unless the modulus is 1.
    const auto pivot = std::find_if(row.begin(), row.end(), [](const auto& entry) { return std::abs(entry.second) == 1; });
    if (pivot == row.end()) continue;
    // s k_j = period_sum + modulus t - a - sum over the other l of row_l k_l, with s = +-1: k_j is
    // that expression, variable j standing for t from now on (or unused, coefficient 0, without a
    // modulus).
    const int j = pivot->first, s = pivot->second;
    const int constant = s * (period_sum[i] - a);
    SparseIntVector replacement;
    for (const auto& [l, cl] : row)
      if (l != j) replacement.push_back({l, -s * cl});
      else if (modulus[i] != 0) replacement.push_back({j, s * modulus[i]});
    for (size_t e = 0; e < z.c.size(); ++e) {
      SparseIntVector& c = z.c[e];
      const auto it = std::lower_bound(c.begin(), c.end(), std::pair<int, int>{j, 0},
                                       [](const auto& x, const auto& y) { return x.first < y.first; });
      if (it == c.end() || it->first != j) continue;
      const int cj = it->second;
      z.p0[e] += cj * constant;
      c.erase(it);
      add_scaled(c, replacement, cj);
    }
    met[i] = true;
  }
  return met;
}

}  // namespace qr
