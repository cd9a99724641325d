#include "remesh/quadrangulate.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <queue>
#include <set>
#include <tuple>
#include <unordered_map>

namespace qr {
namespace {

constexpr int kFaceWeight = 8;        // a non-quad outweighs the irregular vertices a fix may cost
constexpr int kMaxPasses = 8;
constexpr size_t kEnumerate = 14;     // polygons up to this size: every quadrangulation is tried
constexpr int kStripDepth = 4;        // odd faces are paired through at most this many faces between
constexpr int kTraceLength = 24;      // faces crossed by a continued iso-line at most
constexpr size_t kStarFaces = 6;      // vertex stars up to this size are candidate patches
constexpr int kFoldCost = 3;          // per folded corner, like an irregular vertex
constexpr int kRelaxRounds = 3;       // rounds of smoothing of the all-quads pass's new vertices
constexpr int kStepCost = 2, kTurnCost = 8, kFoldedCost = 40, kBorderFactor = 3;  // dual paths' costs

// Adds n to the sum of vertex v, starting from zero (Vec3's default constructor leaves it
// uninitialized, which made the choices depend on the heap).
void accumulate(std::map<int, Vec3>& sums, int v, const Vec3& n) { sums.try_emplace(v, 0.0, 0.0, 0.0).first->second += n; }

std::uint64_t key(int a, int b) { return (std::uint64_t(std::uint32_t(a)) << 32) | std::uint32_t(b); }

// Cost of a face of n sides: 0 for a quad, one unit per pair of sides beyond (or short of) four.
int face_cost(size_t n) { return n == 4 ? 0 : kFaceWeight * int((std::abs(int(n) - 4) + 1) / 2); }

// Cost of a vertex in `faces` faces: 0 if regular, else growing with the square of its distance to
// regular (a valence 3 or 5 costs 5, a valence 2 or 6 costs 12: fixes may not pile up valences).
int vertex_cost(int faces, bool border) {
  if (faces == 0) return 0;
  const int dev = border ? (faces > 2 ? faces - 2 : 0) : std::abs(faces - 4);
  return dev == 0 ? 0 : 2 + dev + 2 * dev * dev;
}

class Editor {
 public:
  explicit Editor(QuadMesh& m) : mesh_(m), alive_(m.faces.size(), true), faces_of_(m.points.size()) {
    for (int f = 0; f < int(m.faces.size()); ++f) attach(f);
    // A replacement keeps its patch's boundary loop and the faces outside, so a vertex stays on
    // the border or off it; the vertices it adds are inside. Found once, not by scanning faces.
    for (int v = 0; v < int(m.points.size()); ++v) border_.push_back(find_border(v));
  }

  QuadrangulateStats stats;

  void run() {
    for (int pass = 0; pass < kMaxPasses; ++pass) {
      bool changed = false;
      const int n = int(mesh_.faces.size());
      for (int f = 0; f < n; ++f)
        if (alive_[f] && mesh_.faces[f].size() != 4) changed = improve_around(f) || changed;
      if (!changed) break;
    }
    stats.measured_polygons = measured_;
  }

  // cut_hexagons (quadrangulate.h). Not a step of run(): there the cut (2 x vertex_cost 5 = 10)
  // loses to the hexagon (8), and pricing the hexagon above 10 made vertex-star patches around it
  // win, which drop a vertex (spot: 0.87 -> 1.37 % Hausdorff on its first map). Of the three
  // diagonals the one whose quads have fewest folded corners (against the hexagon's normal), then
  // the best corner angles, then the first, is taken, and none whose quads turn against the hexagon.
  void cut_hexagons() {
    const int n = int(mesh_.faces.size());
    for (int f = 0; f < n; ++f) {
      if (!alive_[f] || mesh_.faces[f].size() != 6) continue;
      const std::vector<int> p = mesh_.faces[f];
      const Vec3 n_f = normal(p);
      auto regular = [&](int v) { return !border(v) && faces_of_[v].size() == 4; };
      auto halves = [&](int i) {  // the two quads of the diagonal from corner i to corner i + 3
        return std::vector<std::vector<int>>{{p[i], p[i + 1], p[i + 2], p[i + 3]},
                                             {p[i + 3], p[(i + 4) % 6], p[(i + 5) % 6], p[i]}};
      };
      std::optional<std::tuple<int, double, int>> best;  // folds, angles, first corner
      for (int i = 0; i < 3; ++i) {
        const int a = p[i], b = p[i + 3];
        if (!regular(a) || !regular(b) || face_of(a, b) >= 0 || face_of(b, a) >= 0) continue;
        const std::vector<std::vector<int>> quads = halves(i);
        if (!keeps_orientation({f}, quads)) continue;
        int folds = 0;
        const double angles = shape(quads[0], [&](int) { return n_f; }, &folds) +
                              shape(quads[1], [&](int) { return n_f; }, &folds);
        const std::tuple<int, double, int> c{folds, angles, i};
        if (!best || c < *best) best = c;
      }
      if (!best) continue;
      Choice cut;
      cut.faces = halves(std::get<2>(*best));
      apply(Patch{{f}, p, {}}, cut);
      ++stats.split_polygons;
    }
  }

  // make_all_quads (quadrangulate.h): merges, paths and splits, then the cuts.
  AllQuadsStats all_quads(const SurfaceTree* surface) {
    AllQuadsStats out;
    for (int f = 0; f < int(mesh_.faces.size()); ++f) out.odd_faces += alive_[f] && mesh_.faces[f].size() % 2 == 1;
    out.irregular_before = irregular();
    const int first_new = int(mesh_.points.size());
    merge_odd_neighbours(surface, out);
    split_dual_paths(surface, out);
    cut_even_polygons(surface, out);
    relax_new_points(surface, first_new);
    for (int f = 0; f < int(mesh_.faces.size()); ++f) out.left += alive_[f] && mesh_.faces[f].size() != 4;
    out.irregular_after = irregular();
    return out;
  }

  // Drops the replaced faces (the last edit: the editor's per-vertex faces are not renumbered);
  // the points and their numbers stay.
  void drop_dead_faces() {
    std::vector<std::vector<int>> faces;
    for (size_t f = 0; f < mesh_.faces.size(); ++f)
      if (alive_[f]) faces.push_back(std::move(mesh_.faces[f]));
    mesh_.faces = std::move(faces);
  }

