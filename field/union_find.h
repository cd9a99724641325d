// Disjoint sets over 0..n-1 with path halving; the representative of a set is its smallest member.
#pragma once
#include <algorithm>
#include <cstddef>
#include <numeric>
#include <vector>

namespace qr {

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(std::size_t n = 0) { reset(n); }
  // n singletons again, keeping the storage (a loop of many small sets allocates once).
  void reset(std::size_t n) {
    parent.resize(n);
    std::iota(parent.begin(), parent.end(), 0);
  }
  int find(int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  // Joins the sets of a and b; false when they were one already.
  bool unite(int a, int b) {
    a = find(a), b = find(b);
    if (a == b) return false;
    parent[std::max(a, b)] = std::min(a, b);
    return true;
  }
};

}  // namespace qr
