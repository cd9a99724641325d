#include "field/coarsen.h"

#include "field/topology.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Bounded_normal_change_filter.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Constrained_placement.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Count_stop_predicate.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/LindstromTurk_cost.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/LindstromTurk_placement.h>
#include <CGAL/Surface_mesh_simplification/Edge_collapse_visitor_base.h>
#include <CGAL/Surface_mesh_simplification/edge_collapse.h>

#include <algorithm>
#include <array>
#include <barrier>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <exception>
#include <optional>
#include <thread>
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

// Inputs with at least this many faces (after the first pass) are coarsened in two halves on two
// threads (split_in_two); smaller ones in one piece, where threads gain less than they cost.
constexpr std::size_t kSplitFaces = 20000;
// The band the seam pass may change: vertices within this many rings of the seam.
constexpr int kBandRings = 3;

// Two halves of `mesh` for coarsening in parallel (0 or 1 per face): the faces below and above the
// median of their centroids along the bounding box's longest axis (ties by face number, so the cut
// depends on the mesh alone). Each half must be a manifold mesh of its own: where a vertex's faces
// of one half form two or more fans (the cut zigzags through its ring), all its faces go to half 0,
// until no vertex has that.
std::vector<char> split_in_two(const TriMesh& mesh) {
  Vec3 lo(1e300, 1e300, 1e300), hi(-1e300, -1e300, -1e300);
  for (const auto v : mesh.vertices()) lo.minimize(mesh.point(v)), hi.maximize(mesh.point(v));
  const Vec3 extent = hi - lo;
  const int axis = extent[0] >= extent[1] && extent[0] >= extent[2] ? 0 : extent[1] >= extent[2] ? 1 : 2;
  std::vector<std::pair<double, int>> order;
  order.reserve(mesh.n_faces());
  for (const auto f : mesh.faces()) order.emplace_back(mesh.calc_face_centroid(f)[axis], f.idx());
  const auto middle = order.begin() + static_cast<std::ptrdiff_t>(order.size() / 2);
  std::nth_element(order.begin(), middle, order.end());
  std::vector<char> side(mesh.n_faces(), 0);
  for (auto it = middle; it != order.end(); ++it) side[it->second] = 1;
  // Fans per half around v: runs of faces of that half in the cyclic order around v (a border gap
  // breaks a run, as a face of the other half does).
  auto fans = [&](OpenMesh::VertexHandle v, int s) {
    std::vector<int> ring;  // per outgoing halfedge: its face's half, or -1 at a border
    for (const auto h : mesh.voh_range(v)) ring.push_back(mesh.is_boundary(h) ? -1 : side[mesh.face_handle(h).idx()]);
    int runs = 0;
    for (std::size_t i = 0; i < ring.size(); ++i) runs += ring[i] == s && ring[(i + ring.size() - 1) % ring.size()] != s;
    return runs;
  };
  for (bool changed = true; changed;) {
    changed = false;
    for (const auto v : mesh.vertices())
      if (fans(v, 0) > 1 || fans(v, 1) > 1) {
        for (const auto f : mesh.vf_range(v)) side[f.idx()] = 0;
        changed = true;
      }
  }
  return side;
}