  std::vector<int> compact() {
    drop_dead_faces();
    std::vector<int> index(mesh_.points.size(), -1);
    std::vector<Vec3> points;
    for (size_t v = 0; v < mesh_.points.size(); ++v)
      if (!faces_of_[v].empty()) {
        index[v] = int(points.size());
        points.push_back(mesh_.points[v]);
      }
    for (auto& f : mesh_.faces)
      for (int& v : f) v = index[v];
    mesh_.points = std::move(points);
    return index;
  }

 private:
  QuadMesh& mesh_;
  std::vector<bool> alive_;
  std::vector<std::vector<int>> faces_of_;     // per vertex: the live faces using it
  std::unordered_map<std::uint64_t, int> face_of_edge_;  // directed edge -> live face (lookups only)
  std::vector<bool> border_;                   // per vertex: on the mesh border
  mutable long long measured_ = 0;             // polygons whose shape was measured (the work)

  void attach(int f) {
    const auto& p = mesh_.faces[f];
    for (size_t i = 0; i < p.size(); ++i) {
      faces_of_[p[i]].push_back(f);
      face_of_edge_[key(p[i], p[(i + 1) % p.size()])] = f;
    }
  }
  void detach(int f) {
    const auto& p = mesh_.faces[f];
    for (size_t i = 0; i < p.size(); ++i) {
      auto& list = faces_of_[p[i]];
      list.erase(std::find(list.begin(), list.end(), f));
      face_of_edge_.erase(key(p[i], p[(i + 1) % p.size()]));
    }
    alive_[f] = false;
  }
  int face_of(int a, int b) const {
    const auto it = face_of_edge_.find(key(a, b));
    return it == face_of_edge_.end() ? -1 : it->second;
  }
  bool border(int v) const { return border_[v]; }
  bool find_border(int v) const {
    for (int f : faces_of_[v]) {
      const auto& p = mesh_.faces[f];
      const size_t n = p.size(), i = std::find(p.begin(), p.end(), v) - p.begin();
      if (face_of(p[(i + 1) % n], v) < 0 || face_of(v, p[(i + n - 1) % n]) < 0) return true;
    }
    return false;
  }

  // Newell normal of a polygon.
  Vec3 normal(const std::vector<int>& p) const {
    Vec3 n(0, 0, 0);
    for (size_t i = 0; i < p.size(); ++i) n += OpenMesh::cross(mesh_.points[p[i]], mesh_.points[p[(i + 1) % p.size()]]);
    return n;
  }

  // Whether each of `polygons` faces the way the replaced `faces` do together (their summed
  // Newell normal): the fold costs only see corners, and a replacement may flip a whole face.
  // Vertex indices past the mesh's points are taken from `extra`.
  bool keeps_orientation(const std::vector<int>& faces, const std::vector<std::vector<int>>& polygons,
                         const std::vector<Vec3>& extra = {}) const {
    auto point = [&](int v) { return v < int(mesh_.points.size()) ? mesh_.points[v] : extra[v - mesh_.points.size()]; };
    auto newell = [&](const std::vector<int>& p) {
      Vec3 n(0, 0, 0);
      for (size_t i = 0; i < p.size(); ++i) n += OpenMesh::cross(point(p[i]), point(p[(i + 1) % p.size()]));
      return n;
    };
    Vec3 total(0, 0, 0);
    for (int f : faces) total += newell(mesh_.faces[f]);
    for (const auto& p : polygons)
      if (OpenMesh::dot(newell(p), total) <= 0) return false;
    return true;
  }

  // Shape cost of a polygon: squared corner-angle deviations from the regular polygon's (in units
  // of a right angle); `folds` counts the corners turning against the reference normal at their vertex.
  double shape(const std::vector<int>& p, const std::function<Vec3(int)>& reference, int* folds) const {
    const size_t n = p.size();
    const double ideal = M_PI * double(n - 2) / double(n);
    ++measured_;
    double cost = 0;
    for (size_t i = 0; i < n; ++i) {
      const Vec3 x = mesh_.points[p[i]], a = mesh_.points[p[(i + n - 1) % n]] - x, b = mesh_.points[p[(i + 1) % n]] - x;
      const double la = a.norm(), lb = b.norm();
      if (la == 0 || lb == 0) {
        ++*folds;
        continue;
      }
      const double angle = std::acos(std::clamp(OpenMesh::dot(a, b) / (la * lb), -1.0, 1.0));
      cost += std::pow((angle - ideal) / (M_PI / 2), 2);
      if (OpenMesh::dot(OpenMesh::cross(b, a), reference(p[i])) <= 0) ++*folds;
    }
    return cost;
  }

  struct Patch {
    std::vector<int> faces;     // sorted
    std::vector<int> loop;      // boundary, in the faces' orientation
    std::vector<int> interior;  // vertices inside (removed by the replacement)
  };

  // The patch of `faces` if their union is a disk bounded by one simple loop.
  bool make_patch(std::vector<int> faces, Patch& patch) const {
    std::sort(faces.begin(), faces.end());
    faces.erase(std::unique(faces.begin(), faces.end()), faces.end());
    auto in = [&](int f) { return f >= 0 && std::binary_search(faces.begin(), faces.end(), f); };
    std::map<int, int> next;  // boundary: from -> to
    std::set<int> vertices;
    int edges2 = 0;  // twice the undirected edges (interior ones counted from both sides)
    for (int f : faces) {
      const auto& p = mesh_.faces[f];
      for (size_t i = 0; i < p.size(); ++i) {
        const int a = p[i], b = p[(i + 1) % p.size()];
        vertices.insert(a);
        if (in(face_of(b, a))) {
          ++edges2;
          continue;
        }
        edges2 += 2;
        if (!next.emplace(a, b).second) return false;  // the loop would visit a twice
      }
    }
    if (next.empty()) return false;
    std::vector<int> loop{next.begin()->first};
    for (int v = next.at(loop[0]); v != loop[0]; v = next.at(v)) {
      loop.push_back(v);
      if (loop.size() > next.size() || !next.count(v)) return false;
    }
    if (loop.size() != next.size()) return false;
    if (int(vertices.size()) - edges2 / 2 + int(faces.size()) != 1) return false;
    patch.faces = std::move(faces);
    patch.loop = std::move(loop);
    patch.interior.clear();
    for (int v : vertices)
      if (!next.count(v)) patch.interior.push_back(v);
    return true;
  }

  struct Choice {
    int topology = 0;
    double shape = 0;
    std::vector<std::vector<int>> faces;
    bool better(const Choice& o) const { return topology != o.topology ? topology < o.topology : shape < o.shape - 1e-12; }
  };

