#include "remesh/components.h"
#include "field/union_find.h"

#include <algorithm>
#include <array>

namespace qr {

namespace {
// Per element (vertex) a component number 0.. in order of the lowest element, -1 for elements in
// no group; `groups` lists the elements joined together (a face's corners).
template <class Groups>
int number_components(std::size_t elements, const Groups& groups, std::vector<int>& component) {
  UnionFind sets(elements);
  std::vector<bool> used(elements, false);
  for (const auto& group : groups) {
    for (const int x : group) used[x] = true;
    for (std::size_t i = 1; i < group.size(); ++i) sets.unite(group[i], group[0]);
  }
  component.assign(elements, -1);
  std::vector<int> number(elements, -1);
  int count = 0;
  for (std::size_t x = 0; x < elements; ++x) {
    if (!used[x]) continue;
    int& n = number[sets.find(int(x))];
    if (n < 0) n = count++;
    component[x] = n;
  }
  return count;
}
}  // namespace

SurfaceComponents surface_components(const TriMesh& surface) {
  std::vector<std::array<int, 3>> corners;
  corners.reserve(surface.n_faces());
  for (const auto f : surface.faces()) {
    auto v = surface.cfv_iter(f);
    corners.push_back({v->idx(), (++v)->idx(), (++v)->idx()});
  }
  std::vector<int> vertex_component;
  const int count = number_components(surface.n_vertices(), corners, vertex_component);
  SurfaceComponents parts;
  if (count < 2) return parts;
  parts.face_component.resize(surface.n_faces());
  parts.meshes.resize(count);
  std::vector<OpenMesh::VertexHandle> local(surface.n_vertices());
  for (const auto v : surface.vertices()) {
    const int c = vertex_component[v.idx()];
    if (c >= 0) local[v.idx()] = parts.meshes[c].add_vertex(surface.point(v));
  }
  for (std::size_t f = 0; f < corners.size(); ++f) {
    const int c = vertex_component[corners[f][0]];
    parts.face_component[f] = c;
    parts.meshes[c].add_face(local[corners[f][0]], local[corners[f][1]], local[corners[f][2]]);
  }
  for (const TriMesh& mesh : parts.meshes) parts.trees.emplace_back(mesh);
  return parts;
}

QuadComponents quad_components(const QuadMesh& quads) {
  QuadComponents components;
  components.count = number_components(quads.points.size(), quads.faces, components.vertex_component);
  return components;
}

std::vector<int> components_lying_on(const QuadMesh& quads, const QuadComponents& components,
                                     const SurfaceTree& whole, const SurfaceComponents& parts) {
  const int surface_count = int(parts.meshes.size());
  if (components.count != surface_count || surface_count < 2) return {};
  std::vector<std::vector<int>> votes(components.count, std::vector<int>(surface_count, 0));
  for (std::size_t v = 0; v < quads.points.size(); ++v) {
    const int c = components.vertex_component[v];
    if (c < 0) continue;
    int face = -1;
    whole.closest_point(quads.points[v], &face);
    if (face >= 0) ++votes[c][parts.face_component[face]];
  }
  std::vector<int> lying_on(components.count);
  std::vector<bool> taken(surface_count, false);
  for (int c = 0; c < components.count; ++c) {
    lying_on[c] = int(std::max_element(votes[c].begin(), votes[c].end()) - votes[c].begin());
    if (votes[c][lying_on[c]] == 0 || taken[lying_on[c]]) return {};
    taken[lying_on[c]] = true;
  }
  return lying_on;
}

std::vector<const SurfaceTree*> face_surfaces(const QuadMesh& quads, const SurfaceTree& whole,
                                              const SurfaceComponents& parts) {
  std::vector<const SurfaceTree*> trees(quads.faces.size(), &whole);
  if (parts.meshes.empty()) return trees;
  const QuadComponents components = quad_components(quads);
  const std::vector<int> lying_on = components_lying_on(quads, components, whole, parts);
  if (lying_on.empty()) return trees;
  for (std::size_t f = 0; f < quads.faces.size(); ++f)
    trees[f] = &parts.trees[lying_on[components.vertex_component[quads.faces[f][0]]]];
  return trees;
}

void for_each_component(QuadMesh& quads, const QuadComponents& components,
                        const std::function<void(QuadMesh& piece, const std::vector<int>& vertex, int c)>& step) {
  std::vector<std::vector<int>> vertices(components.count);
  std::vector<int> local(quads.points.size(), -1);
  for (std::size_t v = 0; v < quads.points.size(); ++v) {
    const int c = components.vertex_component[v];
    if (c < 0) continue;
    local[v] = int(vertices[c].size());
    vertices[c].push_back(int(v));
  }
  std::vector<std::vector<const std::vector<int>*>> faces(components.count);
  for (const auto& face : quads.faces) faces[components.vertex_component[face[0]]].push_back(&face);
  for (int c = 0; c < components.count; ++c) {
    QuadMesh piece;
    for (const int v : vertices[c]) piece.points.push_back(quads.points[v]);
    for (const std::vector<int>* face : faces[c]) {
      piece.faces.emplace_back();
      for (const int v : *face) piece.faces.back().push_back(local[v]);
    }
    step(piece, vertices[c], c);
    for (std::size_t i = 0; i < vertices[c].size(); ++i) quads.points[vertices[c][i]] = piece.points[i];
  }
}

}  // namespace qr
