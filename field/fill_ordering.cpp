#include "field/fill_ordering.h"

#include <algorithm>
#include <cholmod.h>
#include <stdexcept>

namespace qr {

std::vector<int> grouped_nested_dissection(int n, const int* outer, const int* inner, const std::vector<int>& group,
                                           int groups) {
  if (static_cast<int>(group.size()) != n) throw std::logic_error("grouped_nested_dissection: one group per unknown");
  // The unknowns of each group (counting sort, increasing within a group).
  std::vector<int> start(groups + 1, 0), member(n);
  for (int g : group) ++start[g + 1];
  for (int g = 0; g < groups; ++g) start[g + 1] += start[g];
  {
    std::vector<int> next(start.begin(), start.end() - 1);
    for (int i = 0; i < n; ++i) member[next[group[i]]++] = i;
  }
  // The group graph's arcs as stored (a -> b for an entry in a column of a, row of b), each once,
  // then symmetrized (the pattern may hold one triangle only): rows of the graph = arcs out of a
  // plus arcs into a, duplicates dropped with a marker per group.
  std::vector<int> arc_start(groups + 1, 0), arc;
  std::vector<int> mark(groups, -1);
  for (int a = 0; a < groups; ++a) {
    for (int k = start[a]; k < start[a + 1]; ++k)
      for (int e = outer[member[k]]; e < outer[member[k] + 1]; ++e)
        if (const int b = group[inner[e]]; b != a && mark[b] != a) mark[b] = a, arc.push_back(b);
    arc_start[a + 1] = static_cast<int>(arc.size());
  }
  std::vector<int> in_start(groups + 1, 0), in(arc.size());
  for (int b : arc) ++in_start[b + 1];
  for (int g = 0; g < groups; ++g) in_start[g + 1] += in_start[g];
  {
    std::vector<int> next(in_start.begin(), in_start.end() - 1);
    for (int a = 0; a < groups; ++a)
      for (int k = arc_start[a]; k < arc_start[a + 1]; ++k) in[next[arc[k]]++] = a;
  }
  std::vector<int> p(groups + 1, 0), rows;
  rows.reserve(2 * arc.size());
  std::fill(mark.begin(), mark.end(), -1);
  for (int a = 0; a < groups; ++a) {
    const std::size_t first = rows.size();
    for (int k = arc_start[a]; k < arc_start[a + 1]; ++k) mark[arc[k]] = a, rows.push_back(arc[k]);
    for (int k = in_start[a]; k < in_start[a + 1]; ++k)
      if (mark[in[k]] != a) mark[in[k]] = a, rows.push_back(in[k]);
    std::sort(rows.begin() + first, rows.end());
    p[a + 1] = static_cast<int>(rows.size());
  }
  std::vector<int>().swap(arc), std::vector<int>().swap(in);

  cholmod_common common;
  cholmod_start(&common);
  cholmod_sparse graph{};
  graph.nrow = graph.ncol = groups;
  graph.nzmax = std::max<std::size_t>(rows.size(), 1);
  graph.p = p.data();
  graph.i = rows.data();
  graph.stype = 1;  // symmetric: CHOLMOD reads the upper triangle (the graph holds both)
  graph.itype = CHOLMOD_INT;
  graph.xtype = CHOLMOD_PATTERN;
  graph.dtype = CHOLMOD_DOUBLE;
  graph.sorted = true;
  graph.packed = true;
  std::vector<int> group_order(groups);
  const bool ok = groups == 0 || cholmod_metis(&graph, nullptr, 0, true, group_order.data(), &common);
  cholmod_finish(&common);
  if (!ok) throw std::runtime_error("fill ordering: METIS nested dissection failed");

  std::vector<int> order;
  order.reserve(n);
  for (int g : group_order) order.insert(order.end(), member.begin() + start[g], member.begin() + start[g + 1]);
  return order;
}

}  // namespace qr