  // Best replacement of the patch (its topological cost includes the boundary vertices' new
  // valences), and the cost of the patch as it is.
  void evaluate(const Patch& patch, Choice& best, Choice& current) const {
    const auto& loop = patch.loop;
    const int m = int(loop.size());
    std::vector<int> outside(m), inside_now(m);
    std::vector<bool> on_border(m);
    for (int i = 0; i < m; ++i) {
      for (int f : faces_of_[loop[i]]) (std::binary_search(patch.faces.begin(), patch.faces.end(), f) ? inside_now[i] : outside[i])++;
      on_border[i] = border(loop[i]);
    }
    std::map<int, Vec3> reference;  // per vertex: the summed normals of its patch faces
    for (int f : patch.faces) {
      const Vec3 n = normal(mesh_.faces[f]);
      for (int v : mesh_.faces[f]) accumulate(reference, v, n);
    }
    auto ref = [&](int v) { return reference.count(v) ? reference.at(v) : Vec3(0, 0, 0); };
    current = {};
    for (int f : patch.faces) {
      int folds = 0;
      current.topology += face_cost(mesh_.faces[f].size());
      current.shape += shape(mesh_.faces[f], ref, &folds);
      current.topology += kFoldCost * folds;
    }
    for (int i = 0; i < m; ++i) current.topology += vertex_cost(outside[i] + inside_now[i], on_border[i]);
    for (int v : patch.interior) current.topology += vertex_cost(int(faces_of_[v].size()), border(v));

    // A diagonal may not duplicate an edge of the faces outside the patch (edges inside it vanish).
    auto in_patch = [&](int f) { return f < 0 || std::binary_search(patch.faces.begin(), patch.faces.end(), f); };
    auto allowed_diagonal = [&](int i, int j) {
      return (i + 1) % m == j || (j + 1) % m == i ||
             (in_patch(face_of(loop[i], loop[j])) && in_patch(face_of(loop[j], loop[i])));
    };
    auto vertices_of = [&](const std::vector<int>& f) {  // loop indices -> vertices
      std::vector<int> p;
      for (int i : f) p.push_back(loop[i]);
      return p;
    };

    best = current;
    best.faces.clear();

    // Large polygons: cut off the quad ear (a, b, c, d) whose two middle vertices end up nearest
    // regular (then the best-shaped one, then the first in loop order) until kEnumerate sides are
    // left. A cut changes only the three ears through its ends, so the ears' costs are kept in an
    // ordered set: O(m log m) for m sides, where re-costing every ear after every cut was O(m^2).
    std::vector<int> next(m), prev(m);
    for (int i = 0; i < m; ++i) next[i] = (i + 1) % m, prev[i] = (i + m - 1) % m;
    using Ear = std::tuple<int, double, int>;  // vertex costs and folds, angles, first vertex
    std::set<Ear> ears;
    std::vector<std::optional<Ear>> ear_at(m);  // the ear starting at each vertex, if allowed
    auto forget_ear = [&](int a) {
      if (ear_at[a]) ears.erase(*ear_at[a]);
      ear_at[a].reset();
    };
    auto cost_ear = [&](int a) {
      forget_ear(a);
      const int b = next[a], c = next[b], d = next[c];
      if (!allowed_diagonal(a, d)) return;
      int folds = 0;
      const double angles = shape({loop[a], loop[b], loop[c], loop[d]}, ref, &folds);
      ear_at[a] = Ear{vertex_cost(outside[b] + 1, on_border[b]) + vertex_cost(outside[c] + 1, on_border[c]) + kFoldCost * folds,
                      angles, a};
      ears.insert(*ear_at[a]);
    };
    std::vector<std::vector<int>> ear_faces;  // as loop indices
    std::vector<bool> kept(m, true);
    if (m > int(kEnumerate))
      for (int a = 0; a < m; ++a) cost_ear(a);
    for (int sides = m; sides > int(kEnumerate); sides -= 2) {
      if (ears.empty()) return;
      const int a = std::get<2>(*ears.begin()), b = next[a], c = next[b], d = next[c];
      ear_faces.push_back({a, b, c, d});
      for (int x : {b, c}) forget_ear(x), kept[x] = false;
      next[a] = d, prev[d] = a;
      for (int x : {prev[prev[a]], prev[a], a}) cost_ear(x);
    }
    std::vector<int> rest;
    for (int i = 0; i < m; ++i)
      if (kept[i]) rest.push_back(i);

    // The ear faces are fixed: their face costs, folds, shapes (summed first, as when every face was
    // summed at every leaf) and the costs of the vertices they close are counted once.
    std::vector<int> count(m);  // faces of the replacement at each loop vertex
    Choice ears_only;  // without faces: they are not copied at every leaf
    std::vector<std::vector<int>> ear_polygons;
    int ear_folds = 0;
    for (const auto& f : ear_faces) {
      ears_only.topology += face_cost(f.size());
      for (int i : f) ++count[i];
      ear_polygons.push_back(vertices_of(f));
      ears_only.shape += shape(ear_polygons.back(), ref, &ear_folds);
    }
    for (int i = 0; i < m; ++i)
      if (!kept[i]) ears_only.topology += vertex_cost(outside[i] + count[i], on_border[i]);
    // Every replacement keeps these ears, and improve_around refuses one with a face turned against
    // the patch: then the enumeration of the rest (thousands of polygon measurements) is not worth
    // doing. (blade at 5000 quads: a 571-gon closing a folded region, reached by the strips of
    // hundreds of odd faces around it, spent 44 s CPU here, each union's ears turned against its
    // normal; the output is the same.)
    if (!keeps_orientation(patch.faces, ear_polygons)) return;

    std::vector<std::vector<int>> faces, best_faces;  // of the rest, as loop indices
    bool found = false;
    auto consider = [&]() {
      Choice c = ears_only;
      for (const auto& f : faces) {
        c.topology += face_cost(f.size());
        for (int i : f) ++count[i];
      }
      for (int i : rest) c.topology += vertex_cost(outside[i] + count[i], on_border[i]);
      for (const auto& f : faces)
        for (int i : f) --count[i];
      if (found && c.topology > best.topology) return;
      int folds = ear_folds;
      for (const auto& f : faces) c.shape += shape(vertices_of(f), ref, &folds);
      c.topology += kFoldCost * folds;
      if (!found || c.better(best)) {
        best.topology = c.topology;
        best.shape = c.shape;
        best_faces = faces;
        found = true;
      }
    };

    // Every quadrangulation (with one triangle if the size is odd) of the rest: the face on the
    // base (i, j) of a chain of `rest` indices i..j, then the sub-chains.
    const int triangles = int(rest.size() % 2);
    std::vector<std::pair<int, int>> pending{{0, int(rest.size()) - 1}};
    std::function<void(int)> search = [&](int triangles_left) {
      if (pending.empty()) {
        consider();
        return;
      }
      const auto [i, j] = pending.back();
      pending.pop_back();
      if (j - i == 1) {
        search(triangles_left);
      } else {
        auto ok = [&](int x, int y) { return y - x == 1 || allowed_diagonal(rest[x], rest[y]); };
        for (int a = i + 1; a < j; ++a) {
          if (!ok(i, a)) continue;
          // Triangle (i, a, j).
          if (triangles_left > 0 && ok(a, j) && ((a - i) % 2 == 1) + ((j - a) % 2 == 1) == 2) {
            faces.push_back({rest[i], rest[a], rest[j]});
            pending.push_back({i, a});
            pending.push_back({a, j});
            search(triangles_left - 1);
            pending.pop_back();
            pending.pop_back();
            faces.pop_back();
          }
          for (int b = a + 1; b < j; ++b) {
            if (!ok(a, b) || !ok(b, j)) continue;
            const int odd = ((a - i) % 2 == 0) + ((b - a) % 2 == 0) + ((j - b) % 2 == 0);
            if (odd > triangles_left) continue;
            faces.push_back({rest[i], rest[a], rest[b], rest[j]});
            pending.push_back({i, a});
            pending.push_back({a, b});
            pending.push_back({b, j});
            search(triangles_left);
            for (int k = 0; k < 3; ++k) pending.pop_back();
            faces.pop_back();
          }
        }
      }
      pending.push_back({i, j});
    };
    if (rest.size() >= 3) search(triangles);
    if (!found) return;
    best.faces = std::move(ear_polygons);
    for (const auto& f : best_faces) best.faces.push_back(vertices_of(f));
  }

