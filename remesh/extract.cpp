#include "remesh/extract.h"
#include "remesh/quadrangulate.h"
#include "field/topology.h"
#include "field/union_find.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <deque>
#include <exception>
#include <functional>
#include <iomanip>
#include <limits>
#include <numeric>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace qr {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using HH = OpenMesh::HalfedgeHandle;
using FH = OpenMesh::FaceHandle;
using VH = OpenMesh::VertexHandle;

struct P2 {
  double u = 0, v = 0;
  bool operator==(const P2&) const = default;
};
P2 operator+(P2 a, P2 b) { return {a.u + b.u, a.v + b.v}; }
P2 operator-(P2 a) { return {-a.u, -a.v}; }

// Unit steps of the four iso-line directions, counterclockwise: +u, +v, -u, -v.
P2 step(int d) {
  static const P2 e[4] = {{1, 0}, {0, 1}, {-1, 0}, {0, -1}};
  return e[d & 3];
}
P2 rotate(P2 p, int r) {
  for (int i = 0; i < (r & 3); ++i) p = {-p.v, p.u};
  return p;
}

// A grid symmetry x -> R^r x + t. With coordinates on a dyadic lattice it is applied exactly.
struct GridMap {
  int r = 0;
  P2 t;
  bool identity() const { return (r & 3) == 0 && t.u == 0 && t.v == 0; }
};
P2 apply(const GridMap& m, P2 p) { return rotate(p, m.r) + m.t; }
int apply_dir(const GridMap& m, int d) { return (d + m.r) & 3; }
GridMap after(const GridMap& b, const GridMap& a) { return {(a.r + b.r) & 3, rotate(a.t, b.r) + b.t}; }
GridMap inverse(const GridMap& a) {
  const int r = (4 - (a.r & 3)) & 3;
  return {r, -rotate(a.t, r)};
}
GridMap power(const GridMap& m, int k) {
  GridMap p;
  for (int i = 0; i < std::abs(k); ++i) p = after(k > 0 ? m : inverse(m), p);
  return p;
}

// Coordinates live on the lattice 2^-30 Z with |x| < 2^21, so adding integers is exact.
constexpr double kLattice = 1073741824.0;  // 2^30
constexpr double kMaxCoordinate = 2097152.0;  // 2^21
constexpr int kMaxRounds = 16;
constexpr int kMaxGrowth = 32;  // rounds of growing singular regions into disks
constexpr double kSnap = 0.3;  // grid units: a border cut nearer its grid point is merged into it