// The faces of `mesh` in half `s` of `side` as a CGAL surface, in OpenMesh's vertex and face order
// (so the collapse sequence depends on the input only; isolated vertices go to half 0), with
// "v:source" (each vertex's number in `mesh`), "e:kept" (kept_between(a, b) of its ends) and
// "e:held" (kept, or on the cut between the halves: edges the collapses leave alone).
template <class KeptBetween>
Surface surface_of(const TriMesh& mesh, const std::vector<char>& side, int s, const KeptBetween& kept_between) {
  Surface surface;
  std::vector<Surface::Vertex_index> vertex(mesh.n_vertices());
  auto source = surface.add_property_map<Surface::Vertex_index, int>("v:source", -1).first;
  for (const auto v : mesh.vertices()) {
    bool in = mesh.is_isolated(v) && s == 0;
    for (const auto f : mesh.vf_range(v)) in = in || side[f.idx()] == s;
    if (!in) continue;
    const Vec3& p = mesh.point(v);
    vertex[v.idx()] = surface.add_vertex(Kernel::Point_3(p[0], p[1], p[2]));
    source[vertex[v.idx()]] = v.idx();
  }
  for (const auto f : mesh.faces()) {
    if (side[f.idx()] != s) continue;
    std::vector<Surface::Vertex_index> corners;
    for (const auto v : mesh.fv_range(f)) corners.push_back(vertex[v.idx()]);
    if (surface.add_face(corners) == Surface::null_face())
      throw InputError("coarsening: face " + std::to_string(f.idx()) + " cannot be added (non-manifold input)");
  }
  auto kept = surface.add_property_map<Surface::Edge_index, bool>("e:kept", false).first;
  auto held = surface.add_property_map<Surface::Edge_index, bool>("e:held", false).first;
  for (const auto e : surface.edges()) {
    kept[e] = kept_between(source[surface.vertex(e, 0)], source[surface.vertex(e, 1)]);
    held[e] = kept[e] || (surface.is_border(e) && !mesh.is_boundary(mesh.edge_handle(mesh.find_halfedge(
                                                       OpenMesh::VertexHandle(source[surface.vertex(e, 0)]),
                                                       OpenMesh::VertexHandle(source[surface.vertex(e, 1)])))));
  }
  return surface;
}

// Keeps "v:source" with the vertex that stays where it is. A collapse next to a held edge puts the
// merged vertex at the held end (Constrained_placement), but CGAL may keep the other end's index:
// the held end's number moves to it, so the cut's vertices are found by number when the halves join.
class KeepHeldSource : public SMS::Edge_collapse_visitor_base<Surface> {
 public:
  explicit KeepHeldSource(Surface& surface)
      : surface_(&surface),
        source_(surface.property_map<Surface::Vertex_index, int>("v:source").first),
        held_(surface.property_map<Surface::Edge_index, bool>("e:held").first) {}
  void OnCollapsing(const SMS::Edge_profile<Surface>& profile, const boost::optional<Kernel::Point_3>&) {
    pending_ = is_held(profile.v0()) ? source_[profile.v0()] : is_held(profile.v1()) ? source_[profile.v1()] : -1;
  }
  void OnCollapsed(const SMS::Edge_profile<Surface>&, Surface::Vertex_index v) {
    if (pending_ >= 0) source_[v] = pending_;
  }

 private:
  bool is_held(Surface::Vertex_index v) const {
    for (const auto h : CGAL::halfedges_around_target(v, *surface_))
      if (held_[surface_->edge(h)]) return true;
    return false;
  }
  Surface* surface_;
  Surface::Property_map<Surface::Vertex_index, int> source_;
  Surface::Property_map<Surface::Edge_index, bool> held_;
  int pending_ = -1;
};

// Lindstrom-Turk collapses on `surface` until it has fewer than `edges` edges (or none is left
// that may go): the edges of its "e:held" map stay, and so do their vertices (Constrained_placement,
// KeepHeldSource); a collapse that turns a face normal by more than 90 degrees is refused.
void collapse_lindstrom_turk(Surface& surface, std::size_t edges) {
  const auto held = surface.property_map<Surface::Edge_index, bool>("e:held").first;
  const SMS::Count_stop_predicate<Surface> stop(edges);
  const SMS::Constrained_placement<SMS::LindstromTurk_placement<Surface>, decltype(held)> placement(held);
  const SMS::Bounded_normal_change_filter<> filter;
  SMS::edge_collapse(surface, stop,
                     CGAL::parameters::edge_is_constrained_map(held)
                         .get_cost(SMS::LindstromTurk_cost<Surface>())
                         .get_placement(placement)
                         .filter(filter)
                         .visitor(KeepHeldSource(surface)));
}