  bool apply(const Patch& patch, const Choice& choice) {
    for (int f : patch.faces) detach(f);
    for (const auto& p : choice.faces) {
      mesh_.faces.push_back(p);
      alive_.push_back(true);
      attach(int(mesh_.faces.size()) - 1);
    }
    ++stats.patches;
    stats.removed_vertices += int(patch.interior.size());
    return true;
  }

  // Vertices in faces whose valence is not regular (4 inside; 2, or 1 at a corner, on the border).
  int irregular() const {
    int count = 0;
    for (size_t v = 0; v < faces_of_.size(); ++v) {
      const int n = int(faces_of_[v].size());
      count += n > 0 && (border(int(v)) ? n > 2 : n != 4);
    }
    return count;
  }

  // Point p on the surface, unless its closest point there is more than `reach` away (a thin part's
  // other sheet): then p itself.
  static Vec3 onto(const SurfaceTree* surface, const Vec3& p, double reach) {
    if (!surface) return p;
    const Vec3 q = surface->closest_point(p);
    return (q - p).norm() <= reach ? q : p;
  }

  // Appends a point inside the mesh (a midpoint or a centre) and returns its index.
  int add_point(const Vec3& p, bool on_border) {
    mesh_.points.push_back(p);
    faces_of_.emplace_back();
    border_.push_back(on_border);
    return int(mesh_.points.size()) - 1;
  }

  // Replaces face f by `polygons` (no check).
  void replace(int f, const std::vector<std::vector<int>>& polygons) {
    detach(f);
    for (const auto& p : polygons) {
      mesh_.faces.push_back(p);
      alive_.push_back(true);
      attach(int(mesh_.faces.size()) - 1);
    }
  }

  // Merges adjacent odd faces whose union is a simple polygon with no vertex inside, leaving every
  // vertex off the border in at least three faces; unions of fewer sides first (two triangles: a
  // quad at once), then the better-shaped; two triangles only into a quad with no folded corner.
  // (Before the other steps: a merge costs no new vertex, and a path between neighbours would split
  // their shared edge, leaving a valence-2 vertex.)
  void merge_odd_neighbours(const SurfaceTree* surface, AllQuadsStats& out) {
    struct Merge {
      size_t sides;
      double shape;
      int f, g;
      std::vector<int> loop;
      bool operator<(const Merge& o) const { return std::tie(sides, shape, f, g) < std::tie(o.sides, o.shape, o.f, o.g); }
    };
    std::vector<Merge> merges;
    for (int f = 0; f < int(mesh_.faces.size()); ++f) {
      if (!alive_[f] || mesh_.faces[f].size() % 2 == 0) continue;
      for (int g : neighbours(f)) {
        if (g < f || mesh_.faces[g].size() % 2 == 0) continue;
        Patch patch;
        if (!make_patch({f, g}, patch) || !patch.interior.empty()) continue;
        bool thin = false;
        for (int v : patch.loop) {
          const auto& around = faces_of_[v];
          const bool both = std::count(around.begin(), around.end(), f) && std::count(around.begin(), around.end(), g);
          thin = thin || (both && !border(v) && around.size() < 4);
        }
        if (thin) continue;
        const Vec3 n = normal(mesh_.faces[f]) + normal(mesh_.faces[g]);
        int folds = 0;
        const double angles = shape(patch.loop, [&](int) { return n; }, &folds);
        if (patch.loop.size() == 4 && folds > 0) continue;
        // Nor may the union face against the surface where neither face did.
        if (turned(surface, {patch.loop}) > turned(surface, {mesh_.faces[f], mesh_.faces[g]})) continue;
        merges.push_back({patch.loop.size(), angles, f, g, patch.loop});
      }
    }
    std::sort(merges.begin(), merges.end());
    for (const Merge& m : merges) {
      if (!alive_[m.f] || !alive_[m.g]) continue;
      apply(Patch{{m.f, m.g}, m.loop, {}}, Choice{0, 0, {m.loop}});
      ++out.merged_pairs;
    }
  }

