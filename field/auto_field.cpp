#include "field/auto_field.h"

#include "field/constraints_io.h"
#include "field/curvature.h"
#include "field/field_io.h"
#include "field/smooth_field.h"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <numeric>
#include <optional>
#include <queue>
#include <set>
#include <sstream>
#include <unordered_map>

namespace qr {
namespace {
using json = nlohmann::json;
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// A vertex reached from the nearest of some sources, along edges.
struct Reached {
  int vertex;
  int source;  // index into the sources
  double distance;
};

// Vertices within graph distance `radius` of the nearest of `sources` (Dijkstra along edges), in
// the order they are settled (increasing distance), up to the first for which `enough` is true.
template <class Enough>
std::vector<Reached> vertices_within(const TriMesh& mesh, const std::vector<int>& sources, double radius, Enough enough) {
  // vertex -> distance, source: sparse, balls are usually small (hashed: the wider clean-up
  // stages' balls can span the whole surface, where a tree map cost half a second at 120k faces)
  std::unordered_map<int, std::pair<double, int>> best;
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> heap;
  for (size_t i = 0; i < sources.size(); ++i) best[sources[i]] = {0.0, static_cast<int>(i)}, heap.push({0.0, sources[i]});
  std::vector<Reached> out;
  while (!heap.empty()) {
    const auto [d, v] = heap.top();
    heap.pop();
    const auto [dv, source] = best.at(v);
    if (d > dv) continue;
    out.push_back({v, source, d});
    if (enough(out.back())) break;
    for (auto w : mesh.vv_range(mesh.vertex_handle(v))) {
      const double dw = d + (mesh.point(w) - mesh.point(mesh.vertex_handle(v))).norm();
      if (dw > radius) continue;
      const auto it = best.find(w.idx());
      if (it != best.end() && it->second.first <= dw) continue;
      best[w.idx()] = {dw, source};
      heap.push({dw, w.idx()});
    }
  }
  return out;
}

std::vector<Reached> vertices_within(const TriMesh& mesh, const std::vector<int>& sources, double radius) {
  return vertices_within(mesh, sources, radius, [](const Reached&) { return false; });
}

// Singularities whose indices sum to 0 (an opposite pair, or e.g. a +1/2 between two -1/4), all
// within `radius` along the surface of the first of them.
struct Cluster {
  double radius = 0;
  std::vector<int> vertices;  // increasing
  bool operator<(const Cluster& o) const {
    if (radius != o.radius) return radius < o.radius;
    if (vertices.size() != o.vertices.size()) return vertices.size() < o.vertices.size();
    return vertices < o.vertices;
  }
};

// Disjoint clusters of 2 to 4 of the given singularities (vertex -> numerator) with index sum 0,
// each within `radius` of one of its members, tightest first (then smallest, then by vertex
// number). Each singularity's 8 nearest within the radius are considered. Removing a cluster
// keeps every component's index sum.
std::vector<Cluster> cancelling_clusters(const TriMesh& mesh, const std::map<int, int>& numerator, double radius) {
  constexpr size_t kNeighbours = 8;
  constexpr int kOthers = 3;
  std::vector<Cluster> candidates;
  for (const auto& [v, k] : numerator) {
    // The nearest ones in increasing distance (Dijkstra order): the search stops at the last
    // needed (or once every other singularity is reached), which matters once the wider stages'
    // radius spans the whole surface.
    const size_t wanted = std::min(kNeighbours, numerator.size() - 1);
    std::vector<std::pair<int, double>> near;
    if (wanted > 0)
      vertices_within(mesh, {v}, radius, [&](const Reached& r) {
        if (r.vertex != v && numerator.count(r.vertex)) near.push_back({r.vertex, r.distance});
        return near.size() == wanted;
      });
    const int m = static_cast<int>(near.size());
    for (unsigned mask = 1; mask < (1u << m); ++mask) {
      if (std::popcount(mask) > kOthers) continue;
      Cluster c{0, {v}};
      int sum = k;
      for (int i = 0; i < m; ++i)
        if (mask >> i & 1) sum += numerator.at(near[i].first), c.radius = std::max(c.radius, near[i].second), c.vertices.push_back(near[i].first);
      if (sum != 0) continue;
      std::sort(c.vertices.begin(), c.vertices.end());
      candidates.push_back(std::move(c));
    }
  }
  std::sort(candidates.begin(), candidates.end());
  std::set<int> used;
  std::vector<Cluster> chosen;
  for (Cluster& c : candidates) {
    if (std::any_of(c.vertices.begin(), c.vertices.end(), [&](int v) { return used.count(v) > 0; })) continue;
    used.insert(c.vertices.begin(), c.vertices.end());
    chosen.push_back(std::move(c));
  }
  return chosen;
}

// Cancelled clusters around one protrusion, judged together (see auto_field).
struct Protrusion {
  std::vector<size_t> clusters;  // indices into the caller's list
  int singularities = 0;
  double cones = 0;   // what the + members stand for, in turns (sum of k / N)
  double cap = 0;     // angle defect of the vertices nearer to a + member than to a - one, in turns
  double radius = 0;  // largest cluster radius
};

// Groups the clusters `which` of `clusters` (numerator: vertex -> index numerator): two join when
// members of the same sign lie within `join` (straight line) of each other, transitively. Each
// group's cap: the angle defect of the vertices within the group's radius (along edges) whose
// nearest member is a + one. In order of the smallest cluster index of each group.
std::vector<Protrusion> protrusions(const TriMesh& mesh, const Frames& fr, const std::vector<Cluster>& clusters,
                                    const std::vector<size_t>& which, const std::map<int, int>& numerator, double join, int N) {
  std::vector<size_t> parent(which.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](size_t a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  };
  auto point = [&](int v) { return mesh.point(mesh.vertex_handle(v)); };
  for (size_t a = 0; a < which.size(); ++a)
    for (size_t b = a + 1; b < which.size(); ++b)
      for (int v : clusters[which[a]].vertices)
        for (int w : clusters[which[b]].vertices)
          if ((numerator.at(v) > 0) == (numerator.at(w) > 0) && (point(v) - point(w)).norm() <= join) parent[find(a)] = find(b);
  std::map<size_t, size_t> group_of_root;
  std::vector<Protrusion> groups;
  for (size_t a = 0; a < which.size(); ++a) {
    const auto [it, added] = group_of_root.try_emplace(find(a), groups.size());
    if (added) groups.emplace_back();
    groups[it->second].clusters.push_back(which[a]);
  }
  for (Protrusion& g : groups) {
    std::vector<int> members;
    for (size_t i : g.clusters) {
      g.radius = std::max(g.radius, clusters[i].radius);
      for (int v : clusters[i].vertices) {
        members.push_back(v), ++g.singularities;
        if (numerator.at(v) > 0) g.cones += static_cast<double>(numerator.at(v)) / N;
      }
    }
    for (const Reached& r : vertices_within(mesh, members, g.radius))
      if (numerator.at(members[r.source]) > 0) g.cap += fr.angle_defect[r.vertex] / (2 * std::numbers::pi);
  }
  return groups;
}

std::vector<Singularity> principal_singularities(const TriMesh& mesh, const Frames& fr, const std::vector<double>& theta, int N) {
  const DirectionField pf{N, theta, principal_period_jumps(mesh, fr, theta, N)};
  return singularities(mesh, fr, pf);
}

// Angle (radians) from the edge to the nearest of the N field directions in face f.
double deviation_from_edge(const TriMesh& mesh, const Frames& fr, const DirectionField& field, int f, int e) {
  const auto h = mesh.halfedge_handle(mesh.edge_handle(e), 0);
  const Vec3 d = mesh.point(mesh.to_vertex_handle(h)) - mesh.point(mesh.from_vertex_handle(h));
  return std::abs(wrap_angle(field.N * (angle_in_face(fr, f, d) - field.theta[f]))) / field.N;
}

// The automatic singularity an edit refers to: the one at the vertex, else the nearest one
// within `radius` (straight-line distance).
int singularity_near(const TriMesh& mesh, const std::map<int, AutoSingularity>& set, const VertexRef& ref, double radius) {
  if (set.count(ref.vertex)) return ref.vertex;
  const Vec3 p = ref.has_position ? ref.position : mesh.point(mesh.vertex_handle(ref.vertex));
  int best = -1;
  double best_d = 0;
  for (const auto& [v, s] : set)
    if (const double d = (mesh.point(mesh.vertex_handle(v)) - p).norm(); best < 0 || d < best_d) best = v, best_d = d;
  if (best < 0 || best_d > radius) {
    std::ostringstream msg;
    msg << ref.where << ": no singularity within " << radius << " of vertex " << ref.vertex;
    if (best >= 0) msg << " (the nearest is at vertex " << best << ", " << best_d << " away)";
    throw InputError(msg.str());
  }
  return best;
}

void check_interior(const TriMesh& mesh, const VertexRef& ref, bool fill_holes) {
  if (mesh.is_boundary(mesh.vertex_handle(ref.vertex)) && !fill_holes)
    throw InputError(ref.where + ": vertex " + std::to_string(ref.vertex) +
                     " is on a border (border vertices are unconstrained; use fill-holes to constrain them)");
}

}  // namespace

std::string origin_name(SingularityOrigin origin) {
  switch (origin) {
    case SingularityOrigin::automatic: return "auto";
    case SingularityOrigin::design: return "design";
    case SingularityOrigin::user_added: return "user_added";
    case SingularityOrigin::moved: return "moved";
    case SingularityOrigin::principal: return "principal_matching";
  }
  return "auto";
}

AutoFieldResult auto_field(const TriMesh& mesh, const AutoFieldOptions& opt, const AutoEdits* edits) {
  AutoFieldResult res;
  AutoFieldStats& st = res.stats;
  const int N = opt.N, nf = static_cast<int>(mesh.n_faces());
  auto t0 = Clock::now();
  auto lap = [&](const char* stage) {
    st.times.push_back({stage, seconds_since(t0)});
    if (!opt.quiet) std::fprintf(stderr, "[auto field] %s %.2f s\n", stage, st.times.back().seconds);
    t0 = Clock::now();
  };
  const Frames fr = compute_frames(mesh);
  const Topology topology = compute_topology(mesh);
  double total_area = 0;
  for (double a : fr.area) total_area += a;

  // The scale of the output: singularity pairs closer than a few quads cancel, feature lines
  // shorter than a few quads are not followed.
  const double mean_edge = mean_edge_length(mesh);
  const double scale = opt.target_edge_length > 0 ? opt.target_edge_length : mean_edge;

  // 1. Alignment data. The user's directions replace a feature's on the same face.
  FeatureOptions feature_options = opt.features;
  if (feature_options.min_line_length <= 0) feature_options.min_line_length = 3 * scale;
  if (feature_options.weak_line_length <= 0) feature_options.weak_line_length = 8 * scale;
  res.features = detect_features(mesh, N, feature_options);
  std::vector<DirectionConstraint> hard = res.features.directions;
  if (edits && !edits->directions.empty()) {
    std::map<int, Vec3> by_face;
    for (const auto& d : hard) by_face[d.face] = d.direction;
    for (const auto& d : edits->directions) by_face[d.face] = d.direction;
    hard.clear();
    for (const auto& [f, d] : by_face) hard.push_back({f, d});
  }
  st.feature_edges = static_cast<int>(res.features.edges.size());
  for (int e : res.features.edges) st.border_edges += mesh.is_boundary(mesh.edge_handle(e));
  st.constrained_faces = static_cast<int>(hard.size());
  std::vector<double> align_angle, align_weight;
  if (opt.curvature_alignment) {
    // a_f = |k1 - k2| times the radius of the sphere of the same area, capped at 1: scale-free,
    // ~0 on flat and umbilic regions, 1 where the surface is clearly anisotropic.
    // Each round spreads the tensor by about an edge, k rounds by sqrt(k) edges: (h / edge)^2
    // rounds smooth it at the quads' scale, where a direction is worth following.
    const int rounds = std::max(opt.curvature_smoothing, static_cast<int>(std::min(200.0, std::ceil(std::pow(scale / mean_edge, 2)))));
    const PrincipalCurvature pc = principal_curvature(mesh, fr, rounds);
    const double radius = std::sqrt(total_area / (4 * std::numbers::pi));
    align_angle = pc.angle_max;
    align_weight.resize(nf);
    for (int f = 0; f < nf; ++f) align_weight[f] = std::min(1.0, std::abs(pc.k1[f] - pc.k2[f]) * radius);
  }
  lap("features and curvature");

  // 2. The smoothest aligned field, and its singularities by principal matching.
  // In the connection with the curvature spread over the quads' scale (AutoFieldOptions::
  // curvature_spread): the smooth field, its singularities and the designs; the re-check below
  // reads the output with the mesh's own (fr).
  Frames spread;  // only while the curvature is spread
  if (opt.curvature_spread > 0 && !opt.fill_holes) {
    spread = spread_curvature(mesh, fr, opt.curvature_spread * scale, kSpreadMaxChangeDeg, &st.spread);
    if (st.spread.length == 0) spread = Frames{};  // not spread: the mesh's own (no copy kept)
  }
  const Frames& connection = st.spread.length > 0 ? spread : fr;
  lap("curvature spread");
  SmoothFieldInput smooth_input{N, align_angle, align_weight, opt.alignment_weight, hard, opt.weights};
  const SmoothField smooth = smooth_field(mesh, connection, smooth_input);
  st.smooth_eigenvector = smooth.eigenvector;
  res.smooth_theta = smooth.theta;
  res.smooth_singularities = principal_singularities(mesh, connection, smooth.theta, N);
  st.found = static_cast<int>(res.smooth_singularities.size());
  lap("smooth field");

  // The design's hard part: feature directions; and for quads whole turns along the generators of
  // components without singularities, chosen per singularity set in design_checked below. The
  // design picks which whole number (N T = 0 mod N): rounding the smooth field's own turning
  // number instead is misled by its singularities, which the clean-up cancels (the conditioned
  // torus at 2000 quads: its 1/2 rounded to 1 kept 2 singularities, energy 7.72; the design's
  // choice, 0, none, energy 5.98).
  DesignConstraints hard_only;
  hard_only.N = N;
  hard_only.directions = hard;
  std::vector<LoopConstraint> generator_loops;
  {
    const DirectionField principal{N, smooth.theta, principal_period_jumps(mesh, connection, smooth.theta, N)};
    st.energy_smooth = field_energy(mesh, connection, principal, edge_weights(mesh, opt.weights));
    if (opt.seamless_loops && N == 4) {
      const HomologyBasis basis = homology_basis(mesh, topology);
      for (size_t i = 0; i < basis.generators.size(); ++i) {
        LoopChoice loop;
        loop.component = basis.generator_component[i];
        loop.length = static_cast<int>(basis.generators[i].halfedges.size());
        loop.smooth = turning_number(mesh, connection, principal, basis.generators[i]);
        st.loops.push_back(loop);
        generator_loops.push_back({basis.generators[i], 0, N});
      }
    }
  }

  // 3. Clean-up: clusters of index sum 0 closer than the cancel radius cancel: the quads could not
  // resolve them. A singularity at a vertex of a feature-constrained face stays: the feature
  // directions around it decide its index, the design could not remove it.
  const double cancel_radius = opt.cancel_distance * scale;
  std::vector<char> on_feature(mesh.n_vertices(), 0);
  for (const auto& d : hard)
    for (auto v : mesh.fv_range(mesh.face_handle(d.face))) on_feature[v.idx()] = 1;
  auto cancellable = [&](const std::vector<Singularity>& list) {
    std::map<int, int> out;
    for (const auto& s : list)
      if (!on_feature[s.vertex]) out[s.vertex] = s.numerator;
    return out;
  };
  std::vector<char> chosen_by_design(mesh.n_vertices(), 0);  // freed vertices' indices, kept (step 4)
  std::map<int, int> pinned;  // freed vertices whose design still differed: principal matching's index (step 4)
  std::vector<Cluster> clusters = cancelling_clusters(mesh, cancellable(res.smooth_singularities), cancel_radius);
  std::vector<char> active(clusters.size(), 1);
  // The set the clusters cancel from: the smooth field's, or principal matching's of the final
  // design (see adopt_principal; the clusters cancelled until then are kept in `frozen`).
  std::vector<Singularity> base = res.smooth_singularities;
  std::vector<std::vector<int>> frozen;
  lap("clean-up");

  // 5 (before 4). Edits. The set is keyed by vertex; removals and moves find the singularity at
  // or near the given vertex, within the larger of the cancel radius and 3 edge lengths.
  auto build_set = [&](const AutoEdits* with) {
    std::map<int, AutoSingularity> set;
    for (const auto& s : base) set[s.vertex] = {s, chosen_by_design[s.vertex] ? SingularityOrigin::design : SingularityOrigin::automatic, -1};
    for (size_t i = 0; i < clusters.size(); ++i)
      if (active[i])
        for (int v : clusters[i].vertices) set.erase(v);
    for (const auto& [v, k] : pinned)
      if (k != 0) set[v] = {{v, k}, SingularityOrigin::design, -1};
      else set.erase(v);
    st.removed_by_user = 0;
    if (!with) return set;
    const double edit_radius = std::max(cancel_radius, 3 * scale);
    for (const VertexRef& r : with->remove) {
      set.erase(singularity_near(mesh, set, r, edit_radius));
      ++st.removed_by_user;
    }
    for (const auto& m : with->move) {
      const int from = singularity_near(mesh, set, m.from, edit_radius);
      check_interior(mesh, m.to, opt.fill_holes);
      AutoSingularity s = set.at(from);
      set.erase(from);
      if (set.count(m.to.vertex))
        throw InputError(m.to.where + ": vertex " + std::to_string(m.to.vertex) + " already has a singularity");
      s.from_vertex = s.origin == SingularityOrigin::moved ? s.from_vertex : from;
      s.origin = SingularityOrigin::moved;
      s.singularity.vertex = m.to.vertex;
      set[m.to.vertex] = s;
    }
    for (const auto& a : with->add) {
      check_interior(mesh, a.at, opt.fill_holes);
      set[a.at.vertex] = {{a.at.vertex, a.numerator}, SingularityOrigin::user_added, -1};
    }
    return set;
  };

  // 4. Design with exactly the cleaned (and edited) set.
  DesignOptions dopt;
  dopt.weights = opt.weights;
  dopt.fill_holes = opt.fill_holes;
  dopt.reference_theta = smooth.theta;
  dopt.quiet = opt.quiet;
  if (st.spread.length > 0) dopt.connection = connection.kappa0;
  if (!align_weight.empty()) {
    dopt.align_theta = align_angle;
    dopt.align_weight.resize(nf);
    // The same weights as in smooth_field: |u - q|^2 ~ N^2 (theta - phi)^2, as |u_g - r u_f|^2 ~ N^2 kappa^2.
    for (int f = 0; f < nf; ++f) dopt.align_weight[f] = opt.alignment_weight / total_area * fr.area[f] * align_weight[f];
    for (const auto& d : hard) dopt.align_weight[d.face] = 0;
    // design_field crashes on a soft alignment with no free face (every face hard): leave it out
    // when no free face has a weight.
    if (std::none_of(dopt.align_weight.begin(), dopt.align_weight.end(), [](double a) { return a > 0; }))
      dopt.align_theta.clear(), dopt.align_weight.clear();
  }
  // The design's matrix depends on the hard directions and the options, not on the singularities:
  // one factorization serves every set tried below.
  const PreparedDesign prepared(mesh, hard_only, dopt);
  // Designs the current set and checks it by principal matching of the output angles alone. A
  // cancellation the design cannot do without shows up as a singularity there that the design did
  // not prescribe: the cancelled cluster with a member nearest to it (within its radius, at least
  // one target edge length; beside a cone of the tessellation within restore_distance x h) is
  // restored and the design redone, at most 3 times.
  std::vector<char> freed(mesh.n_vertices(), 0);
  // Cones of the tessellation: on a component judged a smooth tessellation (features.h), interior
  // vertices holding a quarter turn (2 pi / N) or more of angle defect by themselves (skull_lowres'
  // teeth, 135-155 degrees), and their neighbours. A field without a singularity there turns by
  // about that much over a few dual edges, and principal matching reads other indices beside them
  // whatever was cancelled far away; there a disagreement restores a cluster within
  // restore_distance only (AutoFieldOptions).
  std::vector<char> beside_cone(mesh.n_vertices(), 0);
  auto on_smooth_tessellation = [&](OpenMesh::VertexHandle v) {
    for (auto f : mesh.vf_range(v))
      if (res.features.smooth_tessellation[f.idx()]) return true;
    return false;
  };
  for (auto v : mesh.vertices())
    if (!mesh.is_boundary(v) && std::abs(fr.angle_defect[v.idx()]) >= 2 * std::numbers::pi / N && on_smooth_tessellation(v)) {
      beside_cone[v.idx()] = 1;
      for (auto w : mesh.vv_range(v)) beside_cone[w.idx()] = 1;
    }
  // The vertices where principal matching of the design's angles reads another index than its
  // period jumps give.
  auto check_principal = [&]() {
    const auto designed = singularities(mesh, res.design.frames, res.design.field);
    const auto principal = principal_singularities(mesh, fr, res.design.field.theta, N);
    std::map<int, int> a, b;
    for (const auto& x : designed) a[x.vertex] = x.numerator;
    for (const auto& x : principal) b[x.vertex] = x.numerator;
    st.principal_extra.clear();
    for (const auto& [v, k] : b)
      if (!a.count(v) || a[v] != k) st.principal_extra.push_back({v, k});
    for (const auto& [v, k] : a)
      if (!b.count(v)) st.principal_extra.push_back({v, 0});
    std::sort(st.principal_extra.begin(), st.principal_extra.end(),
              [](const Singularity& x, const Singularity& y) { return x.vertex < y.vertex; });
    st.principal_matches = st.principal_extra.empty();
  };
  // Once the clean-up is done, the designs made to settle principal matching (below) need not
  // converge (tower_holes at 20k quads: 6 to 16 vertices differing round after round, 39 at the
  // end): the state with the fewest differing vertices is remembered and taken back at the end.
  bool settling = false;
  struct State {
    AutoFieldResult res;
    AutoFieldStats st;
    std::vector<Cluster> clusters;
    std::vector<char> active, freed, chosen_by_design;
    std::vector<Singularity> base;
    std::vector<std::vector<int>> frozen;
    std::map<int, int> pinned;
  };
  std::optional<State> best;
  auto remember = [&]() {
    if (!st.principal_matches && (!best || st.principal_extra.size() < best->st.principal_extra.size()))
      best = State{res, st, clusters, active, freed, chosen_by_design, base, frozen, pinned};
  };
  auto design_checked = [&](const AutoEdits* with) {
    for (int round = 0;; ++round) {
      const std::map<int, AutoSingularity> set = build_set(with);
      res.singularities.clear();
      res.constraints = hard_only;
      std::vector<char> singular_component(topology.components.size(), 0);
      // A component with a freed vertex keeps its loops free, as one with singularities.
      for (int v = 0; v < static_cast<int>(freed.size()); ++v)
        if (freed[v]) res.constraints.remainder_vertices.push_back(v), singular_component[topology.vertex_component[v]] = 1;
      for (const auto& [v, s] : set) {
        if (s.singularity.numerator == 0 || freed[v]) continue;
        res.singularities.push_back(s);
        res.constraints.singularities.push_back(s.singularity);
        singular_component[topology.vertex_component[v]] = 1;
      }
      for (size_t i = 0; i < st.loops.size(); ++i) {
        st.loops[i].constrained = !singular_component[st.loops[i].component];
        if (st.loops[i].constrained) res.constraints.loops.push_back(generator_loops[i]);
      }
      try {
        res.design = design_field(prepared, res.constraints.singularities, res.constraints.loops, res.constraints.remainder_vertices);
        for (const auto& x : res.design.remainder_indices)
          if (x.numerator != 0) res.singularities.push_back({x, SingularityOrigin::design, -1});
        std::sort(res.singularities.begin(), res.singularities.end(),
                  [](const AutoSingularity& a, const AutoSingularity& b) { return a.singularity.vertex < b.singularity.vertex; });
      } catch (const InputError& e) {
        if (!with) throw;
        throw InputError(std::string("after the edits: ") + e.what());
      }
      for (size_t i = 0, j = 0; i < st.loops.size(); ++i)
        st.loops[i].met = st.loops[i].constrained && res.design.loops_met[j++];
      check_principal();
      if (settling) remember();
      if (st.principal_matches || round == 3 || !opt.match_principal) return;
      bool restored = false;
      for (const auto& x : st.principal_extra) {
        const Vec3 p = mesh.point(mesh.vertex_handle(x.vertex));
        int best = -1;
        double best_d = 0;
        const double reach = beside_cone[x.vertex] ? opt.restore_distance * scale : std::numeric_limits<double>::infinity();
        for (size_t i = 0; i < clusters.size(); ++i) {
          if (!active[i]) continue;
          for (int v : clusters[i].vertices)
            if (const double d = (mesh.point(mesh.vertex_handle(v)) - p).norm();
                d <= std::max(std::min(clusters[i].radius, reach), scale) && (best < 0 || d < best_d))
              best = static_cast<int>(i), best_d = d;
        }
        if (best >= 0) active[best] = 0, restored = true, ++st.restored_clusters;
      }
      if (!restored) return;
    }
  };
  // Where the checked final design still disagrees (step 4 below): principal matching's set
  // becomes the base (the cancelled clusters stay cancelled) and is designed again, so the
  // reported set is what the output vectors show. Done on the final automatic set only: inside
  // the clean-up it changed which stages passed (bunny_closed_lowres at 5k quads: 28 -> 42).
  // A new base set: the clusters cancelled until then stay cancelled (kept in `frozen`).
  auto rebase = [&](std::vector<Singularity> set) {
    base = std::move(set);
    for (size_t i = 0; i < clusters.size(); ++i)
      if (active[i]) frozen.push_back(clusters[i].vertices);
    clusters.clear();
    active.clear();
  };
  auto adopt_principal = [&]() {
    rebase(principal_singularities(mesh, fr, res.design.field.theta, N));
    st.adopted += static_cast<int>(st.principal_extra.size());
    design_checked(nullptr);
  };
  design_checked(nullptr);
  st.energy_close = res.design.energy;

  // Wider clusters, the radius doubling at each stage, cancel too while the smoothness energy of
  // the design does not grow by more than the tolerance: Knöppel's smoothest field lets |u| vary
  // and so places pairs a unit-length field does without (a thin torus: 4 pairs across the tube,
  // design energy 13.1 with them, 5.1 without), and a short protrusion is better flowed over than
  // capped by +1/4s ringed by -1/4s. A stage that costs more than the tolerance, or would take the
  // energy beyond cancel_energy_limit times that of the close clean-up, is undone and ends the search.
  for (int stage = 1; stage <= opt.cancel_stages; ++stage) {
    std::map<int, int> remaining;
    for (const auto& s : res.singularities) remaining[s.singularity.vertex] = s.singularity.numerator;
    for (const auto& s : res.singularities)
      if (on_feature[s.singularity.vertex]) remaining.erase(s.singularity.vertex);
    std::vector<Cluster> wider = cancelling_clusters(mesh, remaining, cancel_radius * std::pow(2.0, stage));
    if (wider.empty()) continue;
    // A stage that costs too much is retried with its tighter half, twice at most.
    bool accepted = false;
    for (int halving = 0; halving <= 2 && !wider.empty(); ++halving, wider.resize(wider.size() / 2)) {
      const AutoFieldResult kept_result = res;
      const AutoFieldStats kept_stats = st;
      const size_t kept_clusters = clusters.size();
      const std::vector<char> kept_active = active;
      const double energy = res.design.energy;
      const bool matched = st.principal_matches;
      clusters.insert(clusters.end(), wider.begin(), wider.end());
      active.resize(clusters.size(), 1);
      design_checked(nullptr);
      if (res.design.energy <= energy * (1 + opt.cancel_energy_tolerance) &&
          res.design.energy <= st.energy_close * opt.cancel_energy_limit && (st.principal_matches || !matched)) {
        accepted = true;
        ++st.cancel_stages_accepted;
        break;
      }
      res = kept_result;
      st = kept_stats;
      clusters.resize(kept_clusters);
      active = kept_active;
    }
    if (!accepted) break;
  }
  // Protrusions. The energy test does not see what a cancellation costs the integer-grid map:
  // a horn or an ear capped by +1/4s at its tip against -1/4s around its base carries a cap of
  // curvature ~2 pi; with the cones gone the map takes it up by scaling and cuts the protrusion
  // off (spot at 5k quads: Hausdorff 2.75 % of the diagonal). Judged one cluster at a time (the
  // conformal scale each cluster's cones remove, docs/auto-field.md) spot's horns do not stand out
  // from armadillo's many curved spots; as a group they do: the cancelled wider clusters are
  // joined where members of the same sign lie within protrusion_join x h, and a group comes back
  // when the angle defect of the surface nearer to its + members than to its - ones (the cap) is
  // at least protrusion_min_cap x 2 pi, matches what the + cones stand for within
  // protrusion_match, and the group spans at least protrusion_min_radius x h (quads can resolve
  // it). Largest caps first, adding at most protrusion_budget x the kept singularities.
  if (opt.protrusion_budget > 0) {
    std::map<int, int> numerator;
    for (const auto& s : base) numerator[s.vertex] = s.numerator;
    std::vector<size_t> wide;
    for (size_t i = 0; i < clusters.size(); ++i)
      if (active[i] && clusters[i].radius > cancel_radius) wide.push_back(i);
    const std::vector<Protrusion> groups = protrusions(mesh, fr, clusters, wide, numerator, opt.protrusion_join * scale, N);
    std::vector<double> component_area(topology.components.size(), 0.0);
    for (int f = 0; f < nf; ++f) component_area[topology.face_component[f]] += fr.area[f];
    std::vector<size_t> order;
    for (size_t g = 0; g < groups.size(); ++g) {
      const int component = topology.vertex_component[clusters[groups[g].clusters.front()].vertices.front()];
      if (groups[g].cap >= opt.protrusion_min_cap && groups[g].cap <= opt.protrusion_match * groups[g].cones &&
          groups[g].cap * opt.protrusion_match >= groups[g].cones && groups[g].radius >= opt.protrusion_min_radius * scale &&
          groups[g].radius <= opt.protrusion_max_extent * std::sqrt(component_area[component]))
        order.push_back(g);
    }
    std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return groups[a].cap > groups[b].cap; });
    const int allowed = static_cast<int>(opt.protrusion_budget * res.singularities.size());
    for (size_t g : order) {
      if (st.protrusion_singularities + groups[g].singularities > allowed) continue;
      st.protrusion_singularities += groups[g].singularities;
      ++st.restored_protrusions;
      for (size_t i : groups[g].clusters) active[i] = 0;
    }
    if (st.restored_protrusions > 0) design_checked(nullptr);
  }
  // Principal matching of the output reads other singularities than the design's where the design
  // turns by more than pi/N over a dual edge: mostly beside features, whose hard directions around
  // a vertex decide its index however the smooth field had it (boot, tower_holes), and on sharp
  // fins of slivers (camelhead). First principal matching's set is adopted. Where that does not
  // settle (a singularity seen one vertex over wherever it is put), the differing vertices and
  // their interior neighbours are freed, the design choosing their indices (remainder vertices of
  // design.h: rounded in its first pass, so the smoothest), up to free_rounds times; a freed vertex
  // that still differs is pinned to principal matching's index. Adopting first keeps the fields
  // where it settles; freeing first moved more (polygon_mesh_nonmanifold's map then failed).
  // Not with match_principal off: the design's set stands.
  const bool settle = opt.match_principal;
  settling = settle;
  if (settle) remember();
  for (int round = 0; round < 2 && settle && !st.principal_matches; ++round) adopt_principal();
  for (int round = 0; round < opt.free_rounds && settle && !st.principal_matches; ++round) {
    const std::vector<char> was_freed = freed;
    for (const auto& x : st.principal_extra) {
      if (was_freed[x.vertex]) {
        freed[x.vertex] = 0;
        pinned[x.vertex] = x.numerator;
        continue;
      }
      freed[x.vertex] = 1;
      for (auto w : mesh.vv_range(mesh.vertex_handle(x.vertex)))
        if (!mesh.is_boundary(w) && !pinned.count(w.idx())) freed[w.idx()] = 1;
    }
    st.freed_vertices = static_cast<int>(std::count(freed.begin(), freed.end(), 1));
    ++st.free_rounds;
    design_checked(nullptr);
  }
  if (st.free_rounds > 0) {
    // The design's own set becomes the prescribed one, so the final field is designed with exactly
    // the reported set (and edits and adoption below prescribe at every vertex).
    for (const auto& s : res.singularities) chosen_by_design[s.singularity.vertex] = s.origin == SingularityOrigin::design;
    rebase(singularities(mesh, res.design.frames, res.design.field));
    pinned.clear();
    freed.assign(freed.size(), 0);
    design_checked(nullptr);
  }
  for (int round = 0; round < 2 && settle && !st.principal_matches; ++round) adopt_principal();
  if (best && best->st.principal_extra.size() < st.principal_extra.size()) {
    res = std::move(best->res), st = std::move(best->st), clusters = std::move(best->clusters);
    active = std::move(best->active), freed = std::move(best->freed), chosen_by_design = std::move(best->chosen_by_design);
    base = std::move(best->base), frozen = std::move(best->frozen), pinned = std::move(best->pinned);
  }
  best.reset();
  settling = false;
  if (edits) design_checked(edits);
  // What disagrees still is where the field turns by more than pi / N over a dual edge, mostly
  // beside hard directions, and no set settles it (tower_holes at 20k quads: 6 vertices in the
  // best state). There the output vectors' own reading is taken: principal matching's
  // period jumps replace the design's, the angles stay, so the reported set is what the vectors
  // show. Not with edits (the user's set stays as given), nor where it would change the turning
  // number of a loop the design constrained (the quads need those whole).
  if (!st.principal_matches && !edits && settle) {
    DirectionField read{N, res.design.field.theta, principal_period_jumps(mesh, res.design.frames, res.design.field.theta, N)};
    bool loops_kept = true;
    for (size_t i = 0; i < st.loops.size(); ++i)
      if (st.loops[i].constrained && turning_number(mesh, res.design.frames, read, generator_loops[i].cycle) !=
                                         turning_number(mesh, res.design.frames, res.design.field, generator_loops[i].cycle))
        loops_kept = false;
    if (loops_kept) {
      // Every vertex of the read set either kept its index (and origin) or is a differing one.
      std::map<int, SingularityOrigin> origin;
      for (const auto& s : res.singularities) origin[s.singularity.vertex] = s.origin;
      for (const auto& x : st.principal_extra) origin[x.vertex] = SingularityOrigin::principal;
      res.design.field = std::move(read);
      res.design.energy = field_energy(mesh, connection, res.design.field, edge_weights(mesh, opt.weights));
      res.singularities.clear();
      for (const auto& x : singularities(mesh, res.design.frames, res.design.field))
        res.singularities.push_back({x, origin.at(x.vertex), -1});
      st.read_by_principal = st.principal_extra;
      check_principal();
    }
  }
  st.cancelled = frozen;
  for (size_t i = 0; i < clusters.size(); ++i)
    if (active[i]) st.cancelled.push_back(clusters[i].vertices);
  st.cancelled_clusters = static_cast<int>(st.cancelled.size());
  for (size_t i = 0; i < st.loops.size(); ++i)
    st.loops[i].final = turning_number(mesh, res.design.frames, res.design.field, generator_loops[i].cycle);
  lap("design");

  // Alignment of the final field with every feature edge, in each face beside it.
  std::vector<char> excused(mesh.n_edges(), 0);
  for (const auto& c : res.features.conflicts) excused[c.released_edge] = 1;
  int aligned = 0, aligned_unexcused = 0, unexcused = 0;
  constexpr double one_degree = std::numbers::pi / 180;
  for (int e : res.features.edges) {
    double worst = 0;
    for (int side = 0; side < 2; ++side) {
      const auto f = mesh.face_handle(mesh.halfedge_handle(mesh.edge_handle(e), side));
      if (f.is_valid()) worst = std::max(worst, deviation_from_edge(mesh, res.design.frames, res.design.field, f.idx(), e));
    }
    const bool ok = worst <= one_degree;
    aligned += ok;
    if (!excused[e]) {
      ++unexcused, aligned_unexcused += ok;
      st.max_feature_deviation_deg = std::max(st.max_feature_deviation_deg, worst * 180 / std::numbers::pi);
    }
  }
  if (st.feature_edges > 0) st.aligned_fraction = static_cast<double>(aligned) / st.feature_edges;
  if (unexcused > 0) st.aligned_fraction_unreleased = static_cast<double>(aligned_unexcused) / unexcused;
  return res;
}