// The two coarsened halves as one surface (half 0's vertices and faces first, then half 1's; the
// cut's vertices, which neither half moved, once), with "e:kept" as the halves had it and "e:held"
// everywhere but the band of `rings` rings around the cut, so that a pass on it coarsens only the
// cut's strip, still at the input's resolution.
Surface merged(const std::array<Surface, 2>& half, int rings) {
  Surface out;
  auto source = out.add_property_map<Surface::Vertex_index, int>("v:source", -1).first;
  auto kept = out.add_property_map<Surface::Edge_index, bool>("e:kept", false).first;
  auto held = out.add_property_map<Surface::Edge_index, bool>("e:held", true).first;
  int sources = 0;
  for (const Surface& h : half)
    for (const auto v : h.vertices()) sources = std::max(sources, h.property_map<Surface::Vertex_index, int>("v:source").first[v] + 1);
  std::vector<Surface::Vertex_index> by_source(sources);  // default: null
  std::vector<Surface::Vertex_index> frontier;
  for (const Surface& h : half) {
    const auto h_source = h.property_map<Surface::Vertex_index, int>("v:source").first;
    std::vector<Surface::Vertex_index> vertex(h.number_of_vertices() + h.number_of_removed_vertices());
    for (const auto v : h.vertices()) {
      Surface::Vertex_index& w = by_source[h_source[v]];
      if (w != Surface::null_vertex()) {
        frontier.push_back(w);  // on the cut: already added by half 0
      } else {
        w = out.add_vertex(h.point(v));
        source[w] = h_source[v];
      }
      vertex[v] = w;
    }
    for (const auto f : h.faces()) {
      std::vector<Surface::Vertex_index> corners;
      for (const auto v : CGAL::vertices_around_face(h.halfedge(f), h)) corners.push_back(vertex[v]);
      if (out.add_face(corners) == Surface::null_face())
        throw InputError("coarsening: the halves do not join (face " + std::to_string(std::size_t(f)) + ")");
    }
    const auto h_kept = h.property_map<Surface::Edge_index, bool>("e:kept").first;
    for (const auto e : h.edges())
      if (h_kept[e]) kept[out.edge(out.halfedge(vertex[h.vertex(e, 0)], vertex[h.vertex(e, 1)]))] = true;
  }
  std::vector<char> band(out.number_of_vertices(), 0);
  for (const auto v : frontier) band[v] = 1;
  for (int r = 0; r < rings; ++r) {
    std::vector<Surface::Vertex_index> next;
    for (const auto v : frontier)
      for (const auto w : CGAL::vertices_around_target(out.halfedge(v), out))
        if (!band[w]) band[w] = 1, next.push_back(w);
    frontier = std::move(next);
  }
  for (const auto e : out.edges()) held[e] = kept[e] || !band[out.vertex(e, 0)] || !band[out.vertex(e, 1)];
  return out;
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

  const double target_faces = options.target_triangles_per_quad * quads;
  // Far above the target, the cheap pass first, on a copy that remembers each vertex's input
  // number. Neither the copy nor the input's topology (checked at the end) needs the features:
  // both are made on a second thread while they are detected (all three only read `mesh`; 1.07M
  // faces: 0.85 s for the features, 0.3 s for the copy, 0.1 s for the topology).
  std::optional<TriMesh> first;
  OpenMesh::VPropHandleT<int> input_vertex;
  std::vector<std::pair<int, int>> input_signature;
  Features features;
  {
    const std::jthread helper([&] {
      if (double(mesh.n_faces()) > kFirstPassFactor * target_faces) {
        first.emplace(mesh);
        first->request_vertex_status();
        first->request_edge_status();
        first->request_face_status();
        first->add_property(input_vertex);
        for (const auto v : first->vertices()) first->property(input_vertex, v) = v.idx();
      }
      input_signature = component_signature(mesh);
    });
    // Kept edges: borders and features. Constrained_placement leaves a kept edge's vertices where
    // they are, so the collapse of an edge touching one puts the merged vertex on it.
    features = detect_features(mesh, 4, options.features);
  }
  auto is_kept = [&](OpenMesh::EdgeHandle e) { return mesh.is_boundary(e) || features.is_feature[e.idx()]; };
  std::vector<char> kept_vertex(mesh.n_vertices(), 0);
  for (const auto e : mesh.edges()) {
    if (!is_kept(e)) continue;
    kept_vertex[e.v0().idx()] = kept_vertex[e.v1().idx()] = 1;
    ++result.kept_edges;
  }
  if (first) {
    for (const auto v : first->vertices()) first->status(v).set_locked(kept_vertex[v.idx()]);
    collapse_shortest(*first, static_cast<std::size_t>(kFirstPassFactor * target_faces));
  }
  const TriMesh& source = first ? *first : mesh;
  auto input_index = [&](OpenMesh::VertexHandle v) { return first ? first->property(input_vertex, v) : v.idx(); };

  // Whether an edge of `source` between its vertices a and b is a kept edge: the first pass neither
  // moved nor removed the kept edges' vertices, so a kept edge of `source` is an edge between two
  // such vertices that is a kept edge of the input.
  auto kept_between = [&](int a, int b) {
    const OpenMesh::VertexHandle ia(input_index(OpenMesh::VertexHandle(a))), ib(input_index(OpenMesh::VertexHandle(b)));
    if (!kept_vertex[ia.idx()] || !kept_vertex[ib.idx()]) return false;
    const auto h = mesh.find_halfedge(ia, ib);
    return h.is_valid() && is_kept(mesh.edge_handle(h));
  };
  constexpr double edges_per_face = 1.5;  // of a closed triangle mesh: the stop counts edges
  Surface surface;
  if (source.n_faces() < kSplitFaces) {
    const std::vector<char> all(source.n_faces(), 0);
    surface = surface_of(source, all, 0, kept_between);
    first.reset();  // the Lindstrom-Turk pass's peak memory without it
    collapse_lindstrom_turk(surface, static_cast<std::size_t>(edges_per_face * target_faces));
  } else {
    // Two halves on two threads, their seam held, then the band along the seam (see split_in_two).
    const std::vector<char> side = split_in_two(source);
    std::array<Surface, 2> half;
    std::array<double, 2> share{0, 0};  // of the target, by faces
    for (char s : side) share[s] += target_faces / double(side.size());
    std::size_t seam = 0;
    for (const auto e : source.edges())
      seam += !source.is_boundary(e) && side[source.face_handle(source.halfedge_handle(e, 0)).idx()] !=
                                            side[source.face_handle(source.halfedge_handle(e, 1)).idx()];
    // Each thread builds its half (surface_of only reads `source`), then both wait for the other,
    // and the first pass's mesh is freed before the collapses (their peak memory without it). A
    // half that cannot be built is reported after both threads are done, half 0's first.
    std::array<std::exception_ptr, 2> error;
    std::barrier built(2, [&]() noexcept { first.reset(); });
    // Each half stops at its share of the target plus the seam's edges (held at the input's
    // resolution), which the band pass then removes.
    auto run = [&](int s) {
      try {
        half[s] = surface_of(source, side, s, kept_between);
      } catch (...) {
        error[s] = std::current_exception();
      }
      built.arrive_and_wait();
      if (!error[0] && !error[1])
        collapse_lindstrom_turk(half[s], static_cast<std::size_t>(edges_per_face * share[s]) + seam);
    };
    {
      std::jthread other(run, 1);
      run(0);
    }
    for (const std::exception_ptr& e : error)
      if (e) std::rethrow_exception(e);
    surface = merged(half, kBandRings);
    collapse_lindstrom_turk(surface, static_cast<std::size_t>(edges_per_face * target_faces));
  }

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

  if (component_signature(coarse) != input_signature) {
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