std::uint64_t mix(std::uint64_t x) {  // splitmix64
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// x rounded to the lattice of 1 / kLattice that every (u, v) is snapped to before its offset.
double on_lattice(double x) { return std::round(x * kLattice) / kLattice; }
bool is_integer(double x) { return x == std::floor(x); }

// Offset of a few lattice steps of 2^-24 (about 1e-7 grid units), never zero, never integer:
// pseudo-random, plus `push` (in the same units) to move border vertices off the surface, so that
// grid points and iso-lines lying on the border end up inside.
double offset_coordinate(double x, double push, std::uint64_t key) {
  const std::uint64_t h = mix(key);
  const double k = double(1 + (h >> 1) % 15) * ((h & 1) ? 1.0 : -1.0) + std::round(push);
  double y = on_lattice(x) + k / 16777216.0;
  if (is_integer(y)) y += 1 / kLattice;
  return y;
}

int sign(double x) { return (x > 0) - (x < 0); }
int orient(P2 a, P2 b, P2 c) {
  switch (CGAL::orientation(K::Point_2(a.u, a.v), K::Point_2(b.u, b.v), K::Point_2(c.u, c.v))) {
    case CGAL::LEFT_TURN: return 1;
    case CGAL::RIGHT_TURN: return -1;
    default: return 0;
  }
}

// Side of x relative to the line through p in direction d: cross(step(d), x - p), exact because
// the line is axis-aligned.
int side(P2 p, int d, P2 x) {
  switch (d & 3) {
    case 0: return sign(x.v - p.v);
    case 1: return sign(p.u - x.u);
    case 2: return sign(p.v - x.v);
    default: return sign(x.u - p.u);
  }
}

struct Cut {
  HH bh;              // boundary halfedge of the non-singular region the iso-line leaves through
  double t = 0;       // position along bh
  Vec3 position;
  double distance = 0;  // in grid units, from the grid point to the crossing
  int grid_vertex = -1, dir = 0;  // the traced iso-line: from grid_vertex in direction dir...
  P2 point;                       // ...which is `point` in the chart of `face`
  int chart_dir = 0;
  FH face;
  int vertex = -1;  // the output vertex made for it
};

struct TraceEnd {
  enum Kind { grid, crossing, fail } kind = fail;
  int vertex = -1, dir = 0;  // grid: the target and the direction back at the target
  int cut = -1;
};

enum class VertexType { grid, border_cut, hole_cut, center, input };

// Which singular regions keep the input's own faces instead of being closed by joins or polygons
// (the last fallbacks: a region of any topology, a handle or a whole component, keeps it).
enum class KeepInput { none, non_disks, all };

struct HalfEdge {
  int from = -1, to = -1, twin = -1;
  bool exterior = false;  // walks a border with the outside on its left
};

// Sum of the (u, v) corner angles at a vertex over its faces, in degrees (signed: folded faces
// count negatively). The transitions fix it modulo 360 only; a cone of index k/4 should have
// (4 - k) x 90, a border vertex the map runs straight through 180.
double cone_angle(const TriMesh& mesh, const Parameterization& param, VH c) {
  double angle = 0;
  for (auto h : mesh.vih_range(c)) {
    if (mesh.is_boundary(h)) continue;
    const HH h1 = mesh.next_halfedge_handle(h), h2 = mesh.next_halfedge_handle(h1);
    const UV a = param.halfedge_uv[h.idx()], b = param.halfedge_uv[h1.idx()], d = param.halfedge_uv[h2.idx()];
    const double x1 = b.u - a.u, y1 = b.v - a.v, x2 = d.u - a.u, y2 = d.v - a.v;
    angle += std::atan2(x1 * y2 - y1 * x2, x1 * x2 + y1 * y2);
  }
  return angle * 180 / M_PI;
}

// How the extraction treats the input border; extract_on's retries switch these on.
struct BorderMode {
  // A border chain vertex at which a grid point lies is that grid point, and an iso-line that runs
  // along the input border (a border edge lying on it) ends where it meets it.
  bool on_grid = false;
  // Border corners the map runs straight through (border_corner) are kept as chain vertices too.
  bool keep_straight_corners = false;
};

class Extractor {
 public:
  // `polygon_regions`: ids of the singular regions to close by one polygon through their cuts;
  // `keep`: the regions that keep the input's faces instead (then not grown around handles);
  // `border`: see BorderMode.
  // `forced`: input faces made singular whose regions keep the input's faces whatever their shape
  // (with KeepInput::non_disks; empty for none).
  Extractor(const TriMesh& mesh, const Parameterization& param, const ExtractOptions& options,
            const std::vector<bool>& polygon_regions, KeepInput keep = KeepInput::none,
            BorderMode border = {}, const std::vector<bool>& forced = {})
      : mesh_(mesh), param_(param), options_(options), polygon_regions_(polygon_regions), keep_(keep),
        border_(border), forced_(forced) {
    if (param.halfedge_uv.size() != mesh.n_halfedges() || param.transition.size() != mesh.n_edges() ||
        param.singular.size() != mesh.n_faces())
      throw std::invalid_argument("extract_quads: parameterization sizes do not match the mesh");
    face_corner_.resize(mesh.n_faces());
    face_across_.resize(mesh.n_faces());
    vertex_faces_.assign(mesh.n_vertices(), 0);
    for (auto f : mesh.faces()) {
      int k = 0;
      for (auto h : mesh.fh_range(f)) {
        const FH o = mesh.face_handle(mesh.opposite_halfedge_handle(h));
        face_corner_[f.idx()][k] = mesh.to_vertex_handle(h).idx();
        face_across_[f.idx()][k++] = o.is_valid() ? o.idx() : -1;
        ++vertex_faces_[mesh.to_vertex_handle(h).idx()];
      }
    }
    border_loops_ = input_border_loops();
  }

  QuadMesh run(ExtractStats& stats) {
    valid_.assign(mesh_.n_faces(), true);
    for (size_t f = 0; f < mesh_.n_faces(); ++f) valid_[f] = !param_.singular[f] && !is_forced(int(f));
    const int given_singular = int(std::count(valid_.begin(), valid_.end(), false));
    // The input's components, for keep_gridless_components (only when regions keep the input's faces).
    const Topology topology = keep_ == KeepInput::none ? Topology{} : compute_topology(mesh_);
    int round = 0;
    for (;; ++round) {
      if (round == kMaxRounds) throw std::runtime_error("extract_quads: degenerate predicates persist");
      bool points = false;
      do {
        for (int growth = 0;; ++growth) {
          while (sanitize(round)) {
          }
          if (growth == kMaxGrowth || !grow_regions(stats)) break;
        }
        points = find_grid_points();
      } while (points && keep_gridless_components(topology, stats));
      if (points) break;
    }
    stats.perturbation_rounds = round + 1;
    stats.singular_faces = int(std::count(valid_.begin(), valid_.end(), false));
    stats.added_singular_faces = stats.singular_faces - given_singular;
    stats.grid_vertices = int(position_.size());
    border_on_grid_candidates += border_edges_on_iso_lines();
    trace_all(stats);
    close_boundaries(stats);
    return assemble(stats);
  }

 private:
  const TriMesh& mesh_;
  const Parameterization& param_;
  const ExtractOptions& options_;
  const std::vector<bool>& polygon_regions_;
  const KeepInput keep_;
  const BorderMode border_;
  const std::vector<bool> forced_;  // a copy: the default argument is a temporary
  std::vector<bool> valid_;
  // The mesh as arrays for the passes of every growth round (grow_regions): per face its corners
  // and the faces across its sides (-1 on the border), per vertex its number of faces.
  std::vector<std::array<int, 3>> face_corner_, face_across_;
  std::vector<int> vertex_faces_;
  std::vector<std::vector<HH>> border_loops_;  // input_border_loops(), made once
  std::vector<bool> stale_;  // per vertex: a face of it made singular since sanitize placed it
  int placed_round_ = -1;    // the round of the positions in uv_, lattice_ (sanitize)
  std::vector<HH> fan_;      // place_vertex's buffers, reused from vertex to vertex
  std::vector<int> starts_;

  bool is_forced(int f) const { return !forced_.empty() && forced_[f]; }
  std::vector<P2> uv_;  // per halfedge of a valid face: lattice coordinates of its to-vertex
  // Per halfedge of a valid face: its to-vertex's lattice coordinates before the offset, in the
  // same chart (an integer point there is one in every chart of its fan: the transitions map the
  // grid to itself).
  std::vector<P2> lattice_;
  std::vector<std::vector<std::pair<P2, int>>> face_points_;  // integer points inside each face

  std::vector<Vec3> position_;
  std::vector<VertexType> type_;
  std::vector<HalfEdge> halfedges_;
  std::vector<std::vector<std::pair<int, int>>> slots_;  // per vertex: (ccw key, outgoing halfedge)
  std::vector<Cut> cuts_;

  bool valid(FH f) const { return f.is_valid() && valid_[f.idx()]; }

  GridMap transition(HH h) const {  // from face(h)'s chart to face(opposite(h))'s
    const auto e = mesh_.edge_handle(h);
    const Transition& tr = param_.transition[e.idx()];
    const GridMap m{tr.r & 3, {double(tr.t[0]), double(tr.t[1])}};
    return h == mesh_.halfedge_handle(e, 0) ? m : inverse(m);
  }

  std::vector<HH> outgoing_ccw(VH v) const {
    std::vector<HH> out;
    outgoing_ccw(v, out);
    return out;
  }

  // The same into `out`, a buffer the caller reuses: sanitize asks for every vertex's fan, and
  // malloc/free were 38 % of the perf samples in cheese_genus133's keep-input extractions.
  void outgoing_ccw(VH v, std::vector<HH>& out) const {
    out.clear();
    const HH start = mesh_.halfedge_handle(v);
    HH o = start;
    do {
      out.push_back(o);
      o = mesh_.ccw_rotated_halfedge_handle(o);
    } while (o != start && out.size() <= mesh_.n_halfedges());
  }

  // Outward direction (64 offset units long) at a border vertex in the chart of the first face of
  // its fan starting at out[s]: from the centroid of its neighbours to the vertex.
  P2 outward(const std::vector<HH>& out, int s) const {
    const int n = int(out.size());
    GridMap to_first;  // from the current face's chart to the first one's
    P2 sum{0, 0};
    int count = 0;
    for (int k = s; k < s + n && valid(mesh_.face_handle(out[k % n])); ++k) {
      const HH o = out[k % n], in = mesh_.prev_halfedge_handle(o);
      const UV& self = param_.halfedge_uv[in.idx()];
      for (const HH h : {o, mesh_.next_halfedge_handle(o)}) {
        const UV& w = param_.halfedge_uv[h.idx()];
        const P2 d = rotate(P2{self.u - w.u, self.v - w.v}, to_first.r);
        sum = sum + d;
        ++count;
      }
      to_first = after(to_first, inverse(transition(in)));
    }
    const double len = std::hypot(sum.u, sum.v);
    if (len == 0 || !std::isfinite(len)) return {};
    return {64 * sum.u / len, 64 * sum.v / len};
  }

  void invalidate(FH f, bool& changed) {
    if (valid(f)) {
      make_singular(f);
      changed = true;
    }
  }

  // Marks face f singular; its corners are placed again by the next sanitize.
  void make_singular(FH f) {
    valid_[f.idx()] = false;
    for (auto v : mesh_.fv_range(f)) stale_[v.idx()] = true;
  }

  // Gives every vertex one lattice position per fan of non-singular faces around it and carries it
  // to the other faces of the fan with the exact transitions. A closed fan whose transitions do
  // not compose to the identity, a folded face and a face too large to scan become singular.
  // A vertex's positions depend on the round and on which of its own faces are singular only, so
  // only the vertices with a face made singular since their last placing (all in a new round) are
  // placed again, in vertex order as a full pass would, and only the faces with a corner placed
  // again are checked for folds: the result is that of placing every vertex on every pass, at a
  // fraction of the cost (a call after a few faces grew touches a few vertices; boot at 5000
  // quads: 1353 calls, 15.6 -> 2.5 s).
  bool sanitize(int round) {
    if (round != placed_round_) {
      placed_round_ = round;
      uv_.assign(mesh_.n_halfedges(), P2{});
      lattice_.assign(mesh_.n_halfedges(), P2{});
      stale_.assign(mesh_.n_vertices(), true);
    }
    bool changed = false;
    std::vector<bool> moved(mesh_.n_faces(), false);  // faces with a corner placed again
    for (auto v : mesh_.vertices()) {
      if (!stale_[v.idx()]) continue;
      stale_[v.idx()] = false;
      place_vertex(v, round, changed);
      for (auto f : mesh_.vf_range(v)) moved[f.idx()] = true;
    }
    for (auto f : mesh_.faces()) {
      if (!moved[f.idx()] || !valid(f)) continue;
      const auto c = corners(f);
      if (orient(c[0], c[1], c[2]) <= 0) invalidate(f, changed);
    }
    return changed;
  }

  // The lattice positions of vertex v in the faces of its fans (see sanitize); its other incoming
  // halfedges get none (0, 0).
  void place_vertex(VH v, int round, bool& changed) {
    std::vector<HH>& out = fan_;
    outgoing_ccw(v, out);
    const int n = int(out.size());
    for (const HH o : out) {
      const HH in = mesh_.prev_halfedge_handle(o);
      uv_[in.idx()] = lattice_[in.idx()] = P2{};
    }
    auto ok = [&](int k) { return valid(mesh_.face_handle(out[((k % n) + n) % n])); };
    std::vector<int>& starts = starts_;
    starts.clear();
    for (int k = 0; k < n; ++k)
      if (ok(k) && !ok(k - 1)) starts.push_back(k);
    const bool closed = starts.empty();
    if (closed) {
      if (!ok(0)) return;
      int best = 0;
      for (int k = 1; k < n; ++k)
        if (mesh_.face_handle(out[k]).idx() < mesh_.face_handle(out[best]).idx()) best = k;
      starts.push_back(best);
    }
    for (int s : starts) {
      const HH first = mesh_.prev_halfedge_handle(out[s]);
      const UV& x = param_.halfedge_uv[first.idx()];
      if (!(std::abs(x.u) < kMaxCoordinate && std::abs(x.v) < kMaxCoordinate)) {
        for (int k = 0; k < n; ++k)
          if (ok(k)) invalidate(mesh_.face_handle(out[k]), changed);
        return;
      }
      const std::uint64_t key = (std::uint64_t(round) << 48) ^ (std::uint64_t(v.idx()) << 8) ^
                                std::uint64_t(mesh_.face_handle(out[s]).idx()) * 0x100000001ULL;
      const P2 push = mesh_.is_boundary(v) ? outward(out, s) : P2{};
      const P2 base{offset_coordinate(x.u, push.u, 2 * key), offset_coordinate(x.v, push.v, 2 * key + 1)};
      const P2 lattice{on_lattice(x.u), on_lattice(x.v)};
      GridMap m;
      int k = s;
      do {
        const HH in = mesh_.prev_halfedge_handle(out[k % n]);
        uv_[in.idx()] = apply(m, base);
        lattice_[in.idx()] = apply(m, lattice);
        m = after(transition(in), m);
        ++k;
      } while (ok(k) && k % n != s);
      if (closed && !m.identity())
        for (int j = 0; j < n; ++j) invalidate(mesh_.face_handle(out[j]), changed);
    }
  }

  // Whether the two ends of border halfedge bh, before the offset, lie on one iso-line (the same
  // integer u or v in the chart of the face across it).
  bool on_iso_line(HH bh) const {
    const HH in_face = mesh_.opposite_halfedge_handle(bh);
    const P2 x = lattice_[mesh_.prev_halfedge_handle(in_face).idx()], y = lattice_[in_face.idx()];
    return (x.u == y.u && is_integer(x.u)) || (x.v == y.v && is_integer(x.v));
  }

  // Input border edges of non-singular faces lying on an iso-line (on_iso_line).
  int border_edges_on_iso_lines() const {
    int count = 0;
    for (auto bh : mesh_.halfedges())
      if (mesh_.is_boundary(bh) && valid(mesh_.face_handle(mesh_.opposite_halfedge_handle(bh))))
        count += on_iso_line(bh);
    return count;
  }

  // Singular faces sharing a vertex form one region (so the non-singular faces around any vertex
  // form one fan). Region ids follow the smallest face index: deterministic.
  std::vector<int> region_of_faces(int* count) const {
    // Union-find over the vertices of singular faces (two such faces sharing a vertex are joined
    // through it), then ids in the order of each region's smallest face.
    UnionFind sets(mesh_.n_vertices());
    for (auto f : mesh_.faces()) {
      if (valid(f)) continue;
      const auto& c = face_corner_[f.idx()];
      for (int k = 1; k < 3; ++k) sets.unite(c[k], c[0]);
    }
    std::vector<int> of_face(mesh_.n_faces(), -1), id_of_root(mesh_.n_vertices(), -1);
    int id = 0;
    for (auto f : mesh_.faces()) {
      if (valid(f)) continue;
      int& r = id_of_root[sets.find(face_corner_[f.idx()][0])];
      if (r < 0) r = id++;
      of_face[f.idx()] = r;
    }
    *count = id;
    return of_face;
  }

  // Per region: the input's border loops it surrounds (every face around their vertices is the
  // region's; then they are all one region's, regions being vertex-connected).
  std::vector<int> surrounded_holes(const std::vector<int>& of_face, int count) const {
    std::vector<int> holes(count, 0);
    for (const auto& loop : border_loops_) {
      bool inside = true;
      for (HH bh : loop)
        for (auto f : mesh_.vf_range(mesh_.to_vertex_handle(bh))) inside = inside && !valid(f);
      if (inside) ++holes[of_face[mesh_.face_handle(mesh_.opposite_halfedge_handle(loop[0])).idx()]];
    }
    return holes;
  }

  // Per region, V - E + F plus the input border loops it surrounds (1 for a disk, the holes it
  // surrounds being kept as holes of the polygon closing it).
  // Adds to euler[r] the faces of region r (of_face) minus the edges it touches.
  void add_faces_minus_edges(const std::vector<int>& of_face, std::vector<int>& euler) const {
    for (auto f : mesh_.faces())
      if (of_face[f.idx()] >= 0) ++euler[of_face[f.idx()]];
    for (auto e : mesh_.edges()) {
      const FH a = mesh_.face_handle(mesh_.halfedge_handle(e, 0)), b = mesh_.face_handle(mesh_.halfedge_handle(e, 1));
      const int r = a.is_valid() && of_face[a.idx()] >= 0 ? of_face[a.idx()] : b.is_valid() ? of_face[b.idx()] : -1;
      if (r >= 0) --euler[r];
    }
  }

  std::vector<int> region_euler(const std::vector<int>& of_face, int count) const {
    std::vector<int> euler = surrounded_holes(of_face, count);
    add_faces_minus_edges(of_face, euler);
    // Each vertex of a region once (the singular faces around a vertex are one region's).
    std::vector<int> region_at(mesh_.n_vertices(), -1);
    for (auto f : mesh_.faces())
      if (!valid(f))
        for (int c : face_corner_[f.idx()]) region_at[c] = of_face[f.idx()];
    for (int r : region_at)
      if (r >= 0) ++euler[r];
    return euler;
  }

  // Makes singular every face around the vertices of a region that is not a topological disk
  // (Euler characteristic V - E + F != 1, holes it surrounds counted as filled, or a vertex whose
  // region faces are not one fan), so that closing the region by a disk (with those holes kept)
  // keeps the surface's topology, on the border as inside. True if a face changed.
  // Regions that keep the input's faces are only freed of pinches (their loops must be simple).
  bool grow_regions(ExtractStats& stats) {
    int count = 0;
    const auto of_face = region_of_faces(&count);
    const std::vector<int> euler = region_euler(of_face, count);
    bool changed = false;
    auto grow = [&](FH f) {
      if (valid(f)) {
        make_singular(f);
        ++stats.grown_faces;
        changed = true;
      }
    };
    // A vertex where a region's faces form several fans (a pinch): its whole star joins the region.
    // Around a border vertex the fan is open (from its first face to its last).
    std::vector<int> singular_at(mesh_.n_vertices(), 0);  // singular faces around each vertex
    for (auto f : mesh_.faces())
      if (!valid(f))
        for (int c : face_corner_[f.idx()]) ++singular_at[c];
    for (auto v : mesh_.vertices()) {
      // Two runs need singular and non-singular faces around v (most vertices have one kind only).
      if (singular_at[v.idx()] == 0 || singular_at[v.idx()] == vertex_faces_[v.idx()]) continue;
      const bool border = mesh_.is_boundary(v);
      const auto out = border ? border_fan(v) : outgoing_ccw(v);
      const int n = int(out.size());
      int runs = 0;
      for (int k = border; k < n; ++k)
        runs += !valid(mesh_.face_handle(out[k])) &&
                ((border && k == 1) || valid(mesh_.face_handle(out[(k + n - 1) % n])));
      if (runs > 1)
        for (auto f : mesh_.vf_range(v)) grow(f);
    }
    if (changed) return true;
    // A region with holes: the non-singular pieces it alone surrounds are filled, all but the
    // largest piece around it; a region around a handle (nothing to fill) grows by its vertex stars.
    std::vector<int> piece(mesh_.n_faces(), -1), piece_size;
    std::vector<std::vector<int>> piece_regions;
    std::vector<bool> piece_open;
    for (auto f : mesh_.faces()) {
      if (!valid(f) || piece[f.idx()] >= 0) continue;
      const int id = int(piece_size.size());
      piece_size.push_back(0);
      piece_regions.emplace_back();
      piece_open.push_back(false);
      std::vector<int> stack{f.idx()};
      piece[f.idx()] = id;
      while (!stack.empty()) {
        const int g = stack.back();
        stack.pop_back();
        ++piece_size[id];
        for (int o : face_across_[g]) {
          if (o < 0) piece_open[id] = true;
          else if (!valid_[o]) piece_regions[id].push_back(of_face[o]);
          else if (piece[o] < 0) {
            piece[o] = id;
            stack.push_back(o);
          }
        }
      }
      auto& pr = piece_regions[id];
      std::sort(pr.begin(), pr.end());
      pr.erase(std::unique(pr.begin(), pr.end()), pr.end());
    }
    if (keep_ == KeepInput::all) return keep_non_disk_pieces(piece, int(piece_size.size()), grow);
    // The regions that are not disks: the pieces they fill, or their faces whose stars they take
    // (each list in face order, made in one pass over the faces).
    std::vector<bool> fill_piece(piece_size.size(), false), spread(count, false);
    for (int r = 0; r < count; ++r) {
      if (euler[r] == 1) continue;
      int largest = -1;
      std::vector<int> enclosed;
      for (int id = 0; id < int(piece_size.size()); ++id) {
        const auto& pr = piece_regions[id];
        if (!std::binary_search(pr.begin(), pr.end(), r)) continue;
        if (largest < 0 || piece_size[id] > piece_size[largest]) largest = id;
        if (pr.size() == 1 && !piece_open[id]) enclosed.push_back(id);
      }
      bool filled = false;
      for (int id : enclosed)
        if (id != largest) fill_piece[id] = filled = true;
      // A region that keeps the input's faces needs no disk: it is not grown over the handle.
      spread[r] = !filled && keep_ == KeepInput::none;
    }
    for (auto f : mesh_.faces())
      if (piece[f.idx()] >= 0 && fill_piece[piece[f.idx()]]) grow(f);
    for (auto f : mesh_.faces()) {
      if (of_face[f.idx()] < 0 || !spread[of_face[f.idx()]]) continue;
      for (auto v : mesh_.fv_range(f))
        for (auto n : mesh_.vf_range(v)) grow(n);
    }
    return changed;
  }

  // When every region keeps the input's faces, the non-singular pieces that are not disks (V - E + F
  // plus the input border loops inside them != 1: an annulus between two regions, a handle the grid
  // does not cross) join them: the face walk would close each of their boundary loops the grid
  // does not reach by its own face, which is a disk. True if a face changed.
  template <class MakeSingular>
  bool keep_non_disk_pieces(const std::vector<int>& piece, int count, MakeSingular&& grow) const {
    std::vector<int> euler(count, 0);
    add_faces_minus_edges(piece, euler);
    for (auto v : mesh_.vertices()) {
      int p = -1;
      for (auto f : mesh_.vf_range(v))
        if (piece[f.idx()] >= 0) p = piece[f.idx()];
      if (p >= 0) ++euler[p];
    }
    for (const auto& loop : border_loops_) {
      int p = piece[mesh_.face_handle(mesh_.opposite_halfedge_handle(loop[0])).idx()];
      for (HH bh : loop)
        if (piece[mesh_.face_handle(mesh_.opposite_halfedge_handle(bh)).idx()] != p) p = -1;
      if (p >= 0) ++euler[p];
    }
    bool changed = false;
    for (auto f : mesh_.faces())
      if (piece[f.idx()] >= 0 && euler[piece[f.idx()]] != 1) {
        grow(f);
        changed = true;
      }
    return changed;
  }

  // When regions keep the input's faces: a component smaller than a cell (its non-singular faces'
  // (u, v) area below 1, or no grid point in them: a pin, a washer, a lone triangle) makes no
  // whole cell, only iso-line stubs against its border, and the face walk loses it or frames its
  // border loops into a face of another part (b9_multicomponent --no-conditioning: a one-triangle
  // component of area 0.06 with the grid point at its corner, chi 10 -> 9, components 47 -> 46).
  // All its faces become singular, so that it is one region keeping its own faces. `topology` is
  // the input's. True if a face changed.
  bool keep_gridless_components(const Topology& topology, ExtractStats& stats) {
    if (keep_ == KeepInput::none) return false;
    std::vector<bool> reached(topology.components.size(), false);
    std::vector<double> area(topology.components.size(), 0);
    for (auto f : mesh_.faces()) {
      if (!valid(f)) continue;
      const int k = topology.face_component[f.idx()];
      const auto c = corners(f);
      area[k] += 0.5 * ((c[1].u - c[0].u) * (c[2].v - c[0].v) - (c[1].v - c[0].v) * (c[2].u - c[0].u));
      reached[k] = reached[k] || !face_points_[f.idx()].empty();
    }
    bool changed = false;
    for (auto f : mesh_.faces())
      if (const int k = topology.face_component[f.idx()]; valid(f) && (!reached[k] || area[k] < 1)) {
        make_singular(f);
        ++stats.grown_faces;
        changed = true;
      }
    return changed;
  }

  std::array<P2, 3> corners(FH f) const {
    const auto [h0, h1, h2] = face_halfedges(mesh_, f);
    return {uv_[h0.idx()], uv_[h1.idx()], uv_[h2.idx()]};
  }

  bool inside(FH f, P2 p) const {
    const auto c = corners(f);
    return orient(c[0], c[1], p) > 0 && orient(c[1], c[2], p) > 0 && orient(c[2], c[0], p) > 0;
  }

  // Collects the integer points strictly inside each valid face; false if one lies on an edge.
  bool find_grid_points() {
    face_points_.assign(mesh_.n_faces(), {});
    position_.clear();
    type_.clear();
    for (auto f : mesh_.faces()) {
      if (!valid(f)) continue;
      const auto c = corners(f);
      const double u0 = std::ceil(std::min({c[0].u, c[1].u, c[2].u})),
                   u1 = std::floor(std::max({c[0].u, c[1].u, c[2].u})),
                   v0 = std::ceil(std::min({c[0].v, c[1].v, c[2].v})),
                   v1 = std::floor(std::max({c[0].v, c[1].v, c[2].v}));
      for (double u = u0; u <= u1; ++u)
        for (double v = v0; v <= v1; ++v) {
          const P2 p{u, v};
          const int o[3] = {orient(c[1], c[2], p), orient(c[2], c[0], p), orient(c[0], c[1], p)};
          const int lo = std::min({o[0], o[1], o[2]});
          if (lo < 0) continue;
          if (lo == 0) return false;
          face_points_[f.idx()].push_back({p, int(position_.size())});
          position_.push_back(interpolate(f, c, p));
          type_.push_back(VertexType::grid);
        }
    }
    return true;
  }

  Vec3 interpolate(FH f, const std::array<P2, 3>& c, P2 p) const {
    const auto [h0, h1, h2] = face_halfedges(mesh_, f);
    auto area = [](P2 a, P2 b, P2 q) { return (b.u - a.u) * (q.v - a.v) - (b.v - a.v) * (q.u - a.u); };
    const double total = area(c[0], c[1], c[2]);
    const double w0 = area(c[1], c[2], p) / total, w1 = area(c[2], c[0], p) / total, w2 = 1 - w0 - w1;
    return mesh_.point(mesh_.to_vertex_handle(h0)) * w0 + mesh_.point(mesh_.to_vertex_handle(h1)) * w1 +
           mesh_.point(mesh_.to_vertex_handle(h2)) * w2;
  }

  // Follows the iso-line from grid point p of face f in direction d for one unit.
  TraceEnd trace(int vertex, FH f, P2 p, int d) {
    FH g = f;
    P2 q = p + step(d);
    int dc = d;
    HH entry;
    for (size_t steps = 0; steps <= 4 * mesh_.n_faces() + 4; ++steps) {
      if (border_.on_grid) {
        double th = 0;
        if (const HH along = border_along(g, p, dc, th); along.is_valid())
          return {TraceEnd::crossing, -1, 0, make_cut(vertex, d, g, along, p, dc, th)};
      }
      if (inside(g, q)) {
        for (const auto& [point, id] : face_points_[g.idx()])
          if (point == q) return {TraceEnd::grid, id, (dc + 2) & 3, -1};
        return {};
      }
      HH exit;
      for (HH h = mesh_.halfedge_handle(g);; ) {
        if (h != entry && side(p, dc, uv_[mesh_.prev_halfedge_handle(h).idx()]) < 0 &&
            side(p, dc, uv_[h.idx()]) > 0) {
          exit = h;
          break;
        }
        h = mesh_.next_halfedge_handle(h);
        if (h == mesh_.halfedge_handle(g)) break;
      }
      if (!exit.is_valid()) return {};
      const HH opp = mesh_.opposite_halfedge_handle(exit);
      if (!valid(mesh_.face_handle(opp))) {
        const P2 x = uv_[mesh_.prev_halfedge_handle(exit).idx()], y = uv_[exit.idx()];
        const double th = (dc & 1) == 0 ? (p.v - x.v) / (y.v - x.v) : (p.u - x.u) / (y.u - x.u);
        return {TraceEnd::crossing, -1, 0, make_cut(vertex, d, g, exit, p, dc, th)};
      }
      const GridMap m = transition(exit);
      p = apply(m, p);
      q = apply(m, q);
      dc = apply_dir(m, dc);
      g = mesh_.face_handle(opp);
      entry = opp;
    }
    return {};
  }

  // The halfedge of face g on the input border (its opposite is a border halfedge) whose two ends,
  // before the offset, lie on the iso-line from p in direction dc, when that stretch of border
  // starts before the iso-line's next grid point (at 1) and reaches past p: the iso-line runs
  // along the border there, so it is the border itself and ends where it meets it (at the first
  // end, or at p when p lies on that edge; `th`: that place along the halfedge, 0 at its
  // from-vertex). Traced inside instead (the outward push puts the line a few 1e-6 inside), it
  // would give its grid point a sector the surface does not have there (a concave border corner
  // on a grid point, a border cusp, a hole squeezed onto an iso-line). Invalid if there is none.
  HH border_along(FH g, P2 p, int dc, double& th) const {
    for (const HH h : face_halfedges(mesh_, g)) {
      if (!mesh_.is_boundary(mesh_.opposite_halfedge_handle(h))) continue;
      const P2 x = lattice_[mesh_.prev_halfedge_handle(h).idx()], y = lattice_[h.idx()];
      const bool horizontal = (dc & 1) == 0;
      if (horizontal ? x.v != p.v || y.v != p.v : x.u != p.u || y.u != p.u) continue;
      const P2 e = step(dc);
      const double sx = (x.u - p.u) * e.u + (x.v - p.v) * e.v, sy = (y.u - p.u) * e.u + (y.v - p.v) * e.v;
      if (std::max(sx, sy) <= 0 || std::min(sx, sy) >= 1) continue;
      th = (std::max(std::min(sx, sy), 0.0) - sx) / (sy - sx);
      return h;
    }
    return HH();
  }

  // The cut of the iso-line from grid point `vertex` (direction dir; p, dc in the chart of face g)
  // where it leaves g's side `exit` at th along it (0 at its from-vertex).
  int make_cut(int vertex, int dir, FH g, HH exit, P2 p, int dc, double th) {
    const P2 x = uv_[mesh_.prev_halfedge_handle(exit).idx()], y = uv_[exit.idx()];
    const bool horizontal = (dc & 1) == 0;
    const P2 crossing{x.u + th * (y.u - x.u), x.v + th * (y.v - x.v)};
    Cut c;
    c.bh = mesh_.opposite_halfedge_handle(exit);
    c.t = 1 - th;
    c.position = mesh_.point(mesh_.from_vertex_handle(exit)) * (1 - th) + mesh_.point(mesh_.to_vertex_handle(exit)) * th;
    c.distance = horizontal ? std::abs(crossing.u - p.u) : std::abs(crossing.v - p.v);
    c.grid_vertex = vertex;
    c.dir = dir;
    c.point = p;
    c.chart_dir = dc;
    c.face = g;
    cuts_.push_back(c);
    return int(cuts_.size()) - 1;
  }

  int add_vertex(const Vec3& p, VertexType t, int region = -1) {
    position_.push_back(p);
    type_.push_back(t);
    slots_.emplace_back();
    region_of_vertex_.resize(position_.size(), -1);
    region_of_vertex_.back() = region;
    kept_cut_.resize(position_.size(), false);
    return int(position_.size()) - 1;
  }

  void add_edge(int a, int key_a, int b, int key_b, bool exterior_ab = false) {
    const int h = int(halfedges_.size());
    halfedges_.push_back({a, b, h + 1, exterior_ab});
    halfedges_.push_back({b, a, h, false});
    slots_[a].push_back({key_a, h});
    slots_[b].push_back({key_b, h + 1});
  }

  std::vector<std::array<TraceEnd, 4>> traces_;

  void trace_all(ExtractStats& stats) {
    slots_.assign(position_.size(), {});
    traces_.assign(position_.size(), {});
    for (auto f : mesh_.faces())
      for (const auto& [p, id] : face_points_[f.idx()])
        for (int d = 0; d < 4; ++d) traces_[id][d] = trace(id, f, p, d);
    for (int a = 0; a < int(traces_.size()); ++a)
      for (int d = 0; d < 4; ++d) {
        const TraceEnd& e = traces_[a][d];
        if (e.kind != TraceEnd::grid) continue;
        const TraceEnd& back = traces_[e.vertex][e.dir];
        if (back.kind != TraceEnd::grid || back.vertex != a || back.dir != d) {
          ++stats.unmatched_traces;
          continue;
        }
        if (std::pair(a, d) < std::pair(e.vertex, e.dir)) add_edge(a, d, e.vertex, e.dir);
      }
  }

  // The boundary of the non-singular region as loops of halfedges whose left side is outside it
  // (the input's border halfedges, or halfedges of singular faces), walked with that side on the left.
  std::vector<std::vector<HH>> boundary_loops() const {
    std::vector<bool> seen(mesh_.n_halfedges(), false);
    std::vector<std::vector<HH>> loops;
    for (auto h : mesh_.halfedges()) {
      const HH bh = h;
      if (seen[bh.idx()] || valid(mesh_.face_handle(bh)) || !valid(mesh_.face_handle(mesh_.opposite_halfedge_handle(bh))))
        continue;
      std::vector<HH> loop;
      HH cur = bh;
      while (!seen[cur.idx()]) {
        seen[cur.idx()] = true;
        loop.push_back(cur);
        HH nb = mesh_.next_halfedge_handle(cur);
        while (!valid(mesh_.face_handle(mesh_.opposite_halfedge_handle(nb))))
          nb = mesh_.next_halfedge_handle(mesh_.opposite_halfedge_handle(nb));
        cur = nb;
      }
      loops.push_back(loop);
    }
    return loops;
  }

  // Map from the chart of face(opposite(bh)) to that of face(opposite(nb)) for consecutive
  // boundary halfedges, through the non-singular faces around their common vertex.
  bool step_chart(HH bh, HH nb, GridMap& m) const {
    const FH target = mesh_.face_handle(mesh_.opposite_halfedge_handle(nb));
    HH cur = mesh_.opposite_halfedge_handle(bh);
    for (size_t k = 0; k <= mesh_.n_halfedges(); ++k) {
      if (mesh_.face_handle(cur) == target) return true;
      if (!valid(mesh_.face_handle(cur))) return false;
      const HH in = mesh_.prev_halfedge_handle(cur);
      m = after(transition(in), m);
      cur = mesh_.opposite_halfedge_handle(in);
    }
    return false;
  }

  struct LoopCut {
    int cut;
    int bh_index;  // position of the cut's halfedge in its loop
  };
  struct ChainVertex {
    int vertex = -1;
    int cut = -1;         // the cut, or -1 for the input vertex at the end of loop[at]
    int at = -1;
    bool corner = false;  // an input vertex kept for the border's shape only (may merge into a grid point)
    int grid = -1;        // the grid vertex lying at that input vertex (see grid_vertex_at), else -1
  };
  std::vector<std::vector<ChainVertex>> border_chains_;  // output vertices along each input border loop
  std::vector<int> chain_vertex_of_;                      // per input vertex: the chain vertex made there, else -1
  std::vector<std::vector<HH>> ring_holes_;               // input border loops no iso-line or region reaches

  void close_boundaries(ExtractStats& stats) {
    std::vector<std::vector<int>> cuts_on(mesh_.n_halfedges());
    for (int c = 0; c < int(cuts_.size()); ++c) cuts_on[cuts_[c].bh.idx()].push_back(c);
    for (auto& list : cuts_on)
      std::sort(list.begin(), list.end(), [&](int a, int b) { return cuts_[a].t < cuts_[b].t; });
    const auto regions = singular_regions(stats);
    region_singularities_ = regions.singularities;
    region_of_face_ = regions.of_face;
    const std::vector<int> euler = region_euler(regions.of_face, int(regions.places.size()));
    kept_.assign(euler.size(), false);
    for (size_t r = 0; r < euler.size(); ++r)
      kept_[r] = keep_ == KeepInput::all || (keep_ == KeepInput::non_disks && euler[r] != 1);
    for (auto f : mesh_.faces())
      if (is_forced(f.idx())) kept_[regions.of_face[f.idx()]] = true;
    stats.input_regions = int(std::count(kept_.begin(), kept_.end(), true));
    std::vector<bool> on_kept(mesh_.n_vertices(), false);
    for (auto f : mesh_.faces())
      if (kept_face(f)) {
        ++stats.kept_input_faces;
        for (auto v : mesh_.fv_range(f)) on_kept[v.idx()] = true;
      }
    stats.kept_input_vertices.clear();
    for (int v = 0; v < int(on_kept.size()); ++v)
      if (on_kept[v]) stats.kept_input_vertices.push_back(v);
    chain_vertex_of_.assign(mesh_.n_vertices(), -1);
    input_vertex_of_.assign(mesh_.n_vertices(), -1);
    for (const auto& loop : border_loops_) close_border(loop, cuts_on);
    for (const auto& loop : boundary_loops()) {
      int borders = 0;
      for (HH bh : loop) borders += mesh_.is_boundary(bh);
      if (borders > 0) {
        close_arcs(loop, cuts_on, regions);
        continue;
      }
      if (kept_face(mesh_.face_handle(loop[0]))) {
        keep_run(loop, 0, int(loop.size()) - 1, cuts_on);
        continue;
      }
      std::vector<LoopCut> cuts;
      for (int i = 0; i < int(loop.size()); ++i)
        for (int c : cuts_on[loop[i].idx()]) cuts.push_back({c, i});
      close_hole(loop, cuts, regions, stats);
    }
    // The inner edges of the regions that keep the input's faces (their loops are joined above).
    for (auto e : mesh_.edges()) {
      const HH h = mesh_.halfedge_handle(e, 0), o = mesh_.halfedge_handle(e, 1);
      if (kept_face(mesh_.face_handle(h)) && kept_face(mesh_.face_handle(o)))
        add_edge(kept_vertex(mesh_.from_vertex_handle(h), mesh_.face_handle(h)), vertex_key(h),
                 kept_vertex(mesh_.to_vertex_handle(h), mesh_.face_handle(h)), vertex_key(o));
    }
  }

  // Regions keeping the input's faces (KeepInput): per region whether it does, per input vertex
  // its output vertex there (inner and loop vertices; border vertices are their chain's).
  std::vector<int> region_of_face_;
  std::vector<bool> kept_;
  std::vector<int> input_vertex_of_;

  bool kept_face(FH f) const { return f.is_valid() && !valid(f) && kept_[region_of_face_[f.idx()]]; }

  int kept_vertex(VH v, FH of) {
    if (mesh_.is_boundary(v) && chain_vertex_of_[v.idx()] >= 0) return chain_vertex_of_[v.idx()];
    int& x = input_vertex_of_[v.idx()];
    if (x < 0) x = add_vertex(mesh_.point(v), VertexType::input, region_of_face_[of.idx()]);
    return x;
  }

  // Counterclockwise key of the outgoing halfedge h at its vertex (on the border, its fan position,
  // between the chain's backward key 0 and forward key).
  int vertex_key(HH h) const {
    const VH v = mesh_.from_vertex_handle(h);
    if (mesh_.is_boundary(v)) return fan_key(h);
    return ccw_steps(mesh_.halfedge_handle(v), h);
  }

  // Counterclockwise turns from outgoing halfedge `from` to `to` at their vertex: the position of
  // `to` in outgoing_ccw from `from`, counted without making that list (it is asked for every
  // edge that kept faces add).
  int ccw_steps(HH from, HH to) const {
    int k = 0;
    for (HH o = from; o != to && k <= int(mesh_.n_halfedges()); o = mesh_.ccw_rotated_halfedge_handle(o)) ++k;
    return k;
  }

  // The output vertex of cut c, on a singular arc or loop, kept (not a relay), and its iso-line.
  int arc_cut(int c, int region) {
    Cut& cut = cuts_[c];
    cut.vertex = add_vertex(cut.position, VertexType::hole_cut, region);
    kept_cut_[cut.vertex] = true;
    add_edge(cut.grid_vertex, cut.dir, cut.vertex, 0);
    return cut.vertex;
  }

  // Joins, along loop[i0..i1] (a boundary run of a region keeping the input's faces), the output
  // vertices of the input vertices and the cuts between them in order: the region's own faces then
  // come out of the face walk as polygons (input triangles with the cuts on their sides), and the
  // faces outside reach them through the iso-lines. Keys at a cut as in close_arcs.
  void keep_run(const std::vector<HH>& loop, int i0, int i1, const std::vector<std::vector<int>>& cuts_on) {
    const int n = int(loop.size());
    const FH of = mesh_.face_handle(loop[i0]);
    const int region = region_of_face_[of.idx()];
    int from = kept_vertex(mesh_.from_vertex_handle(loop[i0]), of), from_key = vertex_key(loop[i0]);
    for (int i = i0;; i = (i + 1) % n) {
      for (int c : cuts_on[loop[i].idx()]) {
        const int cut = arc_cut(c, region);
        add_edge(from, from_key, cut, 2);
        from = cut;
        from_key = 1;
      }
      const int to = kept_vertex(mesh_.to_vertex_handle(loop[i]), of);
      add_edge(from, from_key, to, vertex_key(mesh_.opposite_halfedge_handle(loop[i])));
      if (i == i1) break;
      from = to;
      from_key = vertex_key(loop[(i + 1) % n]);
    }
  }

  // The input's border loops, each as its border halfedges in order (the outside on their left).
  std::vector<std::vector<HH>> input_border_loops() const {
    std::vector<bool> seen(mesh_.n_halfedges(), false);
    std::vector<std::vector<HH>> loops;
    for (auto h : mesh_.halfedges()) {
      if (!mesh_.is_boundary(h) || seen[h.idx()]) continue;
      std::vector<HH> loop;
      for (HH cur = h; !seen[cur.idx()]; cur = mesh_.next_halfedge_handle(cur)) {
        seen[cur.idx()] = true;
        loop.push_back(cur);
      }
      loops.push_back(std::move(loop));
    }
    return loops;
  }

  // Outgoing halfedges of a border vertex counterclockwise, from its outgoing border halfedge:
  // [0] forward along the border, [1] backward, then the interior edges; face(out[k]) lies between
  // out[k] and out[k + 1].
  std::vector<HH> border_fan(VH v) const {
    std::vector<HH> out = outgoing_ccw(v);
    const auto b = std::find_if(out.begin(), out.end(), [&](HH h) { return mesh_.is_boundary(h); });
    std::rotate(out.begin(), b, out.end());
    return out;
  }

  // Position of the outgoing halfedge h in border_fan(from(h)): its counterclockwise key there.
  int fan_key(HH h) const {
    const VH v = mesh_.from_vertex_handle(h);
    HH b = mesh_.halfedge_handle(v);  // the first border halfedge counterclockwise from it
    for (int k = 0; !mesh_.is_boundary(b) && k <= int(mesh_.n_halfedges()); ++k) b = mesh_.ccw_rotated_halfedge_handle(b);
    return ccw_steps(mesh_.is_boundary(b) ? b : mesh_.halfedge_handle(v), h);
  }

  // A border vertex both singular and non-singular faces touch: singular arcs end there.
  bool transition(VH v) const {
    bool singular = false, regular = false;
    for (auto f : mesh_.vf_range(v)) (valid(f) ? regular : singular) = true;
    return singular && regular;
  }

  // A border vertex where the border turns by more than 30 degrees is kept as an output vertex
  // (unless the map runs the border straight through it: close_border).
  bool border_corner(HH bh) const {
    const HH nb = mesh_.next_halfedge_handle(bh);
    if (!mesh_.is_boundary(bh) || !mesh_.is_boundary(nb)) return false;
    const Vec3 a = mesh_.point(mesh_.to_vertex_handle(bh)) - mesh_.point(mesh_.from_vertex_handle(bh)),
               b = mesh_.point(mesh_.to_vertex_handle(nb)) - mesh_.point(mesh_.from_vertex_handle(nb));
    return OpenMesh::dot(a, b) < std::cos(M_PI / 6) * a.norm() * b.norm();
  }

  // Whether the map runs the border straight through to(bh) on one iso-line: both border edges
  // held and the (u, v) angles of the vertex's fan, all non-singular, summing to a half turn.
  bool straight_on_grid(HH bh) const {
    const VH v = mesh_.to_vertex_handle(bh);
    for (auto f : mesh_.vf_range(v))
      if (!valid(f)) return false;
    return on_iso_line(bh) && on_iso_line(mesh_.next_halfedge_handle(bh)) &&
           std::abs(cone_angle(mesh_, param_, v) - 180) < 45;
  }

  // The grid vertex lying at border vertex v, else -1: v's (u, v) before the offset is an integer
  // point and the outward push put that point inside a face of v's fan (exact: the grid point of
  // that face whose coordinates round v's corner there). It is the same point of the surface as v.
  int grid_vertex_at(VH v) const {
    for (const HH o : outgoing_ccw(v)) {
      const FH f = mesh_.face_handle(o);
      const HH in = mesh_.prev_halfedge_handle(o);
      const P2 corner = lattice_[in.idx()];
      if (!valid(f) || !is_integer(corner.u) || !is_integer(corner.v)) continue;
      for (const auto& [p, id] : face_points_[f.idx()])
        if (p == corner) return id;
    }
    return -1;
  }

  // The chain of an input border loop, which becomes an output border loop: the cuts of the
  // iso-lines crossing it, the input vertices where singular regions meet it (their arcs end
  // there), its corners, and along stretches next to singular faces an input vertex about every
  // h, so that the polygon closing the region follows the border. At least three vertices, so the
  // loop stays a hole. A loop nothing reaches (a hole smaller than a cell, or inside a singular
  // region) is left to `frame_holes`. Outgoing halfedges, counterclockwise: backward along the
  // border (key 0), the iso-line (cuts) or the arcs (input vertices, by their place in the fan),
  // forward (the outside on its left, part of no face).
  void close_border(const std::vector<HH>& loop, const std::vector<std::vector<int>>& cuts_on) {
    const int n = int(loop.size());
    bool reached = false;
    for (HH bh : loop)
      reached = reached || !cuts_on[bh.idx()].empty() || transition(mesh_.to_vertex_handle(bh)) ||
                kept_face(mesh_.face_handle(mesh_.opposite_halfedge_handle(bh)));
    if (!reached) {
      ring_holes_.push_back(loop);
      return;
    }
    auto singular_side = [&](HH bh) { return !valid(mesh_.face_handle(mesh_.opposite_halfedge_handle(bh))); };
    std::vector<bool> forced(n, false);
    std::vector<ChainVertex> chain;
    int dropped = 0;  // straight corners left out (in the pass kept)
    for (int pass = 0; pass < 2; ++pass) {
      chain.clear();
      dropped = 0;
      double run = 0;  // length along the border since the last chain vertex
      for (int i = 0; i < n; ++i) {
        const HH bh = loop[i];
        const VH to = mesh_.to_vertex_handle(bh);
        run += mesh_.calc_edge_length(bh);
        if (!singular_side(bh))
          for (int c : cuts_on[bh.idx()]) {
            chain.push_back({-1, c, -1, false});
            run = 0;
          }
        const bool stretch = singular_side(bh) && singular_side(loop[(i + 1) % n]);
        // A corner the map runs straight through is no corner of the grid: kept, it would split a
        // quad's border side (an odd face, which the all-quads pass pays for with a valence-2
        // border vertex and a valence-5 one: nefertiti_disk's coarse border polygon, 8 of its 9
        // odd faces at 5000 quads). Unless that leaves the output invalid (extract_on).
        bool shape_corner = border_corner(bh);
        if (shape_corner && !border_.keep_straight_corners && straight_on_grid(bh)) {
          shape_corner = false;
          ++dropped;
        }
        const bool corner = shape_corner || forced[i] || (stretch && run >= param_.edge_length);
        // Every border vertex of a region keeping the input's faces is a corner of one of them.
        const bool kept = kept_face(mesh_.face_handle(mesh_.opposite_halfedge_handle(bh))) ||
                          kept_face(mesh_.face_handle(mesh_.opposite_halfedge_handle(loop[(i + 1) % n])));
        if (transition(to) || corner || kept) {
          chain.push_back({-1, -1, i, !transition(to) && !kept});
          run = 0;
        }
      }
      if (chain.size() >= 3) break;
      for (int k = 0; k < 3; ++k) forced[k * n / 3] = true;
    }
    straight_corners_dropped += dropped;
    if (border_.on_grid) order_cut_runs(chain);
    for (ChainVertex& c : chain) {
      if (c.cut >= 0) {
        Cut& cut = cuts_[c.cut];
        c.vertex = cut.vertex = add_vertex(cut.position, VertexType::border_cut);
        add_edge(cut.grid_vertex, cut.dir, cut.vertex, 1);
      } else {
        const VH v = mesh_.to_vertex_handle(loop[c.at]);
        c.vertex = chain_vertex_of_[v.idx()] = add_vertex(mesh_.point(v), VertexType::border_cut);
        const int g = grid_vertex_at(v);
        border_on_grid_candidates += g >= 0;
        if (border_.on_grid) c.grid = g;
      }
    }
    const int forward = int(mesh_.n_halfedges());  // above every fan position
    for (size_t k = 0; k < chain.size(); ++k)
      add_edge(chain[k].vertex, forward, chain[(k + 1) % chain.size()].vertex, 0, true);
    border_chains_.push_back(std::move(chain));
  }

  // Whether position k of a chain of n starts a run of positions with k's key (a grid point), the
  // positions for which skipped() holds aside: the one before it that is not skipped has another
  // key. When every position not skipped has k's key (a hole whose chain only one grid point's
  // iso-lines reach: the grid point at one of its corners, their cuts right beside it), there is
  // no such one; the run then starts after the longest stretch of skipped positions (the hole's
  // other corners), so that the chain still has one run: tower_holes' triangular hole in a
  // three-sided cell (docs/remesh.md, session 11).
  template <class Skipped, class Key>
  static bool starts_run(size_t k, size_t n, const Skipped& skipped, const Key& key) {
    size_t before = (k + n - 1) % n;
    while (before != k && skipped(before)) before = (before + n - 1) % n;
    if (before == k || key(before) != key(k)) return true;
    size_t start = n, longest = 0;
    for (size_t j = 0; j < n; ++j) {
      if (skipped(j)) continue;
      if (key(j) != key(k)) return false;
      size_t stretch = 0;
      while (stretch < n && skipped((j + n - 1 - stretch) % n)) ++stretch;
      if (start == n || stretch > longest) start = j, longest = stretch;
    }
    return start == k;
  }

  // With border_on_grid_: the cuts of one grid point that follow each other on a chain (corners
  // between them aside) less than kSnap from it — its iso-lines along the border and out of it,
  // which snap_border merges into it — are put in the clockwise order of their directions at the
  // grid point, from the one after its other iso-lines: then the face walk closes a loop of length
  // zero between each two consecutive ones, and the faces on either side of the run each have one
  // corner at the grid point. Sorted by their place on the border instead (all lie within a few
  // 1e-6 units of it, on either side of a border vertex), they interleave, and one face passes
  // the grid point twice (tower_holes' border cusp).
  void order_cut_runs(std::vector<ChainVertex>& chain) const {
    const size_t n = chain.size();
    auto grid = [&](size_t k) {
      const int c = chain[k % n].cut;
      return c >= 0 && cuts_[c].distance < kSnap ? cuts_[c].grid_vertex : -1;
    };
    auto skipped = [&](size_t k) { return chain[k % n].cut < 0 && chain[k % n].corner; };
    auto has_edge = [&](int g, int d) {  // the iso-line from g in direction d is an edge of the output
      const TraceEnd& e = traces_[g][d];
      if (e.kind != TraceEnd::grid) return e.kind == TraceEnd::crossing;
      const TraceEnd& back = traces_[e.vertex][e.dir];
      return back.kind == TraceEnd::grid && back.vertex == g && back.dir == d;
    };
    for (size_t k = 0; k < n; ++k) {
      const int g = grid(k);
      if (g < 0 || !starts_run(k, n, skipped, grid)) continue;
      std::vector<size_t> at;     // the run's cuts, in chain order
      std::array<int, 4> of{-1, -1, -1, -1};  // per direction at g: its cut
      for (size_t j = k; j < k + n && (skipped(j) || grid(j) == g); ++j)
        if (!skipped(j)) {
          at.push_back(j % n);
          of[cuts_[chain[j % n].cut].dir] = chain[j % n].cut;
        }
      if (at.size() < 2) continue;
      // The run's direction whose counterclockwise next iso-line is not in the run (if every one is, the first).
      int first = cuts_[chain[at[0]].cut].dir;
      for (int d = 0; d < 4; ++d) {
        if (of[d] < 0) continue;
        int next = (d + 1) & 3;
        while (next != d && !has_edge(g, next)) next = (next + 1) & 3;
        if (of[next] < 0) first = d;
      }
      size_t i = 0;
      for (int r = 0; r < 4; ++r)
        if (const int c = of[(first - r + 4) & 3]; c >= 0) chain[at[i++]].cut = c;
    }
  }

  // Per singular face its region; per region the candidate places of its new vertices: the field
  // singularities inside it, else its inner vertices (all faces singular), else all its vertices.
  struct Regions {
    std::vector<int> of_face;
    std::vector<std::vector<int>> places;
    std::vector<int> singularities;  // count per region
    std::vector<int> holes;          // input border loops inside each region (see surrounded_holes)
  };
  Regions singular_regions(ExtractStats& stats) const {
    Regions r;
    int count = 0;
    r.of_face = region_of_faces(&count);
    std::vector<std::vector<int>> inner(count), touching(count);
    r.places.assign(count, {});
    r.singularities.assign(count, 0);
    r.holes = surrounded_holes(r.of_face, count);
    auto region_of = [&](VH v) {
      int region = -1;
      bool all = true;
      for (auto f : mesh_.vf_range(v)) {
        if (!valid(f)) region = r.of_face[f.idx()];
        all = all && !valid(f);
      }
      return std::pair(region, all && !mesh_.is_boundary(v));
    };
    std::vector<bool> open(count, false);
    for (auto v : mesh_.vertices()) {
      const auto [region, all] = region_of(v);
      if (region < 0) continue;
      touching[region].push_back(v.idx());
      if (all) inner[region].push_back(v.idx());
      if (mesh_.is_boundary(v)) open[region] = true;
    }
    stats.open_regions = int(std::count(open.begin(), open.end(), true));
    for (const Singularity& s : options_.singularities) {
      if (s.vertex < 0 || s.vertex >= int(mesh_.n_vertices()) || s.numerator == 0) continue;
      const int region = region_of(VH(s.vertex)).first;
      if (region < 0) continue;
      r.places[region].push_back(s.vertex);
      ++r.singularities[region];
    }
    for (int id = 0; id < count; ++id) {
      if (r.places[id].empty()) r.places[id] = inner[id].empty() ? touching[id] : inner[id];
      std::sort(r.places[id].begin(), r.places[id].end());
      stats.singularity_regions += r.singularities[id] > 0;
      stats.multi_singularity_regions += r.singularities[id] > 1;
      stats.dislocation_regions += r.singularities[id] == 0;
    }
    stats.singular_regions = count;
    return r;
  }

  std::vector<int> region_of_vertex_;  // per vertex made for a singular region: its id, else -1
  std::vector<bool> kept_cut_;         // hole cuts kept as vertices (polygon closing)

  // Joins the iso-lines entering a singular region (a disk: one boundary loop). Pairs that continue
  // each other in the chart unrolled along the boundary (up to one turn of its monodromy) become
  // one edge, provided it crosses no join taken before (chords of the disk must not cross); the
  // joins cut the disk into parts, and the other iso-lines of each part meet at one new vertex, in
  // the order they reach the boundary. A region marked in `polygon_regions_`, or around a hole of
  // the input (kept inside by `frame_holes`), is instead closed by one polygon through all its
  // cuts, in boundary order.
  void close_hole(const std::vector<HH>& loop, const std::vector<LoopCut>& cuts, const Regions& regions,
                  ExtractStats& stats) {
    if (cuts.empty()) return;
    const int region = regions.of_face[mesh_.face_handle(loop[0]).idx()];
    std::vector<int> vertex(cuts.size());
    for (size_t a = 0; a < cuts.size(); ++a) {
      Cut& c = cuts_[cuts[a].cut];
      c.vertex = vertex[a] = add_vertex(c.position, VertexType::hole_cut, region);
      add_edge(c.grid_vertex, c.dir, c.vertex, 0);
    }
    const size_t n = cuts.size();
    // Joins and centres would cross a hole the region surrounds: a polygon keeps it inside.
    if ((region < int(polygon_regions_.size()) && polygon_regions_[region]) || regions.holes[region] > 0) {
      // Keys at a cut, counterclockwise: the iso-line (0), forward along the loop (2), a spoke to
      // the centre (3), backward (4).
      ++stats.polygon_regions;
      if (n == 2) add_edge(vertex[0], 2, vertex[1], 2);
      if (n < 3) return;
      for (size_t a = 0; a < n; ++a) {
        kept_cut_[vertex[a]] = true;
        add_edge(vertex[a], 2, vertex[(a + 1) % n], 4);
      }
      // From six cuts on (and no hole inside), a centre joined to every other cut makes the
      // polygon a fan of quads (one triangle if n is odd) whose centre samples the region's
      // deepest place: a polygon alone spans across a tip (plane_holes' nose: 2.4% of the
      // diagonal from the input to the quads).
      if (n < 6 || regions.holes[region] > 0) return;
      int deepest = -1;
      double depth = -1;
      for (int v : regions.places[region]) {
        double d = std::numeric_limits<double>::max();
        for (size_t a = 0; a < n; ++a) d = std::min(d, (mesh_.point(VH(v)) - position_[vertex[a]]).sqrnorm());
        if (d > depth) depth = d, deepest = v;
      }
      if (deepest < 0) return;
      const int centre = add_vertex(mesh_.point(VH(deepest)), VertexType::center, region);
      for (size_t a = 0; a < n; a += 2) add_edge(vertex[a], 3, centre, int(a));
      return;
    }
    std::vector<GridMap> chart(loop.size());  // from face(opposite(loop[i]))'s chart to the first one's
    GridMap from_first;
    bool unrolled = true;
    for (size_t i = 0; i < loop.size(); ++i) {
      chart[i] = inverse(from_first);
      unrolled = unrolled && step_chart(loop[i], loop[(i + 1) % loop.size()], from_first);
    }
    const GridMap monodromy = from_first;
    struct Port {
      P2 p;
      int d;
    };
    std::vector<Port> ports;
    for (const auto& lc : cuts) {
      const Cut& c = cuts_[lc.cut];
      ports.push_back({apply(chart[lc.bh_index], c.point), apply_dir(chart[lc.bh_index], c.chart_dir)});
    }
    std::vector<bool> matched(n, false);
    std::vector<std::pair<size_t, size_t>> joins;
    auto crosses = [&](size_t a, size_t b) {  // chords (a, b), a < b, of the cyclic order
      for (const auto& [c, d] : joins)
        if ((a < c && c < b) != (a < d && d < b)) return true;
      return false;
    };
    for (size_t a = 0; a < n && unrolled; ++a)
      for (size_t b = a + 1; b < n && !matched[a]; ++b) {
        if (matched[b]) continue;
        for (int k = -1; k <= 1; ++k) {
          const GridMap m = power(monodromy, k);
          if (apply(m, ports[b].p) == ports[a].p + step(ports[a].d) &&
              apply_dir(m, ports[b].d) == ((ports[a].d + 2) & 3)) {
            if (crosses(a, b)) {
              ++stats.crossing_joins;
              break;
            }
            matched[a] = matched[b] = true;
            joins.push_back({a, b});
            add_edge(vertex[a], 1, vertex[b], 1);
            ++stats.through_edges;
            break;
          }
        }
      }
    // The part of the disk a cut lies in: the set of joins it lies strictly inside.
    std::map<std::vector<bool>, std::vector<size_t>> parts;
    for (size_t a = 0; a < n; ++a) {
      if (matched[a]) continue;
      std::vector<bool> inside;
      for (const auto& [c, d] : joins) inside.push_back(c < a && a < d);
      parts[inside].push_back(a);
    }
    std::vector<int> used;
    for (const auto& [key, part] : parts) {
      if (part.size() < 2) continue;  // a single iso-line ending: dropped with its spike
      if (part.size() == 2) {
        add_edge(vertex[part[0]], 1, vertex[part[1]], 1);
        continue;
      }
      Vec3 mean(0, 0, 0);
      for (size_t a : part) mean += cuts_[cuts[a].cut].position;
      mean /= double(part.size());
      int best = -1;
      for (int v : regions.places[region])
        if (std::find(used.begin(), used.end(), v) == used.end() &&
            (best < 0 || (mesh_.point(VH(v)) - mean).sqrnorm() < (mesh_.point(VH(best)) - mean).sqrnorm()))
          best = v;
      if (best >= 0) used.push_back(best);
      const int centre = add_vertex(best >= 0 ? mesh_.point(VH(best)) : mean, VertexType::center, region);
      for (size_t k = 0; k < part.size(); ++k) add_edge(vertex[part[k]], 1, centre, int(k));
    }
  }

  // The singular arcs of a boundary loop that also runs along the input border: each arc (a run of
  // halfedges of singular faces) goes from one border vertex to another through the cuts of the
  // iso-lines entering the region there. Joined by edges, arcs and the border stretches between
  // them bound the polygons that close the singular regions touching the border (a region that is
  // a disk gives one polygon); keys at a cut: the iso-line (0), forward (1), backward (2).
  void close_arcs(const std::vector<HH>& loop, const std::vector<std::vector<int>>& cuts_on, const Regions& regions) {
    const int n = int(loop.size());
    int start = 0;
    while (!mesh_.is_boundary(loop[start])) ++start;
    for (int k = 1; k <= n; ++k) {
      const int i0 = (start + k) % n;
      if (mesh_.is_boundary(loop[i0]) || !mesh_.is_boundary(loop[(i0 + n - 1) % n])) continue;
      int i1 = i0;
      while (!mesh_.is_boundary(loop[(i1 + 1) % n])) i1 = (i1 + 1) % n;
      const VH first = mesh_.from_vertex_handle(loop[i0]), last = mesh_.to_vertex_handle(loop[i1]);
      if (kept_face(mesh_.face_handle(loop[i0]))) {
        keep_run(loop, i0, i1, cuts_on);
        continue;
      }
      const int region = regions.of_face[mesh_.face_handle(loop[i0]).idx()];
      int from = chain_vertex_of_[first.idx()], from_key = fan_key(loop[i0]);
      for (int i = i0;; i = (i + 1) % n) {
        for (int c : cuts_on[loop[i].idx()]) {
          const int cut = arc_cut(c, region);
          add_edge(from, from_key, cut, 2);
          from = cut;
          from_key = 1;
        }
        if (i == i1) break;
      }
      const int to = chain_vertex_of_[last.idx()];
      if (from != to) add_edge(from, from_key, to, fan_key(mesh_.opposite_halfedge_handle(loop[i1])));
    }
  }

  // Faces are the loops of "turn left at each vertex"; then vertices that only relay an iso-line
  // through a singular region are dissolved, border cuts next to a grid point are merged into it.
  QuadMesh assemble(ExtractStats& stats) {
    std::vector<int> slot_of(halfedges_.size());
    for (auto& s : slots_) {
      std::stable_sort(s.begin(), s.end(), [](auto a, auto b) { return a.first < b.first; });
      for (int k = 0; k < int(s.size()); ++k) slot_of[s[k].second] = k;
    }
    auto next = [&](int h) {
      const auto& s = slots_[halfedges_[h].to];
      const int k = slot_of[halfedges_[h].twin];
      return s[(k + int(s.size()) - 1) % s.size()].second;
    };
    std::vector<std::vector<int>> faces;
    std::vector<bool> seen(halfedges_.size(), false);
    for (int h0 = 0; h0 < int(halfedges_.size()); ++h0) {
      if (seen[h0]) continue;
      std::vector<int> face;
      bool exterior = false;
      int h = h0;
      do {
        seen[h] = true;
        exterior = exterior || halfedges_[h].exterior;
        face.push_back(halfedges_[h].from);
        h = next(h);
      } while (h != h0 && face.size() <= halfedges_.size());
      if (!exterior) faces.push_back(face);
    }

    std::vector<int> target(position_.size());
    for (int v = 0; v < int(target.size()); ++v) {
      const bool relay = (type_[v] == VertexType::hole_cut && !kept_cut_[v]) ||
                         (type_[v] == VertexType::center && slots_[v].size() < 3);
      target[v] = relay ? -1 : v;
    }
    snap_border(target, stats);
    QuadMesh out;
    std::vector<int> index(position_.size(), -1);
    // Drops repeated vertices and spikes a-b-a, then splits a polygon that still visits a vertex
    // twice into two at that vertex (a face must be a simple loop for OpenSubdiv and OpenMesh).
    auto clean = [](std::vector<int>& f) {
      for (bool again = true; again;) {
        again = false;
        for (size_t i = 0; i < f.size() && f.size() > 1; ++i) {
          const size_t n = f.size(), j = (i + 1) % n, k = (i + 2) % n;
          if (f[i] == f[j]) {
            f.erase(f.begin() + j);
            again = true;
          } else if (n > 2 && f[i] == f[k]) {
            f.erase(f.begin() + std::max(j, k));
            f.erase(f.begin() + std::min(j, k));
            again = true;
          }
        }
      }
    };
    // The sides of the output's border loops as the faces walk them (the chains reversed; only
    // the border-on-grid retry uses them, below).
    std::set<std::pair<int, int>> border_sides;
    if (border_.on_grid)
      for (const auto& chain : border_chains_)
        for (size_t k = 0; k < chain.size(); ++k) {
          const int a = target[chain[(k + 1) % chain.size()].vertex], b = target[chain[k].vertex];
          if (a != b) border_sides.insert({a, b});
        }
    auto on_hole = [&](const std::vector<int>& loop) {  // every side of the loop is a border side
      for (size_t i = 0; i < loop.size(); ++i)
        if (!border_sides.count({loop[i], loop[(i + 1) % loop.size()]})) return false;
      return true;
    };
    std::vector<std::vector<int>> work;
    for (auto it = faces.rbegin(); it != faces.rend(); ++it) {
      std::vector<int> f;
      for (int v : *it)
        if (target[v] >= 0) f.push_back(target[v]);
      work.push_back(std::move(f));
    }
    while (!work.empty()) {
      std::vector<int> f = std::move(work.back());
      work.pop_back();
      clean(f);
      if (f.size() < 3) continue;
      size_t first = f.size(), second = f.size();
      for (size_t i = 0; i < f.size() && first == f.size(); ++i)
        for (size_t j = i + 1; j < f.size(); ++j)
          if (f[i] == f[j]) {
            first = i;
            second = j;
            break;
          }
      if (first < f.size()) {
        std::vector<int> a(f.begin() + first, f.begin() + second), b(f.begin() + second, f.end());
        b.insert(b.end(), f.begin(), f.begin() + first);
        // A face that reaches an input hole at one vertex only (a hole in a three-sided cell, at the
        // cell's corner: a quarter turn of holonomy around it) goes round the hole's whole chain
        // between its two visits. Split there, that piece would be a disk closing the hole, joined
        // to the rest at one vertex; split instead by the diagonal from the hole's last vertex to
        // the last vertex of the rest, so that both pieces have a corner at the vertex and the
        // hole stays a hole between them (g x1..xk g y1..ym: g x1..xk ym and xk g y1..ym). Only in
        // the retry that merges grid points into the border (border_.on_grid): before it, the
        // loop can be a chain vertex and a grid point a few 1e-6 apart (elephant_border_pinch.obj:
        // valid so, but with two vertices at one point).
        if (const bool hole_a = on_hole(a); border_.on_grid && hole_a != on_hole(b)) {
          std::vector<int>& hole = hole_a ? a : b;
          std::vector<int>& rest = hole_a ? b : a;
          if (const int hole_end = hole.back(); hole_end != rest.back()) {
            hole.push_back(rest.back());
            rest.insert(rest.begin(), hole_end);
            ++stats.hole_corner_splits;
          }
        }
        work.push_back(std::move(b));
        work.push_back(std::move(a));
        ++stats.split_faces;
        continue;
      }
      for (int& v : f) {
        if (index[v] < 0) {
          index[v] = int(out.points.size());
          out.points.push_back(position_[v]);
          output_region.push_back(cause(v));
          if (type_[v] == VertexType::border_cut || on_border_[v]) ++stats.border_vertices;
          if (type_[v] == VertexType::center) ++stats.singular_vertices;
        }
        v = index[v];
      }
      out.faces.push_back(std::move(f));
    }
    merge_short_edges(out, stats);
    frame_holes(out, stats);
    for (const auto& f : out.faces) ++stats.faces_by_size[int(f.size())];
    return out;
  }

  // Merges the ends of each edge shorter than 1e-3 h with an end on the border: an iso-line crossing
  // the border, or a region's boundary, right at a border vertex made there (where the
  // parameterization is integer on the border). A face with such a side has a corner too many (a
  // quad with a zero-length side is a triangle, with corners of 0 and 180 degrees). Merged only
  // when the mesh stays a manifold: the faces holding both ends hold them as that edge (a triangle
  // there, a sliver, goes), the two ends have no other vertex of their faces in common, and two
  // border vertices merge only along a border edge. The border end keeps its position. (Inside,
  // such an edge joins a vertex made for a singular region to a grid point: merging would change
  // the valences the field prescribes there.)
  void merge_short_edges(QuadMesh& out, ExtractStats& stats) {
    const double shortest = 1e-3 * param_.edge_length;
    std::vector<std::vector<int>> faces_of(out.points.size());
    for (int f = 0; f < int(out.faces.size()); ++f)
      for (int v : out.faces[f]) faces_of[v].push_back(f);
    auto has_edge = [&](int a, int b) {  // a directed edge a -> b in some face
      for (int f : faces_of[a]) {
        const auto& p = out.faces[f];
        const size_t i = std::find(p.begin(), p.end(), a) - p.begin();
        if (p[(i + 1) % p.size()] == b) return true;
      }
      return false;
    };
    auto border = [&](int v) {
      for (int f : faces_of[v]) {
        const auto& p = out.faces[f];
        const size_t n = p.size(), i = std::find(p.begin(), p.end(), v) - p.begin();
        if (!has_edge(p[(i + 1) % n], v) || !has_edge(v, p[(i + n - 1) % n])) return true;
      }
      return false;
    };
    auto holds = [&](int f, int v) { return std::find(out.faces[f].begin(), out.faces[f].end(), v) != out.faces[f].end(); };
    auto mergeable = [&](int a, int b) {
      std::set<int> shared, ring_a;
      for (int f : faces_of[a]) {
        if (!holds(f, b)) {
          ring_a.insert(out.faces[f].begin(), out.faces[f].end());
          continue;
        }
        const auto& p = out.faces[f];
        const size_t n = p.size(), i = std::find(p.begin(), p.end(), a) - p.begin();
        if (p[(i + 1) % n] != b && p[(i + n - 1) % n] != b) return false;
        shared.insert(p.begin(), p.end());
      }
      for (int f : faces_of[b])
        if (!holds(f, a))
          for (int v : out.faces[f])
            if (v != b && ring_a.count(v) && !shared.count(v)) return false;
      const bool border_edge = !has_edge(a, b) || !has_edge(b, a);
      return border_edge || border(a) != border(b);
    };
    for (int f = 0; f < int(out.faces.size()); ++f)
      for (size_t i = 0; i < out.faces[f].size(); ++i) {
        int a = out.faces[f][i], b = out.faces[f][(i + 1) % out.faces[f].size()];
        if ((out.points[a] - out.points[b]).norm() >= shortest || !mergeable(a, b)) continue;
        if (border(b) && !border(a)) std::swap(a, b);
        for (int g : std::vector<int>(faces_of[b])) {
          auto& p = out.faces[g];
          if (holds(g, a) && p.size() == 3) {  // a sliver: gone, its two other sides become one
            for (int v : p)
              if (v != b) faces_of[v].erase(std::find(faces_of[v].begin(), faces_of[v].end(), g));
            p.clear();
          } else if (holds(g, a)) {
            p.erase(std::find(p.begin(), p.end(), b));
          } else {
            std::replace(p.begin(), p.end(), b, a);
            faces_of[a].push_back(g);
          }
        }
        faces_of[b].clear();
        ++stats.merged_short_edges;
        i = size_t(-1);  // the face changed: look at it again from its start
      }
    std::erase_if(out.faces, [](const std::vector<int>& p) { return p.empty(); });
    // Drop the merged vertices, and those only slivers held.
    std::vector<int> index(out.points.size(), -1);
    std::vector<Vec3> points;
    std::vector<int> region;
    std::vector<bool> used(out.points.size(), false);
    for (const auto& p : out.faces)
      for (int v : p) used[v] = true;
    for (size_t v = 0; v < out.points.size(); ++v)
      if (used[v]) {
        index[v] = int(points.size());
        points.push_back(out.points[v]);
        region.push_back(output_region[v]);
      }
    for (auto& p : out.faces)
      for (int& v : p) v = index[v];
    out.points = std::move(points);
    output_region = std::move(region);
  }

  // Keeps as a hole each input border loop nothing reached (a hole smaller than a cell, or one a
  // singular region surrounds): the output face around it (winding around its centre seen along
  // its normal; the nearest such face) is replaced by the ring of faces joining each edge of that
  // face to the hole, through min(face size, hole size) of the hole's vertices spread along it
  // and matched to the face's corners in order (the rotation nearest in space). So a quad around
  // a small hole becomes four quads, and each such loop stays a border of the output.
  void frame_holes(QuadMesh& out, ExtractStats& stats) {
    for (const auto& loop : ring_holes_) {
      std::vector<Vec3> hole;
      Vec3 centre(0, 0, 0), normal(0, 0, 0);
      for (HH bh : loop) {
        hole.push_back(mesh_.point(mesh_.to_vertex_handle(bh)));
        centre += hole.back();
        normal += mesh_.calc_face_normal(mesh_.face_handle(mesh_.opposite_halfedge_handle(bh)));
      }
      centre /= double(hole.size());
      const Vec3 axis = std::abs(normal[0]) < std::abs(normal[1]) ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
      const Vec3 t1 = OpenMesh::cross(normal, axis).normalize(), t2 = OpenMesh::cross(normal.normalized(), t1);
      auto winding = [&](const std::vector<int>& f) {
        double turn = 0;
        for (size_t i = 0; i < f.size(); ++i) {
          const Vec3 a = out.points[f[i]] - centre, b = out.points[f[(i + 1) % f.size()]] - centre;
          turn += std::atan2(a.dot(t1) * b.dot(t2) - a.dot(t2) * b.dot(t1), a.dot(t1) * b.dot(t1) + a.dot(t2) * b.dot(t2));
        }
        return turn / (2 * M_PI);
      };
      auto distance = [&](const std::vector<int>& f) {
        double d = 0;
        for (int v : f) d += (out.points[v] - centre).norm();
        return d / double(f.size());
      };
      int best = -1;
      // The winding (an atan2 per side) only for the faces nearer than the best so far.
      double best_distance = 0;
      for (int f = 0; f < int(out.faces.size()); ++f) {
        const double d = distance(out.faces[f]);
        if ((best < 0 || d < best_distance) && winding(out.faces[f]) > 0.5) {
          best = f;
          best_distance = d;
        }
      }
      if (best < 0) {
        ++stats.lost_borders;
        continue;
      }
      ++stats.small_holes;
      const std::vector<int> face = out.faces[best];
      const int n = int(face.size()), m = int(hole.size());
      // Each corner takes the hole vertex in its direction from the centre, kept if that goes once
      // around the hole in order; else min(n, m) hole vertices spread evenly, matched to the
      // corners in order with the rotation nearest in space.
      auto angle = [&](const Vec3& p) { return std::atan2((p - centre).dot(t2), (p - centre).dot(t1)); };
      std::vector<int> pick(n), chosen, matched(n);
      for (int i = 0; i < n; ++i) {
        auto gap = [&](int j) { return std::abs(std::remainder(angle(out.points[face[i]]) - angle(hole[j]), 2 * M_PI)); };
        for (int j = 1; j < m; ++j)
          if (gap(j) < gap(pick[i])) pick[i] = j;
      }
      chosen = pick;
      std::sort(chosen.begin(), chosen.end());
      chosen.erase(std::unique(chosen.begin(), chosen.end()), chosen.end());
      int k = int(chosen.size()), turns = 0;
      for (int i = 0; i < n; ++i)
        matched[i] = int(std::lower_bound(chosen.begin(), chosen.end(), pick[i]) - chosen.begin());
      bool ordered = k >= 3;
      for (int i = 0; i < n; ++i) {
        const int step = (matched[(i + 1) % n] - matched[i] + k) % k;
        ordered = ordered && step <= 1;
        turns += step;
      }
      if (!ordered || turns != k) {
        k = std::min(n, m);
        chosen.assign(k, 0);
        for (int j = 0; j < k; ++j) chosen[j] = j * m / k;
        double least = 0;
        for (int s = 0; s < k; ++s) {
          double cost = 0;
          for (int i = 0; i < n; ++i) cost += (out.points[face[i]] - hole[chosen[(i * k / n + s) % k]]).sqrnorm();
          if (s > 0 && cost >= least) continue;
          least = cost;
          for (int i = 0; i < n; ++i) matched[i] = (i * k / n + s) % k;
        }
      }
      std::vector<int> ring(k);
      for (int j = 0; j < k; ++j) {
        ring[j] = int(out.points.size());
        out.points.push_back(hole[chosen[j]]);
        output_region.push_back(-1);
        ++stats.border_vertices;
      }
      for (int i = 0; i < n; ++i) {
        const int a = matched[i], b = matched[(i + 1) % n];
        std::vector<int> f{face[i], face[(i + 1) % n], ring[b]};
        if (a != b) f.push_back(ring[a]);
        if (i == 0) out.faces[best] = std::move(f);
        else out.faces.push_back(std::move(f));
      }
    }
  }

  std::vector<bool> on_border_;

 public:
  std::vector<int> output_region;          // per output vertex: the singular region it was made for or next to, else -1
  // Border chain vertices at which a grid point lies (merged or not), plus input border edges lying
  // on an iso-line: where BorderMode::on_grid may change the output.
  int border_on_grid_candidates = 0;
  // Border corners left out because the map runs the border straight through them: where
  // BorderMode::keep_straight_corners may change the output.
  int straight_corners_dropped = 0;
  std::vector<int> region_singularities_;  // per region: field singularities inside

 private:
  // The region a vertex belongs to (centres, kept cuts) or whose boundary one of its iso-lines
  // reaches (grid vertices), else -1.
  int cause(int v) const {
    if (v >= int(traces_.size())) return v < int(region_of_vertex_.size()) ? region_of_vertex_[v] : -1;
    for (const TraceEnd& e : traces_[v])
      if (e.kind == TraceEnd::crossing && cuts_[e.cut].vertex >= 0 && cuts_[e.cut].vertex < int(region_of_vertex_.size()) &&
          region_of_vertex_[cuts_[e.cut].vertex] >= 0)
        return region_of_vertex_[cuts_[e.cut].vertex];
    return -1;
  }

  // A border cut less than 0.3 grid units from its grid point is merged into it, and so are the
  // corners between two cuts merged into the same grid point: a run of the chain. An input vertex
  // of the chain at which a grid point lies (ChainVertex::grid) is that grid point, corner or not:
  // kept apart, the two are one point of the surface with two fans (a border fan at the chain
  // vertex, and the grid point's cells around it), a pinch. A grid point
  // takes one run only (two would pinch the border there or join two borders), and a run leaves
  // at least three vertices to its chain (the loop stays a hole). The grid point moves to the
  // nearest of the merged vertices.
  void snap_border(std::vector<int>& target, ExtractStats& stats) {
    on_border_.assign(position_.size(), false);
    std::vector<bool> claimed(position_.size(), false);
    std::vector<std::vector<Vec3>> candidates(position_.size());
    for (const auto& chain : border_chains_) {
      const size_t n = chain.size();
      auto snapped = [&](size_t k) {
        const int c = chain[k % n].cut;
        if (c < 0) return chain[k % n].grid;
        return cuts_[c].distance < kSnap ? cuts_[c].grid_vertex : -1;
      };
      // A position that is a corner and not at a grid point: the runs of one grid point pass it.
      auto corner = [&](size_t k) { return chain[k % n].corner && chain[k % n].grid < 0; };
      // The next position that is no such corner.
      auto step = [&](size_t k) {
        do k = (k + 1) % n;
        while (corner(k));
        return k;
      };
      for (size_t k = 0; k < n; ++k) {
        const int g = snapped(k);
        if (g < 0 || claimed[g] || !starts_run(k, n, corner, snapped)) continue;
        size_t length = 1, j = k;
        for (size_t q = step(j); q != k && snapped(q) == g; q = step(j)) {
          length += (q + n - j) % n;
          j = q;
        }
        if (n - length + 1 < 3) continue;
        claimed[g] = true;
        for (size_t i = 0; i < length; ++i) {
          stats.grid_point_chain_vertices += chain[(k + i) % n].grid >= 0;
          target[chain[(k + i) % n].vertex] = g;
          candidates[g].push_back(position_[chain[(k + i) % n].vertex]);
        }
      }
    }
    for (size_t v = 0; v < candidates.size(); ++v) {
      if (candidates[v].empty()) continue;
      const Vec3 p = position_[v];
      position_[v] = *std::min_element(candidates[v].begin(), candidates[v].end(),
                                       [&](const Vec3& a, const Vec3& b) { return (a - p).sqrnorm() < (b - p).sqrnorm(); });
      on_border_[v] = true;
    }
  }
};

}  // namespace

