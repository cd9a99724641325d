#include "field/coarsen.h"

#include "field/topology.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Bounded_normal_change_filter.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Constrained_placement.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Count_stop_predicate.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/LindstromTurk_cost.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/LindstromTurk_placement.h>
#include <CGAL/Surface_mesh_simplification/edge_collapse.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <optional>
#include <utility>
#include <vector>

namespace qr {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Surface = CGAL::Surface_mesh<Kernel::Point_3>;
namespace SMS = CGAL::Surface_mesh_simplification;

// Inputs with more than this many times the target faces get the cheap first pass down to it;
// the Lindstrom-Turk pass then does the rest.
constexpr double kFirstPassFactor = 3;

double area(const TriMesh& mesh) {
  double sum = 0;
  for (const auto f : mesh.faces()) sum += mesh.calc_face_area(f);
  return sum;
}

// (chi, borders) of every component, sorted: equal for two meshes of the same topology.
std::vector<std::pair<int, int>> component_signature(const TriMesh& mesh) {
  std::vector<std::pair<int, int>> signature;
  for (const Component& c : compute_topology(mesh).components) signature.emplace_back(c.euler, c.borders);
  std::sort(signature.begin(), signature.end());
  return signature;
}

// Whether moving vertex `v` to `p` keeps every face around it that does not also hold `other`
// (those vanish in the collapse) turned by at most 90 degrees and of positive area.
bool keeps_normals(const TriMesh& mesh, OpenMesh::VertexHandle v, OpenMesh::VertexHandle other, const Vec3& p) {
  for (const auto f : mesh.vf_range(v)) {
    Vec3 before[3], after[3];
    int i = 0;
    bool vanishes = false;
    for (const auto w : mesh.fv_range(f)) {
      vanishes = vanishes || w == other;
      before[i] = mesh.point(w);
      after[i++] = w == v ? p : mesh.point(w);
    }
    if (vanishes) continue;
    const Vec3 n0 = OpenMesh::cross(before[1] - before[0], before[2] - before[0]);
    const Vec3 n1 = OpenMesh::cross(after[1] - after[0], after[2] - after[0]);
    if (!(n1.sqrnorm() > 0) || OpenMesh::dot(n0, n1) <= 0) return false;
  }
  return true;
}

// Sorts (squared length, edge) pairs that come in ascending edge order as std::sort would, in
// linear time: a least-significant-digit radix sort on the bits of the length (those of a
// non-negative double order as the double does), stable, so equal lengths stay in edge order.
// std::sort of the 1.6M edges in each of the first pass's rounds took 0.6 of its 2.4 CPU s.
void sort_by_length(std::vector<std::pair<double, int>>& edges) {
  constexpr int kBits = 11, kBuckets = 1 << kBits;
  std::vector<std::pair<double, int>> other(edges.size());
  auto bits = [](double length) {
    std::uint64_t b;
    std::memcpy(&b, &length, sizeof b);
    return b;
  };
  for (int shift = 0; shift < 64; shift += kBits) {
    std::vector<std::size_t> start(kBuckets + 1, 0);
    for (const auto& e : edges) ++start[((bits(e.first) >> shift) & (kBuckets - 1)) + 1];
    if (std::find(start.begin(), start.end(), edges.size()) != start.end()) continue;  // one digit for all
    for (int b = 0; b < kBuckets; ++b) start[b + 1] += start[b];
    for (const auto& e : edges) other[start[(bits(e.first) >> shift) & (kBuckets - 1)]++] = e;
    edges.swap(other);
  }
}

// The cheap first pass for inputs many times finer than the target (a 1M-face scan at 10k quads:
// CGAL's queue-driven collapse costs about 28 us per collapse whatever the cost policy, 27 s there).
// Rounds of independent collapses on `mesh`: each round sorts the edges by length and collapses
// the shortest ones whose ends no collapse of the round has touched (so the lengths stay valid),
// to the midpoint, or onto the end that is `locked` (the vertices of kept edges never move nor
// vanish, as with Constrained_placement). A collapse must pass OpenMesh's link condition and keep
// the faces' normals within 90 degrees (the filter the Lindstrom-Turk pass uses). Stops at
// `target_faces` or when a round collapses nothing. `mesh` needs vertex, edge and face status.
void collapse_shortest(TriMesh& mesh, std::size_t target_faces) {
  std::size_t faces = mesh.n_faces();
  while (faces > target_faces) {
    std::vector<std::pair<double, int>> edges;
    edges.reserve(mesh.n_edges());
    for (const auto e : mesh.edges())
      if (!mesh.status(e).deleted() && !(mesh.status(e.v0()).locked() && mesh.status(e.v1()).locked()))
        edges.emplace_back(mesh.calc_edge_sqr_length(e), e.idx());
    sort_by_length(edges);
    std::vector<char> touched(mesh.n_vertices(), 0);
    std::size_t collapsed = 0;
    for (const auto& [length, index] : edges) {
      if (faces <= target_faces) break;
      const OpenMesh::EdgeHandle e(index);
      auto h = mesh.halfedge_handle(e, 0);
      if (mesh.status(mesh.from_vertex_handle(h)).locked()) h = mesh.opposite_halfedge_handle(h);
      const auto from = mesh.from_vertex_handle(h), to = mesh.to_vertex_handle(h);
      if (touched[from.idx()] || touched[to.idx()] || !mesh.is_collapse_ok(h)) continue;
      const Vec3 p = mesh.status(to).locked() ? mesh.point(to) : (mesh.point(from) + mesh.point(to)) / 2;
      if (!keeps_normals(mesh, from, to, p) || !keeps_normals(mesh, to, from, p)) continue;
      for (const auto v : {from, to}) {
        touched[v.idx()] = 1;
        for (const auto w : mesh.vv_range(v)) touched[w.idx()] = 1;
      }
      faces -= mesh.is_boundary(e) ? 1 : 2;
      mesh.collapse(h);
      mesh.set_point(to, p);
      ++collapsed;
    }
    if (collapsed == 0) break;
  }
  mesh.garbage_collection();
}

}  // namespace

