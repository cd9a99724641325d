#include "field/topology.h"
#include "field/union_find.h"

#include <algorithm>
#include <numeric>

namespace qr {
namespace {
using HH = OpenMesh::HalfedgeHandle;

}  // namespace

Topology compute_topology(const TriMesh& mesh) {
  Topology t;
  const int nf = static_cast<int>(mesh.n_faces());
  t.face_component.assign(nf, -1);
  std::vector<int> queue;
  for (int seed = 0; seed < nf; ++seed) {
    if (t.face_component[seed] >= 0) continue;
    const int c = static_cast<int>(t.components.size());
    t.components.push_back({});
    t.components.back().first_face = seed;
    queue.assign(1, seed);
    t.face_component[seed] = c;
    for (size_t i = 0; i < queue.size(); ++i) {
      for (auto g : mesh.ff_range(mesh.face_handle(queue[i])))
        if (t.face_component[g.idx()] < 0) t.face_component[g.idx()] = c, queue.push_back(g.idx());
    }
    t.components[c].faces = static_cast<int>(queue.size());
  }
  t.vertex_component.assign(mesh.n_vertices(), -1);
  for (auto v : mesh.vertices()) {
    for (auto h : mesh.voh_range(v)) {
      auto f = mesh.face_handle(h);
      if (f.is_valid()) { t.vertex_component[v.idx()] = t.face_component[f.idx()]; break; }
    }
    if (t.vertex_component[v.idx()] >= 0) ++t.components[t.vertex_component[v.idx()]].vertices;
  }
  for (auto e : mesh.edges()) ++t.components[t.vertex_component[mesh.to_vertex_handle(mesh.halfedge_handle(e, 0)).idx()]].edges;
  std::vector<bool> seen(mesh.n_halfedges(), false);
  for (auto h : mesh.halfedges()) {
    if (!mesh.is_boundary(h) || seen[h.idx()]) continue;
    std::vector<HH> loop;
    for (HH g = h; !seen[g.idx()]; g = mesh.next_halfedge_handle(g)) seen[g.idx()] = true, loop.push_back(g);
    const int c = t.vertex_component[mesh.to_vertex_handle(h).idx()];
    ++t.components[c].borders;
    t.border_loops.push_back(std::move(loop));
    t.border_component.push_back(c);
  }
  for (auto& c : t.components) {
    c.euler = c.vertices - c.edges + c.faces;
    c.genus = (2 - c.euler - c.borders) / 2;
  }
  return t;
}

DualCycle vertex_cycle(const TriMesh& mesh, OpenMesh::VertexHandle v) {
  DualCycle cycle;
  const HH start = mesh.halfedge_handle(v);
  HH h = start;
  do {
    const HH in = mesh.prev_halfedge_handle(h);
    cycle.halfedges.push_back(in);
    h = mesh.opposite_halfedge_handle(in);
  } while (h != start);
  return cycle;
}

DualCycle border_ring(const TriMesh& mesh, const std::vector<HH>& loop) {
  // At each border vertex b, walk the faces around b counterclockwise from the face on the incoming
  // border edge to the face on the outgoing one; consecutive vertices share that face.
  DualCycle ring;
  for (HH in : loop) {
    HH h = mesh.opposite_halfedge_handle(in);
    for (HH crossing = mesh.prev_halfedge_handle(h); !mesh.is_boundary(mesh.opposite_halfedge_handle(crossing));
         crossing = mesh.prev_halfedge_handle(h)) {
      ring.halfedges.push_back(crossing);
      h = mesh.opposite_halfedge_handle(crossing);
    }
  }
  return ring;
}

HomologyBasis homology_basis(const TriMesh& mesh, const Topology& topology) {
  HomologyBasis basis;
  // Tree–cotree: a primal spanning forest that takes border edges first (so each border loop keeps
  // one edge out), a dual spanning forest of the remaining interior edges; each interior edge in
  // neither closes one generator.
  std::vector<char> in_tree(mesh.n_edges(), 0);
  UnionFind uf(mesh.n_vertices());
  for (int pass = 0; pass < 2; ++pass)
    for (auto e : mesh.edges()) {
      if (mesh.is_boundary(e) != (pass == 0)) continue;
      auto h = mesh.halfedge_handle(e, 0);
      if (uf.unite(mesh.from_vertex_handle(h).idx(), mesh.to_vertex_handle(h).idx())) in_tree[e.idx()] = 1;
    }
  const int nf = static_cast<int>(mesh.n_faces());
  std::vector<HH> parent(nf);  // halfedge from the face to its parent face
  std::vector<char> visited(nf, 0);
  std::vector<int> queue;
  for (const auto& comp : topology.components) {
    queue.assign(1, comp.first_face);
    visited[comp.first_face] = 1;
    for (size_t i = 0; i < queue.size(); ++i) {
      for (auto h : mesh.fh_range(mesh.face_handle(queue[i]))) {
        auto e = mesh.edge_handle(h);
        if (mesh.is_boundary(e) || in_tree[e.idx()]) continue;
        const int g = mesh.face_handle(mesh.opposite_halfedge_handle(h)).idx();
        if (visited[g]) continue;
        visited[g] = 1;
        in_tree[e.idx()] = 2;
        parent[g] = mesh.opposite_halfedge_handle(h);
        queue.push_back(g);
      }
    }
  }
  auto path_to_root = [&](int f) {
    std::vector<HH> path;
    while (parent[f].is_valid()) {
      path.push_back(parent[f]);
      f = mesh.face_handle(mesh.opposite_halfedge_handle(parent[f])).idx();
    }
    return path;
  };
  for (auto e : mesh.edges()) {
    if (mesh.is_boundary(e) || in_tree[e.idx()]) continue;
    const HH h = mesh.halfedge_handle(e, 0);
    auto up_g = path_to_root(mesh.face_handle(mesh.opposite_halfedge_handle(h)).idx());
    auto up_f = path_to_root(mesh.face_handle(h).idx());
    while (!up_g.empty() && !up_f.empty() && up_g.back() == up_f.back()) up_g.pop_back(), up_f.pop_back();
    DualCycle cycle;
    cycle.halfedges.push_back(h);
    cycle.halfedges.insert(cycle.halfedges.end(), up_g.begin(), up_g.end());
    for (auto it = up_f.rbegin(); it != up_f.rend(); ++it) cycle.halfedges.push_back(mesh.opposite_halfedge_handle(*it));
    basis.generators.push_back(std::move(cycle));
    basis.generator_component.push_back(topology.face_component[mesh.face_handle(h).idx()]);
  }
  std::vector<int> loops_seen(topology.components.size(), 0);
  for (size_t l = 0; l < topology.border_loops.size(); ++l) {
    const int c = topology.border_component[l];
    if (++loops_seen[c] == topology.components[c].borders) continue;  // the last one depends on the others
    basis.border_rings.push_back(border_ring(mesh, topology.border_loops[l]));
    basis.border_ring_component.push_back(c);
  }
  return basis;
}

}  // namespace qr