  // Whether a dual path that turns in quad g between its edges `shared` (the one g shares with
  // triangle t) and `other`, about their common corner v, can instead merge t into g: when v is
  // off the border in five faces and the shared edge's other end w off it in four. The union is the
  // pentagon (w, .., v, ..) whose corner w (now in three faces) lies opposite `other`: the path's
  // midpoint there, cut to w, brings w back to four, and v drops to four — the triangle's +1/4 and
  // v's -1/4 cancel, where the split path leaves v's valence 5, a valence 3 at the triangle's
  // midpoint and a 3/5 pair at the turn. Neither face may be turned, nor their union where they
  // are not.
  bool absorbs(const SurfaceTree* surface, int t, int g, int shared, int other) {
    const auto& p = mesh_.faces[g];
    if (p.size() != 4 || !alive_[t] || mesh_.faces[t].size() != 3) return false;
    const int v = other == (shared + 1) % 4 ? p[(shared + 1) % 4] : p[shared];
    const int w = v == p[shared] ? p[(shared + 1) % 4] : p[shared];
    if (face_of(p[(shared + 1) % 4], p[shared]) != t) return false;
    if (border(v) || faces_of_[v].size() != 5 || border(w) || faces_of_[w].size() != 4) return false;
    for (int x : mesh_.faces[t])
      if (x != v && x != w && std::count(p.begin(), p.end(), x)) return false;
    Patch patch;
    if (!make_patch({std::min(t, g), std::max(t, g)}, patch) || !patch.interior.empty() || patch.loop.size() != 5) return false;
    if (turned(surface, {patch.loop, mesh_.faces[t], p}) > 0) return false;
    // The two quads the cut from the path's midpoint m to w will make must keep the orientation, face
    // the surface and fold no corner, or cut_even_polygons makes a fan there instead (cow, knight).
    const int a = p[other], b = p[(other + 1) % 4];
    const int m = int(mesh_.points.size());
    const std::vector<Vec3> extra{(mesh_.points[a] + mesh_.points[b]) * 0.5};
    std::vector<int> hexagon;
    for (size_t i = 0; i < 5; ++i) {
      const int x = patch.loop[i], y = patch.loop[(i + 1) % 5];
      hexagon.push_back(x);
      if ((x == a && y == b) || (x == b && y == a)) hexagon.push_back(m);
    }
    const size_t i = std::find(hexagon.begin(), hexagon.end(), m) - hexagon.begin();
    if (hexagon.size() != 6 || hexagon[(i + 3) % 6] != w) return false;
    const std::vector<std::vector<int>> quads{{hexagon[i], hexagon[(i + 1) % 6], hexagon[(i + 2) % 6], w},
                                              {w, hexagon[(i + 4) % 6], hexagon[(i + 5) % 6], m}};
    if (!keeps_orientation({t, g}, quads, extra)) return false;
    mesh_.points.push_back(extra[0]);  // m measured in place, then taken back
    int folds = 0;
    const Vec3 n = normal(mesh_.faces[t]) + normal(p);
    for (const auto& q : quads) shape(q, [&](int) { return n; }, &folds);
    const bool facing = turned(surface, quads) == 0;
    mesh_.points.pop_back();
    return folds == 0 && facing;
  }