namespace {

struct Shape {
  int euler = 0, borders = 0, components = 0;
  bool operator==(const Shape&) const = default;
};

struct Validation {
  Shape shape;
  int nonmanifold_edges = 0;
  std::vector<int> bad_vertices;  // on a non-manifold edge, or whose faces form more than one fan
  bool matches(const Shape& input) const { return bad_vertices.empty() && shape == input; }
};

// The checks of `v` that fail against `input`, with their counts and the first bad vertex's
// position, for the report (ExtractStats::failure); "" when none does.
std::string describe_failure(const Validation& v, const Shape& input, const QuadMesh& q) {
  std::vector<std::string> parts;
  if (q.faces.empty()) parts.push_back("no faces");
  auto in_out = [&](const char* what, int a, int b) {
    if (a != b) parts.push_back(std::string(what) + " " + std::to_string(a) + " -> " + std::to_string(b));
  };
  if (!v.bad_vertices.empty()) {
    const Vec3 p = q.points[v.bad_vertices.front()];
    std::ostringstream where;
    where << std::setprecision(6) << "(" << p[0] << ", " << p[1] << ", " << p[2] << ")";
    parts.push_back(std::to_string(v.nonmanifold_edges) + " non-manifold edges, " +
                    std::to_string(v.bad_vertices.size()) + " non-manifold vertices, the first at " + where.str());
  }
  in_out("chi", input.euler, v.shape.euler);
  in_out("border loops", input.borders, v.shape.borders);
  in_out("components", input.components, v.shape.components);
  std::string s;
  for (const std::string& x : parts) s += (s.empty() ? "" : "; ") + x;
  return s;
}

Shape input_shape(const TriMesh& mesh) {
  const Topology t = compute_topology(mesh);
  Shape s;
  for (const Component& c : t.components) {
    s.euler += c.euler;
    s.borders += c.borders;
  }
  s.components = int(t.components.size());
  return s;
}

// Euler characteristic, border loops, components and manifoldness of a polygon mesh: each
// undirected edge in at most two faces and each directed edge in at most one (consistent
// orientation); around each vertex the corners (previous, next neighbour) link into a single fan.
// Sorted arrays instead of maps: it runs after every extraction (b9_multicomponent at 5000 quads:
// 353 times).
Validation validate(const QuadMesh& q) {
  Validation r;
  const int nv = int(q.points.size());
  // The directed edges with their multiplicity, sorted.
  std::vector<std::pair<int, int>> all;
  for (const auto& f : q.faces)
    for (size_t i = 0; i < f.size(); ++i) all.push_back({f[i], f[(i + 1) % f.size()]});
  std::sort(all.begin(), all.end());
  std::vector<std::pair<std::pair<int, int>, int>> directed;
  for (const auto& e : all)
    if (!directed.empty() && directed.back().first == e) ++directed.back().second;
    else directed.push_back({e, 1});
  auto count_of = [&](int a, int b) {
    const auto it = std::lower_bound(directed.begin(), directed.end(), std::pair(std::pair(a, b), 0));
    return it != directed.end() && it->first == std::pair(a, b) ? it->second : 0;
  };
  std::vector<bool> bad(nv, false), used(nv, false);
  std::vector<int> border_next(nv, -1);  // along the directed edges without a twin
  int edges = 0;
  for (const auto& [e, count] : directed) {
    const int twin = count_of(e.second, e.first);
    if (e.first < e.second || twin == 0) ++edges;
    if (count > 1 || twin > 1) {
      ++r.nonmanifold_edges;
      bad[e.first] = bad[e.second] = true;
    }
    if (twin == 0) border_next[e.first] = e.second;
  }
  // Fans: per vertex, union-find over its neighbours joined by each corner.
  std::vector<int> first(nv + 1, 0);
  for (const auto& f : q.faces)
    for (int x : f) {
      ++first[x + 1];
      used[x] = true;
    }
  std::partial_sum(first.begin(), first.end(), first.begin());
  std::vector<std::pair<int, int>> corners(first[nv]);
  std::vector<int> fill(first.begin(), first.end() - 1);
  for (const auto& f : q.faces)
    for (size_t i = 0; i < f.size(); ++i) {
      const size_t n = f.size();
      corners[fill[f[i]]++] = {f[(i + n - 1) % n], f[(i + 1) % n]};
    }
  std::vector<int> ids;
  UnionFind fan;
  for (int v = 0; v < nv; ++v) {
    ids.clear();
    for (int k = first[v]; k < first[v + 1]; ++k) {
      ids.push_back(corners[k].first);
      ids.push_back(corners[k].second);
    }
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
    fan.reset(ids.size());
    auto index = [&](int x) { return int(std::lower_bound(ids.begin(), ids.end(), x) - ids.begin()); };
    int roots = int(ids.size());
    for (int k = first[v]; k < first[v + 1]; ++k)
      if (fan.unite(index(corners[k].first), index(corners[k].second))) --roots;
    if (roots > 1) bad[v] = true;
  }
  for (int v = 0; v < nv; ++v)
    if (bad[v]) r.bad_vertices.push_back(v);
  r.shape.euler = int(std::count(used.begin(), used.end(), true)) - edges + int(q.faces.size());
  // Border loops: each border edge followed by the one leaving its end.
  std::vector<bool> seen(nv, false);
  for (int a = 0; a < nv; ++a) {
    if (border_next[a] < 0 || seen[a]) continue;
    ++r.shape.borders;
    for (int x = a; x >= 0 && !seen[x]; x = border_next[x]) seen[x] = true;
  }
  UnionFind component(nv);
  for (const auto& f : q.faces)
    for (int x : f) component.unite(x, f[0]);
  for (int v = 0; v < nv; ++v) r.shape.components += used[v] && component.find(v) == v;
  return r;
}

// The input with the stars of some cones refined, and its parameterization (see refine_cone_stars).
struct ConeRefinement {
  TriMesh mesh;
  Parameterization param;
  int cones = 0;    // cones whose star was refined (0: use the input as it is)
  int wrapped = 0;  // interior cones whose star's (u, v) angle is not (4 - k) quarter turns
};

// How often the star of cone c must be halved about c so that it holds no integer point but c:
// the smallest k such that every face of the star, shrunk about c by 2^-k in its own chart, holds
// none (closed triangles, 1e-6 units of slack). 0 when c is not on an integer point in every face
// (PGP: no grid point to keep) or is a corner of a face touching another cone (a refined star would
// separate the two regions, and the iso-line joining the cones would be traced from neither).
int cone_level(const TriMesh& mesh, const Parameterization& param, VH c, const std::vector<bool>& is_cone) {
  constexpr int kMaxLevel = 20;
  int level = 0;
  for (auto h : mesh.vih_range(c)) {
    if (mesh.is_boundary(h)) continue;
    const HH h1 = mesh.next_halfedge_handle(h), h2 = mesh.next_halfedge_handle(h1);
    if (is_cone[mesh.to_vertex_handle(h1).idx()] || is_cone[mesh.to_vertex_handle(h2).idx()]) return 0;
    const UV a = param.halfedge_uv[h.idx()], b = param.halfedge_uv[h1.idx()], d = param.halfedge_uv[h2.idx()];
    if (a.u != std::round(a.u) || a.v != std::round(a.v) || !std::isfinite(b.u + b.v + d.u + d.v)) return 0;
    auto holds_lattice_point = [&](double s) {
      const P2 p[3] = {{a.u, a.v}, {a.u + s * (b.u - a.u), a.v + s * (b.v - a.v)},
                       {a.u + s * (d.u - a.u), a.v + s * (d.v - a.v)}};
      auto cross = [](P2 x, P2 y, P2 q) { return (y.u - x.u) * (q.v - x.v) - (y.v - x.v) * (q.u - x.u); };
      const double total = cross(p[0], p[1], p[2]);
      if (total == 0) return false;
      for (double u = std::ceil(std::min({p[0].u, p[1].u, p[2].u}) - 1e-6);
           u <= std::max({p[0].u, p[1].u, p[2].u}) + 1e-6; ++u)
        for (double v = std::ceil(std::min({p[0].v, p[1].v, p[2].v}) - 1e-6);
             v <= std::max({p[0].v, p[1].v, p[2].v}) + 1e-6; ++v) {
          if (u == a.u && v == a.v) continue;
          bool in = true;
          for (int i = 0; i < 3 && in; ++i) {
            const P2 x = p[i], y = p[(i + 1) % 3];
            in = cross(x, y, {u, v}) * (total > 0 ? 1 : -1) >= -1e-6 * std::hypot(y.u - x.u, y.v - x.v);
          }
          if (in) return true;
        }
      return false;
    };
    while (level < kMaxLevel && holds_lattice_point(std::ldexp(1.0, -level))) ++level;
  }
  return level;
}

Transition inverse_transition(const Transition& t) {
  const GridMap m = inverse(GridMap{t.r & 3, {double(t.t[0]), double(t.t[1])}});
  return {m.r, {int(m.t.u), int(m.t.v)}};
}

// A cone of the integer-grid map sits on a grid point, but its star is singular (the charts around
// it do not compose to the identity) and the extractor keeps no grid point inside singular faces:
// where the star reaches past a neighbouring grid point, the iso-lines of that point meet the
// cone's at the region's one vertex, or end in odd faces, and extra valence-3/5 vertices appear
// next to the cone. So each such star is refined about the cone: the spokes are split at
// 2^-1 .. 2^-k of their length and each star face becomes the small face at the cone plus k rings
// of two triangles (the map is linear in a face, so the refined faces carry it exactly; the new
// edges inside a face have the identity transition, the halves of a spoke keep its transition).
// Only the small faces at the cone stay singular; the rest are ordinary faces, checked by the
// extractor like any other.
ConeRefinement refine_cone_stars(const TriMesh& mesh, const Parameterization& param,
                                 const std::vector<Singularity>& singularities) {
  ConeRefinement r;
  std::vector<bool> is_cone(mesh.n_vertices(), false);
  std::vector<int> numerator(mesh.n_vertices(), 0);
  for (const Singularity& s : singularities)
    if (s.vertex >= 0 && s.vertex < int(mesh.n_vertices()) && s.numerator != 0) {
      is_cone[s.vertex] = true;
      numerator[s.vertex] = s.numerator;
    }
  std::vector<int> level(mesh.n_vertices(), 0);
  for (auto v : mesh.vertices())
    if (is_cone[v.idx()]) {
      r.cones += (level[v.idx()] = cone_level(mesh, param, v, is_cone)) > 0;
      r.wrapped += !mesh.is_boundary(v) && std::abs(cone_angle(mesh, param, v) - 90.0 * (4 - numerator[v.idx()])) > 45;
    }
  if (r.cones == 0) return r;
  for (auto v : mesh.vertices()) r.mesh.add_vertex(mesh.point(v));
  std::map<std::pair<int, int>, VH> spoke_point;  // (edge, j) -> the point at 2^-j of the spoke from the cone
  std::vector<int> original;                      // per new face: the face it lies in
  std::vector<std::array<std::pair<VH, UV>, 3>> corners;
  std::vector<bool> singular;
  for (auto f : mesh.faces()) {
    HH h0 = mesh.halfedge_handle(f);
    for (int k = 0; k < 3 && level[mesh.to_vertex_handle(h0).idx()] == 0; ++k) h0 = mesh.next_halfedge_handle(h0);
    const HH h1 = mesh.next_halfedge_handle(h0), h2 = mesh.next_halfedge_handle(h1);
    const VH c = mesh.to_vertex_handle(h0);
    const int k = level[c.idx()];
    auto corner = [&](HH h) { return std::pair(mesh.to_vertex_handle(h), param.halfedge_uv[h.idx()]); };
    auto emit = [&](std::pair<VH, UV> x, std::pair<VH, UV> y, std::pair<VH, UV> z, bool s) {
      original.push_back(f.idx());
      corners.push_back({x, y, z});
      singular.push_back(s);
    };
    if (k == 0) {
      emit(corner(h0), corner(h1), corner(h2), param.singular[f.idx()]);
      continue;
    }
    // Point j (0 = the far end w) of the spoke from c along halfedge `spoke`'s edge.
    auto on_spoke = [&](HH far, OpenMesh::EdgeHandle spoke, int j) {
      const auto [w, wuv] = corner(far);
      if (j == 0) return std::pair(w, wuv);
      const UV cuv = param.halfedge_uv[h0.idx()];
      const double s = std::ldexp(1.0, -j);
      auto [it, made] = spoke_point.try_emplace({spoke.idx(), j}, VH());
      if (made) it->second = r.mesh.add_vertex(mesh.point(c) + (mesh.point(w) - mesh.point(c)) * s);
      return std::pair(it->second, UV{cuv.u + s * (wuv.u - cuv.u), cuv.v + s * (wuv.v - cuv.v)});
    };
    const auto e1 = mesh.edge_handle(h1), e2 = mesh.edge_handle(h0);
    emit(corner(h0), on_spoke(h1, e1, k), on_spoke(h2, e2, k), true);
    for (int j = 1; j <= k; ++j) {
      emit(on_spoke(h1, e1, j), on_spoke(h1, e1, j - 1), on_spoke(h2, e2, j - 1), false);
      emit(on_spoke(h1, e1, j), on_spoke(h2, e2, j - 1), on_spoke(h2, e2, j), false);
    }
  }
  for (size_t i = 0; i < corners.size(); ++i) {
    const FH f = r.mesh.add_face(corners[i][0].first, corners[i][1].first, corners[i][2].first);
    if (!f.is_valid()) return ConeRefinement{};  // cannot happen on a manifold input: keep the input
  }
  r.param.halfedge_uv.assign(r.mesh.n_halfedges(), UV{});
  r.param.transition.assign(r.mesh.n_edges(), Transition{});
  r.param.singular = singular;
  r.param.edge_length = param.edge_length;
  for (auto f : r.mesh.faces())
    for (auto h : r.mesh.fh_range(f))
      for (const auto& [v, uv] : corners[f.idx()])
        if (v == r.mesh.to_vertex_handle(h)) r.param.halfedge_uv[h.idx()] = uv;
  for (auto e : r.mesh.edges()) {
    const FH a = r.mesh.face_handle(r.mesh.halfedge_handle(e, 0)), b = r.mesh.face_handle(r.mesh.halfedge_handle(e, 1));
    if (!a.is_valid() || !b.is_valid() || original[a.idx()] == original[b.idx()]) continue;
    for (auto h : mesh.fh_range(FH(original[a.idx()]))) {
      if (mesh.face_handle(mesh.opposite_halfedge_handle(h)).idx() != original[b.idx()]) continue;
      const auto oe = mesh.edge_handle(h);
      const Transition& t = param.transition[oe.idx()];
      r.param.transition[e.idx()] = h == mesh.halfedge_handle(oe, 0) ? t : inverse_transition(t);
    }
  }
  return r;
}

// One extraction with its validation and figures (see extract_on).
struct Attempt {
  QuadMesh out;
  ExtractStats stats;
  Validation validation;
  std::vector<int> region;  // per output vertex: the singular region it was made for or next to, else -1
  int regions = 0;
  int border_on_grid_candidates = 0;
};

// Extracts with the given fallback state, validates against `input` and fills the figures; the
// re-quadrangulation pass runs on a valid output when no region keeps the input's faces.
Attempt extract_attempt(const TriMesh& mesh, const Parameterization& param, const ExtractOptions& options,
                        const Shape& input, const std::vector<bool>& polygon_regions, KeepInput keep,
                        BorderMode border, const std::vector<bool>& forced = {}) {
  Attempt a;
  ExtractStats& s = a.stats;
  Extractor extractor(mesh, param, options, polygon_regions, keep, border, forced);
  a.out = extractor.run(s);
  a.validation = validate(a.out);
  a.region = extractor.output_region;
  // Not where regions keep the input's faces: its patches would pair their triangles into quads
  // across the region (vertices dropped, folds), and those faces are exact as they are.
  if (options.quadrangulate && keep == KeepInput::none && a.validation.matches(input)) {
    // Local re-quadrangulation keeps a manifold with the same chi by construction; checked anyway.
    QuadMesh improved = a.out;
    QuadrangulateStats qs;
    const std::vector<int> index = improve_quads(improved, &qs);
    const Validation w = validate(improved);
    if (w.matches(input)) {
      std::vector<int> moved(improved.points.size(), -1);
      for (size_t x = 0; x < a.region.size(); ++x)  // vertices made by the pass (past the old ones) have none
        if (index[x] >= 0) moved[index[x]] = a.region[x];
      a.region = std::move(moved);
      a.out = std::move(improved);
      a.validation = w;
      s.faces_by_size.clear();
      for (const auto& f : a.out.faces) ++s.faces_by_size[int(f.size())];
      s.requadrangulated_patches = qs.patches;
      s.paired_odd_faces = qs.paired_odd_faces;
      s.split_polygons = qs.split_polygons;
    }
  }
  const Validation& v = a.validation;
  s.input_euler = input.euler;
  s.output_euler = v.shape.euler;
  s.nonmanifold_edges = v.nonmanifold_edges;
  s.nonmanifold_vertices = int(v.bad_vertices.size());
  s.valid = v.matches(input);
  s.failure = describe_failure(v, input, a.out);
  a.regions = int(extractor.region_singularities_.size());
  a.border_on_grid_candidates = extractor.border_on_grid_candidates;
  s.straight_border_corners = extractor.straight_corners_dropped;
  std::map<int, int> valence;  // faces per vertex (the valence of an interior vertex)
  for (const auto& f : a.out.faces)
    for (int x : f) ++valence[x];
  for (const auto& [x, count] : valence) {
    if (count == 4 || a.region[x] < 0) continue;
    ++(extractor.region_singularities_[a.region[x]] > 0 ? s.singularity_irregular : s.dislocation_irregular);
  }
  return a;
}

int quad_count(const QuadMesh& q) {
  return int(std::count_if(q.faces.begin(), q.faces.end(), [](const auto& f) { return f.size() == 4; }));
}

// The two halves of a set of faces: by components (the first half of the components it touches,
// in their order) when it touches several, else by the median of the face centroids along the
// longest side of their bounding box (ties by face number). Deterministic.
std::pair<std::vector<int>, std::vector<int>> halves(const TriMesh& mesh, const Topology& topology,
                                                     const std::vector<int>& faces) {
  std::vector<int> components;
  for (int f : faces) components.push_back(topology.face_component[f]);
  std::sort(components.begin(), components.end());
  components.erase(std::unique(components.begin(), components.end()), components.end());
  std::pair<std::vector<int>, std::vector<int>> h;
  if (components.size() > 1) {
    const int last_of_first = components[components.size() / 2 - 1];
    for (int f : faces) (topology.face_component[f] <= last_of_first ? h.first : h.second).push_back(f);
    return h;
  }
  Vec3 lo(std::numeric_limits<double>::max()), hi(-std::numeric_limits<double>::max());
  std::vector<std::pair<Vec3, int>> at;
  for (int f : faces) {
    at.push_back({mesh.calc_face_centroid(FH(f)), f});
    lo.minimize(at.back().first);
    hi.maximize(at.back().first);
  }
  const Vec3 size = hi - lo;
  const int axis = size[0] >= size[1] && size[0] >= size[2] ? 0 : size[1] >= size[2] ? 1 : 2;
  std::sort(at.begin(), at.end(), [&](const auto& x, const auto& y) {
    return x.first[axis] != y.first[axis] ? x.first[axis] < y.first[axis] : x.second < y.second;
  });
  for (size_t k = 0; k < at.size(); ++k) (k < at.size() / 2 ? h.first : h.second).push_back(at[k].second);
  return h;
}

constexpr size_t kSmallestKeptBlock = 24;  // faces: a block of kept faces is not halved below this
constexpr int kMaxKeepSearch = 128;        // extractions of the search for the faces to keep

// When neither attempt 3 nor the input's faces in every region gives a mesh with quads (the grid
// piece of a surface of genus > 0 is never a disk: attempt 4 swallows it), the input faces to keep
// are searched by halving, with validation as the test: starting from every face kept (the input
// itself: valid), a block of kept faces is replaced by one of its halves (the other released to
// the map, the regions that are not disks keeping the input's faces as in attempt 3) when that
// validates, else both halves are kept and searched later (breadth first); blocks of
// kSmallestKeptBlock faces or less stay. So the input's faces stay only around the places the map
// cannot cover (a handle inside a cell, a component that comes apart), the rest is the map's
// quads. Every accepted step validated, so the result is valid whatever the map. At most
// kMaxKeepSearch extractions (boot at 5000 quads: 22, at 2000: 81); the last valid one is
// returned, or nothing if none validated.
std::optional<Attempt> search_kept_faces(const TriMesh& mesh, const Parameterization& param,
                                         const ExtractOptions& options, const Shape& input,
                                         const std::vector<bool>& polygon_regions, BorderMode border) {
  const Topology topology = compute_topology(mesh);
  std::vector<bool> forced(mesh.n_faces(), true);
  std::optional<Attempt> best;
  // Breadth first, so that when the extractions run out every block has been halved about as often.
  std::deque<std::vector<int>> blocks;
  blocks.emplace_back(mesh.n_faces());
  std::iota(blocks.front().begin(), blocks.front().end(), 0);
  int budget = kMaxKeepSearch;
  // The two halves of a block are independent extractions: with two hardware threads the second
  // runs on another thread beside the first, and is used only where the serial search would have
  // run it (the first did not validate, budget left), so the result does not depend on the
  // threads. It saves the wait where the first half fails, about half of the steps (boot's first
  // search at 5000 quads: 54 extractions in 34 steps, so 34 waits instead of 54), at the cost of a
  // discarded extraction where the first validates (14 more extractions there).
  const bool beside = std::thread::hardware_concurrency() >= 2;
  auto attempt_keeping = [&](const std::vector<bool>& kept_faces) {
    return extract_attempt(mesh, param, options, input, polygon_regions, KeepInput::non_disks, border, kept_faces);
  };
  while (!blocks.empty() && budget > 0) {
    const std::vector<int> block = std::move(blocks.front());
    blocks.pop_front();
    if (block.size() <= kSmallestKeptBlock) continue;
    auto [first, second] = halves(mesh, topology, block);
    // Keeping one half: the other released to the map.
    std::vector<bool> keeping_first = forced, keeping_second = forced;
    for (int f : second) keeping_first[f] = false;
    for (int f : first) keeping_second[f] = false;
    std::optional<Attempt> a, b;
    std::exception_ptr b_failed;
    {
      std::optional<std::jthread> other;
      if (beside && budget >= 2) other.emplace([&] {
        try {
          b = attempt_keeping(keeping_second);
        } catch (...) {
          b_failed = std::current_exception();
        }
      });
      a = attempt_keeping(keeping_first);
    }
    --budget;
    if (a->stats.valid) {
      best = std::move(a);
      forced = std::move(keeping_first);
      blocks.push_back(std::move(first));
      continue;
    }
    if (budget > 0) {
      --budget;
      if (b_failed) std::rethrow_exception(b_failed);
      if (!b) b = attempt_keeping(keeping_second);
      if (b->stats.valid) {
        best = std::move(b);
        forced = std::move(keeping_second);
        blocks.push_back(std::move(second));
        continue;
      }
    }
    blocks.push_back(std::move(first));
    blocks.push_back(std::move(second));
  }
  return best;
}

// Extraction with validation and the fallbacks (see extract_quads).
QuadMesh extract_on(const TriMesh& mesh, const Parameterization& param, const ExtractOptions& options,
                    ExtractStats* stats) {
  const Shape input = input_shape(mesh);
  std::vector<bool> polygon_regions;
  // Attempt 0: joins and fans everywhere; 1: polygons in the regions next to failing vertices
  // (or everywhere if none is to blame); 2: polygons everywhere; 3: polygons in the disks, the
  // input's own faces in the regions that are not disks (around handles: a disk there changes the
  // genus); 4: the input's faces in every region (the topology is the input's whatever the map),
  // then the search for fewer faces to keep (search_kept_faces), kept when it has more quads.
  // When attempt 0 fails it is redone first with the border corners the map runs straight
  // through kept (tower_holes at 5000 quads: a sized map loses a hole without them), then with
  // the border on the grid handled as such (`BorderMode::on_grid`, kept for the later attempts):
  // the border chain vertices at which grid points lie merged into them, the iso-lines running
  // along the border ended where they meet it. That removes the pinches and double visits of
  // borders lying on iso-lines, but the merge changes outputs that were valid without it (more
  // irregular vertices on blade and plane_holes), so it is not the first try.
  const int last_attempt = options.keep_input_faces ? 4 : 2;
  BorderMode border;
  Attempt a;
  int attempt = 0;
  for (;; ++attempt) {
    const KeepInput keep = attempt == 3 ? KeepInput::non_disks : attempt == 4 ? KeepInput::all : KeepInput::none;
    a = extract_attempt(mesh, param, options, input, polygon_regions, keep, border);
    if (a.stats.valid || attempt == last_attempt) break;
    // Without such a vertex or edge the retry would change nothing.
    if (!border.keep_straight_corners && a.stats.straight_border_corners > 0) {
      border.keep_straight_corners = true;
      attempt = -1;
      continue;
    }
    if (!border.on_grid && a.border_on_grid_candidates > 0) {
      border.on_grid = true;
      attempt = -1;
      continue;
    }
    if (attempt >= 1) {  // the regions' numbering changes when they are not grown: all of them
      polygon_regions.assign(mesh.n_faces(), true);
      continue;
    }
    std::vector<bool> next(a.regions, false);
    bool blamed = false;
    for (int x : a.validation.bad_vertices)
      for (const auto& f : a.out.faces)
        if (std::find(f.begin(), f.end(), x) != f.end())
          for (int y : f)
            if (a.region[y] >= 0) {
              blamed = true;
              next[a.region[y]] = true;
            }
    if (!blamed) next.assign(a.regions, true);
    polygon_regions = next;
  }
  if (attempt == 4) {
    std::optional<Attempt> searched = search_kept_faces(mesh, param, options, input, polygon_regions, border);
    if (searched && (!a.stats.valid || quad_count(searched->out) > quad_count(a.out))) a = std::move(*searched);
  }
  if (stats) *stats = a.stats;
  return std::move(a.out);
}

}  // namespace

QuadMesh extract_quads(const TriMesh& mesh, const Parameterization& param, const ExtractOptions& options,
                       ExtractStats* stats) {
  // Refined cone stars carry the same surface and map; vertex numbers (and so the singularities') stay.
  const ConeRefinement refined = refine_cone_stars(mesh, param, options.singularities);
  const bool use_refined = refined.cones > 0;
  QuadMesh out = extract_on(use_refined ? refined.mesh : mesh, use_refined ? refined.param : param, options, stats);
  if (stats) {
    // The refinement's new vertices come after the mesh's own.
    auto& kept = stats->kept_input_vertices;
    kept.erase(std::lower_bound(kept.begin(), kept.end(), int(mesh.n_vertices())), kept.end());
    stats->refined_cones = refined.cones;
    stats->wrapped_cones = refined.wrapped;
  }
  return out;
}

QuadMesh extract_quads(const TriMesh& mesh, const Parameterization& param, ExtractStats* stats) {
  return extract_quads(mesh, param, ExtractOptions{}, stats);
}

}  // namespace qr