bool is_auto_constraints(const std::string& json_text) {
  const json root = json::parse(json_text, nullptr, false);
  return root.is_object() && root.contains("auto") && root["auto"] == true;
}

AutoEdits parse_auto_edits(const std::string& json_text, const std::string& source, const TriMesh& mesh, int* N,
                           bool N_forced) {
  json root = json::parse(json_text, nullptr, false);
  if (root.is_discarded()) {
    parse_constraints(json_text, source, mesh, *N, N_forced);  // reports the malformed JSON in its words
    throw InputError(source + ": malformed JSON");
  }
  auto fail = [](const std::string& where, const std::string& problem) { throw InputError(where + ": " + problem); };
  auto check_keys = [&](const json& object, const std::set<std::string>& allowed, const std::string& where) {
    if (!object.is_object()) fail(where, "expected an object, got " + object.dump());
    for (const auto& item : object.items())
      if (!allowed.count(item.key())) fail(where, "unknown key \"" + item.key() + "\"");
  };
  check_keys(root, {"auto", "N", "add", "remove", "move", "directions"}, source);
  if (!root["auto"].is_boolean()) fail(source + ": auto", "expected true or false, got " + root["auto"].dump());
  // N and directions are read by the constraints reader itself, so they mean the same in both files.
  json plain = json::object();
  if (root.contains("N")) plain["N"] = root["N"];
  if (root.contains("directions")) plain["directions"] = root["directions"];
  const DesignConstraints base = parse_constraints(plain.dump(), source, mesh, *N, N_forced);
  *N = base.N;
  AutoEdits edits;
  edits.directions = base.directions;

  // Vertex references; positions are snapped together at the end (one AABB tree).
  std::vector<VertexRef*> by_position;
  const int nv = static_cast<int>(mesh.n_vertices());
  auto read_ref = [&](const json& entry, VertexRef& ref, const std::string& where, const std::set<std::string>& keys) {
    check_keys(entry, keys, where);
    ref.where = where;
    if (entry.contains("vertex") == entry.contains("position"))
      fail(where, entry.contains("vertex") ? "give only one of \"vertex\" or \"position\"" : "missing \"vertex\" or \"position\"");
    if (entry.contains("vertex")) {
      const json& v = entry["vertex"];
      if (!v.is_number_integer()) fail(where + ".vertex", "expected an integer vertex number, got " + v.dump());
      const long long k = v.get<long long>();
      if (k < 0 || k >= nv)
        fail(where + ".vertex", "vertex " + std::to_string(k) + " does not exist (the mesh has " + std::to_string(nv) +
                                    " vertices, numbered from 0)");
      ref.vertex = static_cast<int>(k);
      return;
    }
    const json& p = entry["position"];
    if (!p.is_array() || p.size() != 3 || !p[0].is_number() || !p[1].is_number() || !p[2].is_number())
      fail(where + ".position", "expected an array of 3 numbers, got " + p.dump());
    ref.has_position = true;
    ref.position = Vec3(p[0].get<double>(), p[1].get<double>(), p[2].get<double>());
    if (!std::isfinite(ref.position.norm())) fail(where + ".position", "a coordinate is not finite");
    by_position.push_back(&ref);
  };
  auto list = [&](const char* key) -> const json& {
    static const json empty = json::array();
    if (!root.contains(key)) return empty;
    if (!root[key].is_array()) fail(source + ": " + key, "expected an array, got " + root[key].dump());
    return root[key];
  };
  const json& add = list("add");
  const json& remove = list("remove");
  const json& move = list("move");
  edits.add.resize(add.size());
  edits.remove.resize(remove.size());
  edits.move.resize(move.size());
  for (size_t i = 0; i < add.size(); ++i) {
    const std::string where = source + ": add[" + std::to_string(i) + "]";
    read_ref(add[i], edits.add[i].at, where, {"vertex", "position", "index"});
    if (!add[i].contains("index")) fail(where, "missing \"index\"");
    const json& index = add[i]["index"];
    if (index.is_string()) {
      edits.add[i].numerator = parse_index(index.get<std::string>(), *N, where + ".index");
    } else if (index.is_number()) {
      edits.add[i].numerator = parse_index(index.dump(), *N, where + ".index");
    } else {
      fail(where + ".index", "expected a fraction string like \"1/4\" or a number, got " + index.dump());
    }
  }
  for (size_t i = 0; i < remove.size(); ++i)
    read_ref(remove[i], edits.remove[i], source + ": remove[" + std::to_string(i) + "]", {"vertex", "position"});
  for (size_t i = 0; i < move.size(); ++i) {
    const std::string where = source + ": move[" + std::to_string(i) + "]";
    check_keys(move[i], {"from", "to"}, where);
    if (!move[i].contains("from")) fail(where, "missing \"from\"");
    if (!move[i].contains("to")) fail(where, "missing \"to\"");
    read_ref(move[i]["from"], edits.move[i].from, where + ".from", {"vertex", "position"});
    read_ref(move[i]["to"], edits.move[i].to, where + ".to", {"vertex", "position"});
  }
  std::vector<Vec3> points;
  for (const VertexRef* r : by_position) points.push_back(r->position);
  const std::vector<int> snapped = closest_surface_vertices(mesh, points);
  for (size_t i = 0; i < by_position.size(); ++i) by_position[i]->vertex = snapped[i];
  return edits;
}