  // Joins each odd face (in face order) to the cheapest unpaired odd face or border edge by a dual
  // path (Dijkstra over (face, edge entered by) states) and splits the edges crossed an odd number
  // of times at their midpoints. A step into a face costs kStepCost; leaving an even face by any
  // edge but the one opposite the entry adds kTurnCost (the cut of a quad a path turns in leaves a
  // valence 3 and a valence 5 where a straight one leaves none); entering a face turned against
  // the surface adds kFoldedCost (its halves would stay turned). A border end serves one odd face
  // where a path to another serves two: its cost counts kBorderFactor times (the border takes the
  // odd one out, and odd faces near it). A turn next to an end triangle that `absorbs` instead
  // subtracts kTurnCost (two irregular vertices fewer than a straight end: the bonus makes the
  // search label-correcting, states are expanded again when reached cheaper); its triangle is then
  // merged into the quad, whose shared edge is not split, and both are closed to later paths. Not
  // in a quad crossed by an earlier path (its cut is no longer the one costed) or turned against
  // the surface.
  void split_dual_paths(const SurfaceTree* surface, AllQuadsStats& out) {
    const int n = int(mesh_.faces.size());
    std::vector<bool> paired(n, false), used(n, false), closed(n, false);
    std::map<std::uint64_t, int> crossings;  // undirected edge (low, high) -> paths across it, mod 2
    auto cross = [&](int a, int b) { crossings[key(std::min(a, b), std::max(a, b))] ^= 1; };
    std::vector<bool> folded(n, false);
    for (int f = 0; f < n; ++f) folded[f] = alive_[f] && turned(surface, {mesh_.faces[f]}) > 0;
    std::vector<std::pair<int, int>> merges;  // (triangle, quad)
    using State = std::pair<int, int>;                 // face, index of the edge it was entered by
    using Item = std::tuple<int, int, int, int>;       // cost, kind (0: a face, 1: a border end), face, edge
    struct Reached {
      int cost;
      State from;
      int a, b;           // the edge crossed
      int merge = -1;     // a triangle merged into `from`'s quad instead of crossing into it or out
    };
    for (int f = 0; f < n; ++f) {
      if (!alive_[f] || mesh_.faces[f].size() % 2 == 0 || paired[f]) continue;
      paired[f] = true;
      std::map<State, Reached> reached{{{f, -1}, {0, {-1, -1}, -1, -1}}};
      std::map<State, std::pair<int, int>> border_end;  // (face, border edge) -> cost, entry
      std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
      queue.push({0, 0, f, -1});
      std::optional<State> end;
      int border_edge = -1;
      while (!queue.empty()) {
        const auto [c, kind, g, e] = queue.top();
        queue.pop();
        if (kind == 1) {
          end = State{g, border_end.at({g, e}).second};
          border_edge = e;
          break;
        }
        if (reached.at({g, e}).cost < c) continue;
        if (g != f && mesh_.faces[g].size() % 2 == 1 && !paired[g]) {
          end = State{g, e};
          break;
        }
        const auto& p = mesh_.faces[g];
        const int m = int(p.size());
        const bool from_start = e >= 0 && reached.at({g, e}).from == State{f, -1};
        for (int j = 0; j < m; ++j) {
          if (j == e) continue;
          const int a = p[j], b = p[(j + 1) % m], h = face_of(b, a);
          const bool turn = e >= 0 && m % 2 == 0 && j != (e + m / 2) % m;
          int cost = c + kStepCost + (turn ? kTurnCost : 0);
          if (h < 0) {
            const auto it = border_end.find({g, j});
            if (it == border_end.end() || kBorderFactor * cost < it->second.first) {
              border_end[{g, j}] = {kBorderFactor * cost, e};
              queue.push({kBorderFactor * cost, 1, g, j});
            }
            continue;
          }
          if (closed[h]) continue;
          const bool target = mesh_.faces[h].size() % 2 == 1 && !paired[h];
          if (folded[h] && !target) cost += kFoldedCost;
          int merge = -1;
          if (turn && !used[g] && !folded[g]) {
            if (from_start && absorbs(surface, f, g, e, j)) merge = f;
            else if (target && absorbs(surface, h, g, j, e)) merge = h;
          }
          if (merge >= 0) cost -= 2 * kTurnCost;
          const auto& q = mesh_.faces[h];
          const State s{h, int(std::find(q.begin(), q.end(), b) - q.begin())};  // q[k] = b, q[k + 1] = a
          const auto it = reached.find(s);
          if (it == reached.end() || cost < it->second.cost) {
            reached[s] = {cost, {g, e}, a, b, merge};
            queue.push({cost, 0, s.first, s.second});
          }
        }
      }
      if (!end) continue;  // no partner: the face stays odd (counted in `left`)
      if (border_edge >= 0) {
        const auto& p = mesh_.faces[end->first];
        cross(p[border_edge], p[(border_edge + 1) % p.size()]);
        ++out.border_paths;
      } else {
        paired[end->first] = true;
        ++out.paths;
      }
      // The path's steps from its end back to f: edges[k] lies between faces[k] and faces[k + 1].
      std::vector<std::pair<int, int>> edges;
      std::vector<int> faces{end->first};
      std::vector<std::tuple<size_t, int, int>> path_merges;  // (edge not crossed, triangle, quad)
      for (State s = *end; s.first != f || s.second != -1;) {
        const Reached& r = reached.at(s);
        edges.push_back({r.a, r.b});
        faces.push_back(r.from.first);
        // The quad is the face stepped from; at the start the edge into it (the next step back)
        // is the one not crossed, at the end the one out of it.
        if (r.merge >= 0) path_merges.push_back({r.merge == f ? edges.size() : edges.size() - 1, r.merge, r.from.first});
        s = r.from;
      }
      std::vector<bool> skip(edges.size(), false);
      for (const auto& [i, t, g] : path_merges) {
        // The search may have reached the quad again by another way since: then the path does not
        // touch the triangle there, or passes the quad twice, and its edges are crossed as usual.
        const bool at_end = t == f ? i + 1 == edges.size() && faces[i + 1] == f : i == 0 && faces[0] == t;
        if (!at_end || faces[i + (t == f ? 0 : 1)] != g || std::count(faces.begin(), faces.end(), g) != 1) continue;
        skip[i] = true;
        merges.push_back({t, g});
        closed[t] = closed[g] = true;
      }
      for (size_t i = 0; i < edges.size(); ++i)
        if (!skip[i]) cross(edges[i].first, edges[i].second);
      for (int g : faces) used[g] = true;
    }
    for (const auto& [t, g] : merges) {
      Patch patch;
      make_patch({std::min(t, g), std::max(t, g)}, patch);
      apply(patch, Choice{0, 0, {patch.loop}});
      ++out.absorbed_corners;
    }
    std::unordered_map<std::uint64_t, int> midpoint;  // directed edge (both ways) -> new vertex
    for (const auto& [edge, odd] : crossings) {
      if (!odd) continue;
      const int a = int(edge >> 32), b = int(edge & 0xffffffffu);
      const Vec3 m = (mesh_.points[a] + mesh_.points[b]) * 0.5;
      const int v = add_point(onto(surface, m, 0.25 * (mesh_.points[a] - mesh_.points[b]).norm()),
                              face_of(a, b) < 0 || face_of(b, a) < 0);
      midpoint[key(a, b)] = midpoint[key(b, a)] = v;
      ++out.edges_split;
    }
    const int faces_now = int(mesh_.faces.size());
    for (int f = 0; f < faces_now; ++f) {
      if (!alive_[f]) continue;
      const std::vector<int> p = mesh_.faces[f];
      std::vector<int> q;
      for (size_t i = 0; i < p.size(); ++i) {
        q.push_back(p[i]);
        const auto it = midpoint.find(key(p[i], p[(i + 1) % p.size()]));
        if (it != midpoint.end()) q.push_back(it->second);
      }
      if (q.size() != p.size()) replace(f, {q});
    }
  }

  // A midpoint at a triangle's end is a corner of 180 degrees, a centre sits where the polygon's
  // corners average: the new vertices off the border move, in kRelaxRounds rounds, to the mean of
  // their neighbours along edges, then onto the surface, where none of their faces turns by more
  // than a right angle or comes to face against its normal before the move.
  void relax_new_points(const SurfaceTree* surface, int first_new) {
    for (int round = 0; round < kRelaxRounds; ++round)
      for (int v = first_new; v < int(mesh_.points.size()); ++v) {
        if (border(v) || faces_of_[v].empty()) continue;
        Vec3 sum(0, 0, 0);
        int count = 0;
        double reach = 0;
        std::vector<Vec3> normals;
        for (int f : faces_of_[v]) {
          const auto& p = mesh_.faces[f];
          const size_t n = p.size(), i = std::find(p.begin(), p.end(), v) - p.begin();
          for (int w : {p[(i + 1) % n], p[(i + n - 1) % n]}) {
            sum += mesh_.points[w];
            reach = std::max(reach, (mesh_.points[w] - mesh_.points[v]).norm());
          }
          count += 2;
          normals.push_back(normal(p));
        }
        const Vec3 old = mesh_.points[v];
        std::vector<std::vector<int>> around;
        for (int f : faces_of_[v]) around.push_back(mesh_.faces[f]);
        const int turned_before = turned(surface, around);
        mesh_.points[v] = onto(surface, sum / double(count), 0.5 * reach);
        bool ok = turned(surface, around) <= turned_before;
        for (size_t k = 0; k < faces_of_[v].size() && ok; ++k) ok = OpenMesh::dot(normal(mesh_.faces[faces_of_[v][k]]), normals[k]) > 0;
        if (!ok) mesh_.points[v] = old;
      }
  }

  // Polygons of `polygons` whose Newell normal points against the surface's normal at the
  // closest point to their centroid (none without a surface).
  int turned(const SurfaceTree* surface, const std::vector<std::vector<int>>& polygons) const {
    if (!surface) return 0;
    int count = 0;
    for (const auto& p : polygons) {
      int triangle = -1;
      surface->closest_point(polygon_centroid(mesh_, p), &triangle);
      count += OpenMesh::dot(normal(p), surface->normal(triangle)) <= 0;
    }
    return count;
  }