CoarseningResult coarsen(const TriMesh& mesh, const CoarseningOptions& options) {
  const double h = options.quad_edge_length;
  if (!(h > 0) || !std::isfinite(h)) throw InputError("coarsening: the quad edge length must be positive");
  CoarseningResult result;
  result.faces_before = static_cast<int>(mesh.n_faces());
  const double quads = area(mesh) / (h * h);
  if (double(mesh.n_faces()) <= options.trigger_triangles_per_quad * quads) {
    result.skipped = "fine enough: " + std::to_string(std::lround(mesh.n_faces() / std::max(quads, 1e-300))) +
                     " triangles per quad";
    result.faces_after = result.faces_before;
    return result;
  }

  // Kept edges: borders and features. Constrained_placement leaves a kept edge's vertices where they
  // are, so the collapse of an edge touching one puts the merged vertex on it.
  const Features features = detect_features(mesh, 4, options.features);
  auto is_kept = [&](OpenMesh::EdgeHandle e) { return mesh.is_boundary(e) || features.is_feature[e.idx()]; };
  std::vector<char> kept_vertex(mesh.n_vertices(), 0);
  for (const auto e : mesh.edges()) {
    if (!is_kept(e)) continue;
    kept_vertex[e.v0().idx()] = kept_vertex[e.v1().idx()] = 1;
    ++result.kept_edges;
  }
  const double target_faces = options.target_triangles_per_quad * quads;

  // Far above the target, the cheap pass first (on a copy that remembers each vertex's input number).
  std::optional<TriMesh> first;
  OpenMesh::VPropHandleT<int> input_vertex;
  if (double(mesh.n_faces()) > kFirstPassFactor * target_faces) {
    first.emplace(mesh);
    first->request_vertex_status();
    first->request_edge_status();
    first->request_face_status();
    first->add_property(input_vertex);
    for (const auto v : first->vertices()) {
      first->property(input_vertex, v) = v.idx();
      first->status(v).set_locked(kept_vertex[v.idx()]);
    }
    collapse_shortest(*first, static_cast<std::size_t>(kFirstPassFactor * target_faces));
  }
  const TriMesh& source = first ? *first : mesh;
  auto input_index = [&](OpenMesh::VertexHandle v) { return first ? first->property(input_vertex, v) : v.idx(); };

  // The copy keeps OpenMesh's vertex and face order, so the collapse sequence depends on the input only.
  Surface surface;
  surface.reserve(source.n_vertices(), source.n_edges(), source.n_faces());
  std::vector<Surface::Vertex_index> vertex(source.n_vertices());
  for (const auto v : source.vertices()) {
    const Vec3& p = source.point(v);
    vertex[v.idx()] = surface.add_vertex(Kernel::Point_3(p[0], p[1], p[2]));
  }
  for (const auto f : source.faces()) {
    std::vector<Surface::Vertex_index> corners;
    for (const auto v : source.fv_range(f)) corners.push_back(vertex[v.idx()]);
    if (surface.add_face(corners) == Surface::null_face())
      throw InputError("coarsening: face " + std::to_string(f.idx()) + " cannot be added (non-manifold input)");
  }
  // The first pass neither moved nor removed the kept edges' vertices: a kept edge of `source` is an
  // edge between two such vertices that is a kept edge of the input.
  auto kept = surface.add_property_map<Surface::Edge_index, bool>("e:kept", false).first;
  for (const auto e : source.edges()) {
    const OpenMesh::VertexHandle a(input_index(e.v0())), b(input_index(e.v1()));
    if (!kept_vertex[a.idx()] || !kept_vertex[b.idx()]) continue;
    const auto h = mesh.find_halfedge(a, b);
    if (h.is_valid() && is_kept(mesh.edge_handle(h)))
      kept[surface.edge(surface.halfedge(vertex[e.v0().idx()], vertex[e.v1().idx()]))] = true;
  }
  first.reset();  // the Lindstrom-Turk pass's peak memory without it

  // A closed triangle mesh has 3/2 edges per face; the stop predicate counts edges.
  const SMS::Count_stop_predicate<Surface> stop(static_cast<std::size_t>(1.5 * target_faces));
  const SMS::Constrained_placement<SMS::LindstromTurk_placement<Surface>, decltype(kept)> placement(kept);
  const SMS::Bounded_normal_change_filter<> filter;
  SMS::edge_collapse(surface, stop,
                     CGAL::parameters::edge_is_constrained_map(kept)
                         .get_cost(SMS::LindstromTurk_cost<Surface>())
                         .get_placement(placement)
                         .filter(filter));

  // Built in place: OpenMesh meshes have no move constructor, so a std::move would copy it.
  TriMesh& coarse = result.mesh;
  std::vector<OpenMesh::VertexHandle> handle(surface.number_of_vertices() + surface.number_of_removed_vertices());
  for (const auto v : surface.vertices()) {
    const auto& p = surface.point(v);
    handle[v] = coarse.add_vertex(Vec3(p.x(), p.y(), p.z()));
  }
  for (const auto f : surface.faces()) {
    std::vector<OpenMesh::VertexHandle> corners;
    for (const auto v : CGAL::vertices_around_face(surface.halfedge(f), surface)) corners.push_back(handle[v]);
    if (!coarse.add_face(corners).is_valid())
      throw InputError("coarsening: the collapsed mesh is not manifold (face " + std::to_string(std::size_t(f)) + ")");
  }
  // Vertices left without faces (none are expected: collapses remove whole edges) would count as
  // components of their own in no topology; drop them so the mesh is what load_mesh would give.
  coarse.request_vertex_status();
  coarse.request_edge_status();
  coarse.request_face_status();
  for (const auto v : coarse.vertices())
    if (coarse.is_isolated(v)) coarse.delete_vertex(v);
  coarse.garbage_collection();
  coarse.release_vertex_status();
  coarse.release_edge_status();
  coarse.release_face_status();

  if (component_signature(coarse) != component_signature(mesh)) {
    result.skipped = "the collapsed mesh's topology (chi, borders, components) differs from the input's";
    result.faces_after = result.faces_before;
    coarse.clear();
    return result;
  }
  result.coarsened = true;
  result.faces_after = static_cast<int>(coarse.n_faces());
  return result;
}

}  // namespace qr