AutoEdits read_auto_edits(const std::string& path, const TriMesh& mesh, int* N, bool N_forced) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open the constraints file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_auto_edits(text.str(), path, mesh, N, N_forced);
}

json auto_field_report(const TriMesh& mesh, const AutoFieldResult& r) {
  const AutoFieldStats& st = r.stats;
  const int N = r.constraints.N;
  auto position = [&](int v) {
    const auto& p = mesh.point(mesh.vertex_handle(v));
    return json::array({p[0], p[1], p[2]});
  };
  json report;
  report["features"] = {{"edges", st.feature_edges},
                        {"border_edges", st.border_edges},
                        {"constrained_faces", st.constrained_faces},
                        {"aligned_fraction", st.aligned_fraction},
                        {"aligned_fraction_outside_conflicts", st.aligned_fraction_unreleased},
                        {"max_deviation_outside_conflicts_deg", st.max_feature_deviation_deg},
                        {"smooth_tessellation_folds", r.features.smooth_folds}};
  json conflicts = json::array();
  for (const auto& c : r.features.conflicts) {
    json entry = {{"kind", c.kind == FeatureConflict::corner ? "corner" : "face"},
                  {"vertex", c.vertex},
                  {"position", position(c.vertex)},
                  {"kept_edge", c.kept_edge},
                  {"released_edge", c.released_edge},
                  {"angle_deg", c.angle_deg}};
    if (c.kind == FeatureConflict::face) entry["face"] = c.face_number;
    conflicts.push_back(entry);
  }
  report["conflicts"] = conflicts;
  json found = json::array();
  for (const auto& s : r.smooth_singularities)
    found.push_back({{"vertex", s.vertex}, {"index", index_string(s.numerator, N)}});
  report["smooth_field_singularities"] = found;
  json cancelled = json::array();
  for (const auto& c : st.cancelled) cancelled.push_back(c);
  report["cancelled_clusters"] = cancelled;
  report["restored_clusters"] = st.restored_clusters;
  report["restored_protrusions"] = st.restored_protrusions;
  report["protrusion_singularities"] = st.protrusion_singularities;
  report["freed_vertices"] = st.freed_vertices;
  report["free_rounds"] = st.free_rounds;
  report["adopted_from_principal_matching"] = st.adopted;
  report["cancel_stages_accepted"] = st.cancel_stages_accepted;
  report["energy"] = {{"smooth_field", st.energy_smooth}, {"close_clusters_cancelled", st.energy_close}, {"final", r.design.energy}};
  report["removed_by_user"] = st.removed_by_user;
  json final_set = json::array();
  std::map<int, int> histogram;
  for (const auto& s : r.singularities) {
    json entry = {{"vertex", s.singularity.vertex},
                  {"index", index_string(s.singularity.numerator, N)},
                  {"position", position(s.singularity.vertex)},
                  {"origin", origin_name(s.origin)}};
    if (s.origin == SingularityOrigin::moved) entry["from_vertex"] = s.from_vertex;
    final_set.push_back(entry);
    ++histogram[s.singularity.numerator];
  }
  report["singularities"] = final_set;
  json hist = json::object();
  for (const auto& [k, n] : histogram) hist[index_string(k, N)] = n;
  report["index_histogram"] = hist;
  report["principal_matching_agrees"] = st.principal_matches;
  json read = json::array();
  for (const auto& s : st.read_by_principal) read.push_back({{"vertex", s.vertex}, {"index", index_string(s.numerator, N)}});
  report["read_by_principal_matching"] = read;
  json extra = json::array();
  for (const auto& s : st.principal_extra) extra.push_back({{"vertex", s.vertex}, {"index", index_string(s.numerator, N)}});
  report["principal_matching_differs_at"] = extra;
  json loops = json::array();
  for (const auto& l : st.loops)
    loops.push_back({{"component", l.component},
                     {"length", l.length},
                     {"smooth_field", index_string(l.smooth, N)},
                     {"constrained", l.constrained},
                     {"met", l.met},
                     {"final", index_string(l.final, N)}});
  report["generator_loops"] = loops;
  report["smooth_field_solve"] = st.smooth_eigenvector ? "smallest eigenvector" : "linear";
  report["curvature_spread"] = {{"length", st.spread.length},
                                {"largest_transport_change_deg", st.spread.largest_change_deg},
                                {"largest_angle_defect_deg", st.spread.largest_defect_deg},
                                {"largest_spread_defect_deg", st.spread.largest_spread_deg},
                                {"held_vertices", st.spread.held_vertices}};
  json times = json::array();
  for (const auto& t : st.times) times.push_back({{"stage", t.stage}, {"seconds", t.seconds}});
  report["times"] = times;
  return report;
}

}  // namespace qr