  // Cuts every even polygon beyond a quad: by its best quadrangulation by diagonals if one keeps the
  // orientation, else (or where that one has more faces turned against the surface) by the fan around
  // its projected centroid, the start corner whose quads are better shaped.
  void cut_even_polygons(const SurfaceTree* surface, AllQuadsStats& out) {
    const int n = int(mesh_.faces.size());
    for (int f = 0; f < n; ++f) {
      if (!alive_[f] || mesh_.faces[f].size() <= 4 || mesh_.faces[f].size() % 2 == 1) continue;
      Patch patch;
      std::optional<Choice> diagonals;
      if (make_patch({f}, patch)) {
        Choice best, current;
        evaluate(patch, best, current);
        bool quads = !best.faces.empty() && keeps_orientation(patch.faces, best.faces);
        for (const auto& q : best.faces) quads = quads && q.size() == 4;
        if (quads) diagonals = std::move(best);
      }
      const int diagonals_turned = diagonals ? turned(surface, diagonals->faces) : 0;
      if (diagonals && diagonals_turned == 0) {
        apply(patch, *diagonals);
        ++out.polygons_cut;
        continue;
      }
      const std::vector<int> p = mesh_.faces[f];
      const Vec3 n_f = normal(p);
      double reach = 0;
      const Vec3 c = polygon_centroid(mesh_, p);
      for (int v : p) reach = std::max(reach, (mesh_.points[v] - c).norm());
      const int centre = add_point(onto(surface, c, 0.5 * reach), false);
      auto fan = [&](size_t start) {
        std::vector<std::vector<int>> quads;
        for (size_t i = start; i < start + p.size(); i += 2)
          quads.push_back({p[i % p.size()], p[(i + 1) % p.size()], p[(i + 2) % p.size()], centre});
        return quads;
      };
      std::optional<std::tuple<int, double, size_t>> best;  // turned, shape, start
      for (size_t start : {size_t(0), size_t(1)}) {
        int folds = 0;
        double angles = 0;
        const auto quads = fan(start);
        for (const auto& q : quads) angles += shape(q, [&](int) { return n_f; }, &folds);
        const std::tuple<int, double, size_t> cost{turned(surface, quads), kFoldCost * folds + angles, start};
        if (!best || cost < *best) best = cost;
      }
      if (diagonals && diagonals_turned <= std::get<0>(*best)) {
        // The fan is no better: its centre (the last point, in no face) is taken back.
        mesh_.points.pop_back(), faces_of_.pop_back(), border_.pop_back();
        apply(patch, *diagonals);
        ++out.polygons_cut;
        continue;
      }
      replace(f, fan(std::get<2>(*best)));
      ++out.fans;
    }
  }

  // Faces adjacent to f across its edges, in order.
  std::vector<int> neighbours(int f) const {
    std::vector<int> out;
    const auto& p = mesh_.faces[f];
    for (size_t i = 0; i < p.size(); ++i) {
      const int g = face_of(p[(i + 1) % p.size()], p[i]);
      if (g >= 0 && std::find(out.begin(), out.end(), g) == out.end()) out.push_back(g);
    }
    return out;
  }

  // A pentagon whose corner v ends an iso-line (a T-junction: v has three faces) is the end of a
  // dislocation. The iso-line is continued from v across the pentagon and on straight through quads
  // (each split in two at the midpoints of the edges crossed) until it reaches a triangle (made a
  // quad) or another pentagon (made a hexagon, cut into two quads); only v and that far end change
  // valence. The cheapest such trace from the corners of pentagon f: the faces it replaces, the
  // new faces, the new points (appended to mesh_.points while the trace is considered).
  struct Trace {
    std::vector<int> faces;
    std::vector<std::vector<int>> polygons;
    std::vector<Vec3> points;
    int gain = 0;
    double shape = 0;
  };

  // Topological gain and shape of replacing `faces` by `polygons` (new vertices from first_new).
  std::pair<int, double> replacement(const std::vector<int>& faces, const std::vector<std::vector<int>>& polygons,
                                     int first_new) const {
    std::map<int, int> delta;
    std::map<int, Vec3> reference;
    int gain = 0;
    for (int f : faces) {
      gain += face_cost(mesh_.faces[f].size());
      const Vec3 n = normal(mesh_.faces[f]);
      for (int v : mesh_.faces[f]) {
        --delta[v];
        accumulate(reference, v, n);
      }
    }
    for (const auto& p : polygons) {
      gain -= face_cost(p.size());
      for (int v : p) ++delta[v];
    }
    for (const auto& [v, d] : delta) {
      if (v >= first_new) {
        gain -= vertex_cost(d, false);
        continue;
      }
      const int now = int(faces_of_[v].size());
      const bool b = border(v);
      gain += vertex_cost(now, b) - vertex_cost(now + d, b);
    }
    // A new vertex lies on an edge of two replaced faces: its reference is theirs.
    for (const auto& p : polygons)
      for (size_t i = 0; i < p.size(); ++i)
        if (p[i] >= first_new) {
          for (int v : {p[(i + 1) % p.size()], p[(i + p.size() - 1) % p.size()]})
            if (v < first_new && reference.count(v)) accumulate(reference, p[i], reference.at(v));
        }
    int folds = 0;
    double angles = 0;
    auto ref = [&](int v) { return reference.count(v) ? reference.at(v) : Vec3(0, 0, 0); };
    for (const auto& p : polygons) angles += shape(p, ref, &folds);
    int old_folds = 0;
    for (int f : faces) shape(mesh_.faces[f], ref, &old_folds);
    return {gain - kFoldCost * std::max(0, folds - old_folds), angles};
  }

  bool best_trace(int f, Trace& best) {
    const std::vector<int> start = mesh_.faces[f];
    auto at = [](const std::vector<int>& p, size_t i) { return p[i % p.size()]; };
    bool found = false;
    auto consider = [&](Trace& t) {
      const int first_new = int(mesh_.points.size());
      // The cut of the end face may not duplicate an edge that is not one of the replaced faces'
      // (the other new edges touch new vertices).
      for (const auto& p : t.polygons)
        for (size_t i = 0; i < p.size(); ++i) {
          const int a = p[i], b = p[(i + 1) % p.size()];
          if (a >= first_new || b >= first_new) continue;
          auto replaced = [&](int o) { return o >= 0 && std::find(t.faces.begin(), t.faces.end(), o) != t.faces.end(); };
          const int ab = face_of(a, b), ba = face_of(b, a);
          if (!replaced(ab) && !replaced(ba) && (ab >= 0 || ba >= 0)) return;
        }
      mesh_.points.insert(mesh_.points.end(), t.points.begin(), t.points.end());
      faces_of_.resize(mesh_.points.size());
      std::tie(t.gain, t.shape) = replacement(t.faces, t.polygons, first_new);
      mesh_.points.resize(first_new);
      faces_of_.resize(first_new);
      if (!found || t.gain > best.gain || (t.gain == best.gain && t.shape < best.shape)) {
        best = t;
        found = true;
      }
    };
    for (size_t k = 0; k < start.size(); ++k) {
      const int v = start[k];
      Trace t;
      auto midpoint = [&](int a, int b) {
        t.points.push_back((mesh_.points[a] + mesh_.points[b]) * 0.5);
        return int(mesh_.points.size() + t.points.size()) - 1;
      };
      // In the pentagon (v, p1, x, y, p4): v -> the midpoint m of (x, y), the edge in the current
      // face's orientation; the face across holds it as (y, x).
      int x = at(start, k + 2), y = at(start, k + 3), m = midpoint(x, y);
      t.faces.push_back(f);
      t.polygons.push_back({v, at(start, k + 1), x, m});
      t.polygons.push_back({m, y, at(start, k + 4), v});
      for (int steps = 0; steps < kTraceLength; ++steps) {
        const int g = face_of(y, x);
        if (g < 0 || std::find(t.faces.begin(), t.faces.end(), g) != t.faces.end()) break;
        const auto& p = mesh_.faces[g];
        const size_t n = p.size(), i = std::find(p.begin(), p.end(), y) - p.begin();  // p[i] = y, p[i+1] = x
        t.faces.push_back(g);
        if (n == 3) {  // (y, m, x, z): a quad
          t.polygons.push_back({y, m, x, at(p, i + 2)});
          consider(t);
        } else if (n == 5) {  // the hexagon (y, m, x, a, b, c): each of its three cuts
          const std::vector<int> h{y, m, x, at(p, i + 2), at(p, i + 3), at(p, i + 4)};
          for (size_t c = 0; c < 3; ++c) {
            Trace u = t;
            u.polygons.push_back({h[c], h[c + 1], h[c + 2], h[c + 3]});
            u.polygons.push_back({h[c + 3], h[(c + 4) % 6], h[(c + 5) % 6], h[c]});
            consider(u);
          }
        } else if (n == 4) {  // (y, x, a, b): split at the midpoint of (a, b), on across it
          const int a = at(p, i + 2), b = at(p, i + 3), m2 = midpoint(a, b);
          t.polygons.push_back({m, x, a, m2});
          t.polygons.push_back({m2, b, y, m});
          x = a, y = b, m = m2;
          continue;
        }
        break;
      }
    }
    return found;
  }

  // Candidate patches around the non-quad f; the best replacement that lowers the cost is applied.
  bool improve_around(int f) {
    std::vector<std::vector<int>> candidates{{f}};
    for (int g : neighbours(f)) candidates.push_back({f, g});
    for (int v : mesh_.faces[f])
      if (faces_of_[v].size() <= kStarFaces) candidates.push_back(faces_of_[v]);
    if (mesh_.faces[f].size() % 2 == 1) {  // strips to the nearest odd faces
      std::map<int, int> parent{{f, -1}};
      std::vector<int> layer{f};
      for (int depth = 0; depth <= kStripDepth && !layer.empty(); ++depth) {
        std::vector<int> next;
        for (int g : layer)
          for (int h : neighbours(g)) {
            if (parent.count(h)) continue;
            parent[h] = g;
            if (mesh_.faces[h].size() % 2 == 1) {
              std::vector<int> path;
              for (int x = h; x >= 0; x = parent[x]) path.push_back(x);
              candidates.push_back(path);
            } else {
              next.push_back(h);
            }
          }
        layer = std::move(next);
      }
    }
    // The stars of a large polygon's corners are often the polygon alone: each patch is costed once
    // (in the order found, which decides ties).
    std::set<std::vector<int>> seen;
    Patch best_patch;
    Choice best;
    int best_gain = 0;
    for (auto c : candidates) {
      std::sort(c.begin(), c.end());
      if (!seen.insert(c).second) continue;
      Patch patch;
      if (!make_patch(c, patch)) continue;
      Choice choice, current;
      evaluate(patch, choice, current);
      if (choice.faces.empty() || !keeps_orientation(patch.faces, choice.faces)) continue;
      const int gain = current.topology - choice.topology;
      if (gain > best_gain || (gain == best_gain && gain > 0 && choice.shape < best.shape)) {
        best_gain = gain;
        best = std::move(choice);
        best_patch = std::move(patch);
      }
    }
    Trace trace;
    const bool tr = mesh_.faces[f].size() == 5 && best_trace(f, trace);
    if (tr && trace.gain > best_gain && keeps_orientation(trace.faces, trace.polygons, trace.points)) {
      mesh_.points.insert(mesh_.points.end(), trace.points.begin(), trace.points.end());
      faces_of_.resize(mesh_.points.size());
      border_.resize(mesh_.points.size(), false);
      for (int g : trace.faces) detach(g);
      for (const auto& p : trace.polygons) {
        mesh_.faces.push_back(p);
        alive_.push_back(true);
        attach(int(mesh_.faces.size()) - 1);
      }
      ++stats.traces;
      stats.paired_odd_faces += 2;
      return true;
    }
    if (best_gain <= 0) return false;
    int odd_before = 0, odd_after = 0;
    for (int g : best_patch.faces) odd_before += mesh_.faces[g].size() % 2;
    for (const auto& p : best.faces) odd_after += p.size() % 2;
    stats.paired_odd_faces += std::max(0, odd_before - odd_after);
    if (best_patch.faces.size() == 1 && mesh_.faces[f].size() >= 6) ++stats.split_polygons;
    return apply(best_patch, best);
  }
};

}  // namespace

std::vector<int> improve_quads(QuadMesh& mesh, QuadrangulateStats* stats) {
  Editor editor(mesh);
  editor.run();
  if (stats) *stats = editor.stats;
  return editor.compact();
}

AllQuadsStats make_all_quads(QuadMesh& mesh, const SurfaceTree* surface) {
  Editor editor(mesh);
  const AllQuadsStats stats = editor.all_quads(surface);
  editor.drop_dead_faces();
  return stats;
}

int cut_hexagons(QuadMesh& mesh) {
  Editor editor(mesh);
  editor.cut_hexagons();
  editor.drop_dead_faces();
  return editor.stats.split_polygons;
}

}  // namespace qr
