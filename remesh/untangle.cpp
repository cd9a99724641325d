#include "remesh/untangle.h"
#include "remesh/metrics.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <set>
#include <utility>

namespace qr {

namespace {

// The region grows by one ring after each round that leaves no fewer bad faces than the best so
// far, at most kMaxGrowth times (then the pass stops); at most kMaxRounds rounds in all.
constexpr int kMaxGrowth = 3;
constexpr int kMaxRounds = 12;
// A move may take the samples around a vertex this many mean edges from the surface (when they were
// nearer): a quarter edge is below the Hausdorff distance of the meshes at 5000 quads (0.3..1.5 h).
constexpr double kDistanceSlack = 0.25;
// No vertex ends farther than this many of its first mean edge lengths from where it started: the
// input points it sampled (a tip, a corner snapped onto) stay within that of the quads.
constexpr double kMoveLimit = 0.35;
// The joint moves (Untangler::joint): descent steps, the corner area aimed at (in squared mean
// edges) and the weight of the squared displacement from the start (idem) in the energy.
constexpr int kJointSteps = 40;
constexpr double kJointMargin = 0.05;
constexpr double kJointAnchor = 0.01;
// A joint move may take a vertex this many of its first mean edge lengths from its start.
constexpr double kJointLimit = 0.6;
// The joint moves' regions: the clusters of bad faces with 0, 1, ..., kJointRings rings of faces
// around them, that sequence kJointPasses times (a second pass: tower_holes 18 -> 14 flipped at
// 5000 quads, a third changed nothing on 11 meshes).
constexpr int kJointRings = 2;
constexpr int kJointPasses = 2;

// A constraint a x + b y + c t + d >= 0 of the kernel's largest-circle programme.
struct Constraint {
  double a, b, c, d;
};

// Maximizes t subject to `constraints` (the last four bound x and y, so the optimum is a vertex of
// the feasible polytope): every triple of constraints taken as equalities, the feasible solution
// of largest t kept (the first of equal ones). Returns false when none is feasible.
bool largest_margin(const std::vector<Constraint>& constraints, double& x, double& y, double& t) {
  bool found = false;
  const std::size_t n = constraints.size();
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j)
      for (std::size_t k = j + 1; k < n; ++k) {
        const Constraint& p = constraints[i];
        const Constraint& q = constraints[j];
        const Constraint& r = constraints[k];
        const double det = p.a * (q.b * r.c - q.c * r.b) - p.b * (q.a * r.c - q.c * r.a) + p.c * (q.a * r.b - q.b * r.a);
        if (std::abs(det) < 1e-14) continue;
        // Cramer's rule for [a b c] (x y t) = -d.
        const double sx = -(p.d * (q.b * r.c - q.c * r.b) - p.b * (q.d * r.c - q.c * r.d) + p.c * (q.d * r.b - q.b * r.d)) / det;
        const double sy = -(p.a * (q.d * r.c - q.c * r.d) - p.d * (q.a * r.c - q.c * r.a) + p.c * (q.a * r.d - q.d * r.a)) / det;
        const double st = -(p.a * (q.b * r.d - q.d * r.b) - p.b * (q.a * r.d - q.d * r.a) + p.d * (q.a * r.b - q.b * r.a)) / det;
        if (found && st <= t) continue;
        bool feasible = true;
        for (const Constraint& s : constraints) {
          const double scale = std::abs(s.d) + std::abs(s.a * sx) + std::abs(s.b * sy) + std::abs(s.c * st);
          if (s.a * sx + s.b * sy + s.c * st + s.d < -1e-9 * std::max(scale, 1e-300)) {
            feasible = false;
            break;
          }
        }
        if (!feasible) continue;
        x = sx, y = sy, t = st, found = true;
      }
  return found;
}

struct Untangler {
  QuadMesh& mesh;
  const SurfaceTree& input;
  const SurfaceTree& judged;                     // the surface the faces are judged and measured against
  double diagonal = 0;                           // of the quads' bounding box (degenerate_face)
  std::vector<std::vector<int>> faces_of;        // vertex -> faces around it
  std::vector<bool> still;                       // border, fixed or repeated in a face
  std::vector<Vec3> start;                       // the positions before the pass
  std::vector<double> reach;                     // kMoveLimit mean edges, at the first visit (-1 before)

  // The input normal at the face's centroid (the metrics' reference for "flipped").
  Vec3 face_reference(int f) const {
    int triangle = -1;
    judged.closest_point(polygon_centroid(mesh, mesh.faces[f]), &triangle);
    return triangle < 0 ? Vec3(0, 0, 0) : judged.normal(triangle);
  }
  bool degenerate(int f) const { return degenerate_face(mesh, mesh.faces[f], diagonal); }
  bool flipped(int f) const { return flipped_face(mesh, mesh.faces[f], judged); }
  bool bad(int f) const { return degenerate(f) || flipped(f); }

  // Bad faces around v and the smallest of their areas against their input normals, relative to
  // the squared perimeter (scale-free).
  std::pair<int, double> judge(int v) const {
    int count = 0;
    double smallest = HUGE_VAL;
    for (const int f : faces_of[v]) {
      if (bad(f)) ++count;
      const auto& face = mesh.faces[f];
      double perimeter = 0;
      for (std::size_t i = 0; i < face.size(); ++i) perimeter += (mesh.points[face[(i + 1) % face.size()]] - mesh.points[face[i]]).norm();
      smallest = std::min(smallest, OpenMesh::dot(polygon_normal(mesh, face), face_reference(f)) / std::max(perimeter * perimeter, 1e-300));
    }
    return {count, smallest};
  }

  // The largest distance to the input of the edge midpoints and centroids of the faces around v.
  double sample_distance(int v) const {
    double largest = 0;
    for (const int f : faces_of[v]) {
      const auto& face = mesh.faces[f];
      largest = std::max(largest, judged.distance(polygon_centroid(mesh, face)));
      for (std::size_t i = 0; i < face.size(); ++i) {
        const int a = face[i], b = face[(i + 1) % face.size()];
        if (a == v || b == v) largest = std::max(largest, judged.distance((mesh.points[a] + mesh.points[b]) / 2));
      }
    }
    return largest;
  }

  double mean_edge(int v) const {
    double sum = 0;
    int n = 0;
    for (const int f : faces_of[v]) {
      const auto& face = mesh.faces[f];
      const auto at = std::find(face.begin(), face.end(), v) - face.begin();
      sum += (mesh.points[face[(at + 1) % face.size()]] - mesh.points[v]).norm();
      ++n;
    }
    return n ? sum / n : 0;
  }

  // Tries to move v into the centre of its kernel; returns whether it moved.
  bool move(int v) {
    const Vec3 p0 = mesh.points[v];
    const double edge = mean_edge(v);
    if (edge <= 0) return false;
    if (reach[v] < 0) reach[v] = kMoveLimit * edge;
    int triangle = -1;
    input.closest_point(p0, &triangle);
    if (triangle < 0) return false;
    const Vec3 n = input.normal(triangle);
    // An orthonormal basis of the tangent plane.
    const Vec3 helper = std::abs(n[0]) < 0.6 ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
    const Vec3 e1 = OpenMesh::cross(n, helper).normalized(), e2 = OpenMesh::cross(n, e1);
    // Each face's doubled area against its normal m is affine in v: moving v adds
    // dot(cross(v, next - prev), m), so its half-plane is K + gx x + gy y >= 0 with g = cross(next - prev, m).
    std::vector<Constraint> constraints;
    for (const int f : faces_of[v]) {
      const auto& face = mesh.faces[f];
      const auto at = std::find(face.begin(), face.end(), v) - face.begin();
      const Vec3 next = mesh.points[face[(at + 1) % face.size()]], prev = mesh.points[face[(at + face.size() - 1) % face.size()]];
      const Vec3 m = face_reference(f);
      const Vec3 g = OpenMesh::cross(next - prev, m);
      const double gx = OpenMesh::dot(g, e1), gy = OpenMesh::dot(g, e2), w = std::hypot(gx, gy);
      if (w <= 1e-12 * edge) continue;  // v's position does not change this face's area
      constraints.push_back({gx, gy, -w, OpenMesh::dot(polygon_normal(mesh, face), m)});
    }
    if (constraints.empty()) return false;
    // The square of half-diagonal 0.9 `reach` about the start, in the plane (the projection onto
    // the input may add a little).
    const double box = 0.9 * reach[v] / std::sqrt(2.0);
    const double cx = OpenMesh::dot(start[v] - p0, e1), cy = OpenMesh::dot(start[v] - p0, e2);
    constraints.push_back({-1, 0, 0, cx + box});
    constraints.push_back({1, 0, 0, box - cx});
    constraints.push_back({0, -1, 0, cy + box});
    constraints.push_back({0, 1, 0, box - cy});
    double x = 0, y = 0, t = 0;
    if (!largest_margin(constraints, x, y, t) || (x == 0 && y == 0)) return false;
    int landed = -1;
    const Vec3 q = input.closest_point(p0 + e1 * x + e2 * y, &landed);
    if (landed < 0 || OpenMesh::dot(input.normal(landed), n) <= 0 || (q - start[v]).norm() > reach[v]) return false;
    const auto [bad_before, smallest_before] = judge(v);
    const double distance_before = sample_distance(v);
    mesh.points[v] = q;
    const auto [bad_after, smallest_after] = judge(v);
    const bool better = bad_after < bad_before || (bad_after == bad_before && bad_after > 0 && smallest_after > smallest_before);
    if (better && sample_distance(v) <= std::max(distance_before, kDistanceSlack * edge)) return true;
    mesh.points[v] = p0;
    return false;
  }

  // The signed doubled area of the corner triangle (v, next, prev) of face f at position `at`,
  // against normal m.
  double corner_area(const std::vector<int>& face, std::size_t at, const Vec3& m) const {
    const Vec3& v = mesh.points[face[at]];
    const Vec3& next = mesh.points[face[(at + 1) % face.size()]];
    const Vec3& prev = mesh.points[face[(at + face.size() - 1) % face.size()]];
    return OpenMesh::dot(OpenMesh::cross(next - v, prev - v), m);
  }

  // The energy of the joint moves over `faces`: for every corner whose doubled area against its
  // face's input normal (face_reference, at the face's current centroid) is a < kJointMargin
  // squared `edge`s, (kJointMargin - a / edge^2)^2; plus kJointAnchor times the squared
  // displacements of `free` from their start, in squared `edge`s (a modified-area penalty in the
  // spirit of Escobar et al.'s untangling, with the reference normals the metrics judge by).
  // With `gradient` (sized as mesh.points), adds the energy's gradient to it (the normals taken
  // as constant).
  double joint_energy(const std::vector<int>& faces, const std::vector<int>& free, double edge,
                      std::vector<Vec3>* gradient) const {
    const double scale = 1 / (edge * edge);
    double energy = 0;
    for (const int f : faces) {
      const auto& face = mesh.faces[f];
      const Vec3 m = face_reference(f);
      for (std::size_t at = 0; at < face.size(); ++at) {
        const double shortfall = kJointMargin - corner_area(face, at, m) * scale;
        if (shortfall <= 0) continue;
        energy += shortfall * shortfall;
        if (!gradient) continue;
        // d a / d v = cross(next - prev, m), d a / d next = cross(prev - v, m), d a / d prev = cross(m, next - v).
        const int v = face[at], next = face[(at + 1) % face.size()], prev = face[(at + face.size() - 1) % face.size()];
        const double w = -2 * shortfall * scale;
        (*gradient)[v] += OpenMesh::cross(mesh.points[next] - mesh.points[prev], m) * w;
        (*gradient)[next] += OpenMesh::cross(mesh.points[prev] - mesh.points[v], m) * w;
        (*gradient)[prev] += OpenMesh::cross(m, mesh.points[next] - mesh.points[v]) * w;
      }
    }
    for (const int v : free) {
      const Vec3 d = mesh.points[v] - start[v];
      energy += kJointAnchor * d.sqrnorm() * scale;
      if (gradient) (*gradient)[v] += d * (2 * kJointAnchor * scale);
    }
    return energy;
  }

  // Among `faces`: the flipped ones, the degenerate ones, and those with a corner of negative area
  // against their input normal.
  std::array<int, 3> region_counts(const std::vector<int>& faces) const {
    int flipped_faces = 0, degenerate_faces = 0, folded = 0;
    for (const int f : faces) {
      flipped_faces += flipped(f);
      degenerate_faces += degenerate(f);
      const auto& face = mesh.faces[f];
      const Vec3 m = face_reference(f);
      for (std::size_t at = 0; at < face.size(); ++at)
        if (corner_area(face, at, m) < 0) {
          ++folded;
          break;
        }
    }
    return {flipped_faces, degenerate_faces, folded};
  }

  // Moves the free vertices among `region` together, for a fold several vertices deep where no
  // single vertex's kernel is in reach: descent on joint_energy over the faces around them, each
  // step within the input's tangent planes, then onto the input, each vertex within kJointLimit
  // of its first mean edge of its start, the step halved until the energy drops. Kept when those
  // faces count fewer bad ones and no more with a negative corner (no bowtie made), every moved
  // vertex's closest triangle faces the way it did, and their edge midpoints and centroids stay
  // within max(before, min(0.25 mean edge, `distance_limit`)) of the input (`distance_limit`:
  // the mesh's quads -> input maximum before the joint moves, so that it cannot grow). Returns
  // the vertices moved (none when not kept).
  std::vector<int> joint(const std::set<int>& region, double distance_limit) {
    std::vector<int> free;
    for (const int v : region)
      if (!still[v]) free.push_back(v);
    if (free.empty()) return {};
    std::set<int> around;
    double edge = 0;
    std::vector<double> limit;
    for (const int v : free) {
      around.insert(faces_of[v].begin(), faces_of[v].end());
      const double e = mean_edge(v);
      if (reach[v] < 0) reach[v] = kMoveLimit * e;
      limit.push_back(reach[v] / kMoveLimit * kJointLimit);
      edge += e;
    }
    edge /= double(free.size());
    if (edge <= 0) return {};
    const std::vector<int> faces(around.begin(), around.end());
    const auto [flipped_before, degenerate_before, folded_before] = region_counts(faces);
    double distance_before = 0;
    for (const int v : free) distance_before = std::max(distance_before, sample_distance(v));
    std::vector<Vec3> before(free.size()), facing(free.size());
    for (std::size_t i = 0; i < free.size(); ++i) {
      before[i] = mesh.points[free[i]];
      int triangle = -1;
      input.closest_point(before[i], &triangle);
      facing[i] = triangle < 0 ? Vec3(0, 0, 0) : input.normal(triangle);
    }
    std::vector<Vec3> gradient(mesh.points.size(), Vec3(0, 0, 0)), current(free.size());
    double step = 0;
    double energy = joint_energy(faces, free, edge, nullptr);
    for (int iteration = 0; iteration < kJointSteps && energy > 0; ++iteration) {
      for (const int v : free) gradient[v] = Vec3(0, 0, 0);
      joint_energy(faces, free, edge, &gradient);
      // The gradient within each vertex's tangent plane.
      double largest = 0;
      for (const int v : free) {
        int triangle = -1;
        input.closest_point(mesh.points[v], &triangle);
        if (triangle >= 0) gradient[v] -= input.normal(triangle) * OpenMesh::dot(gradient[v], input.normal(triangle));
        largest = std::max(largest, gradient[v].norm());
      }
      if (largest <= 0) break;
      if (step == 0) step = 0.1 * edge / largest;  // the first step moves a vertex a tenth of an edge at most
      for (std::size_t i = 0; i < free.size(); ++i) current[i] = mesh.points[free[i]];
      bool descended = false;
      for (int halving = 0; halving < 8 && !descended; ++halving, step /= 2) {
        for (std::size_t i = 0; i < free.size(); ++i) {
          const int v = free[i];
          Vec3 q = input.closest_point(current[i] - gradient[v] * step);
          const double away = (q - start[v]).norm();
          if (away > limit[i]) q = input.closest_point(start[v] + (q - start[v]) * (limit[i] / away));
          mesh.points[v] = q;
        }
        const double trial = joint_energy(faces, free, edge, nullptr);
        if (trial < energy) energy = trial, descended = true;
      }
      if (!descended) {
        for (std::size_t i = 0; i < free.size(); ++i) mesh.points[free[i]] = current[i];
        break;
      }
      step *= 4;  // undo the last halving and try a larger step next
    }
    const auto [flipped_after, degenerate_after, folded_after] = region_counts(faces);
    bool kept = flipped_after + degenerate_after < flipped_before + degenerate_before && flipped_after <= flipped_before &&
                degenerate_after <= degenerate_before && folded_after <= folded_before;
    double distance_after = 0;
    for (std::size_t i = 0; kept && i < free.size(); ++i) {
      int triangle = -1;
      input.closest_point(mesh.points[free[i]], &triangle);
      kept = triangle >= 0 && OpenMesh::dot(input.normal(triangle), facing[i]) > 0;
      distance_after = std::max(distance_after, sample_distance(free[i]));
    }
    if (kept && distance_after <= std::max(distance_before, std::min(kDistanceSlack * edge, distance_limit))) {
      std::vector<int> moved;
      for (std::size_t i = 0; i < free.size(); ++i)
        if (mesh.points[free[i]] != before[i]) moved.push_back(free[i]);
      return moved;
    }
    for (std::size_t i = 0; i < free.size(); ++i) mesh.points[free[i]] = before[i];
    return {};
  }
};

// The vertices of the `bad` faces and of `rings` rings of faces around them (`faces_of`: vertex ->
// faces around it).
std::set<int> grown_region(const QuadMesh& mesh, const std::vector<std::vector<int>>& faces_of, const std::vector<int>& bad,
                           int rings) {
  std::set<int> region;
  for (const int f : bad) region.insert(mesh.faces[f].begin(), mesh.faces[f].end());
  for (int ring = 0; ring < rings; ++ring) {
    std::set<int> grown = region;
    for (const int v : region)
      for (const int f : faces_of[v]) grown.insert(mesh.faces[f].begin(), mesh.faces[f].end());
    region = std::move(grown);
  }
  return region;
}

// `region` split into its parts connected through faces, in the order of their smallest vertex.
std::vector<std::set<int>> clusters(const QuadMesh& mesh, const std::vector<std::vector<int>>& faces_of,
                                    const std::set<int>& region) {
  std::vector<std::set<int>> parts;
  std::set<int> seen;
  for (const int root : region) {
    if (!seen.insert(root).second) continue;
    std::set<int> part{root};
    std::vector<int> stack{root};
    while (!stack.empty()) {
      const int v = stack.back();
      stack.pop_back();
      for (const int f : faces_of[v])
        for (const int w : mesh.faces[f])
          if (region.count(w) && seen.insert(w).second) part.insert(w), stack.push_back(w);
    }
    parts.push_back(std::move(part));
  }
  return parts;
}

// Puts back the moved vertices that let an input sample get farther from the quads than any was
// with the vertices at `start` (a vertex moved off a tip it sampled): the moved corners of the polygon nearest each such
// sample, or when it has none and `rings` > 0 (a joint move opened the gap from further away) the
// moved vertices of the faces within `rings` rings of it (`faces_of`: vertex -> faces around it),
// back to `start`, until no sample is farther; after kMaxRestores such rounds, or when a far
// sample has no moved vertex within `rings` rings, every vertex. Returns whether any vertex was
// put back.
bool restore_uncovered(QuadMesh& mesh, const std::vector<std::vector<int>>& faces_of, const std::vector<Vec3>& start,
                       std::vector<bool>& moved, const std::vector<Vec3>& samples, int rings) {
  constexpr int kMaxRestores = 8;
  QuadMesh original = mesh;
  original.points = start;
  const double before = SurfaceTree(original).max_distance(samples);
  const double limit = before * (1 + 1e-9);  // the two trees' roundings
  const std::vector<int> order = spatial_order(samples);
  for (int round = 0;; ++round) {
    std::vector<bool> back(mesh.points.size(), false);
    bool any = false, unexplained = false;
    for (const SurfaceTree::Far& far : SurfaceTree(mesh).farther_than(samples, order, limit)) {
      const int polygon = far.polygon;
      if (polygon < 0) continue;
      bool found = false;
      for (const int v : mesh.faces[polygon])
        if (moved[v]) back[v] = found = true;
      if (!found && rings > 0) {
        for (const int v : grown_region(mesh, faces_of, {polygon}, rings))
          if (moved[v]) back[v] = found = true;
        unexplained = unexplained || !found;
      }
      any = any || found;
    }
    if (!any && !unexplained) return round > 0;
    const bool all = round == kMaxRestores || unexplained;
    for (std::size_t v = 0; v < mesh.points.size(); ++v)
      if (moved[v] && (all || back[v])) {
        mesh.points[v] = start[v];
        moved[v] = false;
      }
    if (all) return true;
  }
}

}  // namespace

UntangleStats untangle(QuadMesh& mesh, const SurfaceTree& input, const TriMesh& measured,
                       const SurfaceTree& measured_tree, const std::vector<bool>& fixed) {
  UntangleStats stats;
  Untangler u{mesh, input, measured_tree, bbox_diagonal(mesh.points), {}, {}, mesh.points,
              std::vector<double>(mesh.points.size(), -1)};
  auto count = [&](int& flipped, int& degenerate) {
    flipped = degenerate = 0;
    std::vector<int> bad;
    for (int f = 0; f < int(mesh.faces.size()); ++f) {
      const bool d = u.degenerate(f), fl = u.flipped(f);
      degenerate += d, flipped += fl;
      if (d || fl) bad.push_back(f);
    }
    return bad;
  };
  std::vector<int> bad = count(stats.flipped_before, stats.degenerate_before);
  stats.flipped_after = stats.flipped_before, stats.degenerate_after = stats.degenerate_before;
  if (bad.empty()) return stats;

  u.faces_of.assign(mesh.points.size(), {});
  u.still.assign(mesh.points.size(), false);
  std::set<std::pair<int, int>> directed;
  for (int f = 0; f < int(mesh.faces.size()); ++f) {
    const auto& face = mesh.faces[f];
    for (std::size_t i = 0; i < face.size(); ++i) {
      if (std::find(u.faces_of[face[i]].begin(), u.faces_of[face[i]].end(), f) == u.faces_of[face[i]].end())
        u.faces_of[face[i]].push_back(f);
      else
        u.still[face[i]] = true;  // repeated in this face: its corners are ambiguous
      directed.insert({face[i], face[(i + 1) % face.size()]});
    }
  }
  for (const auto& [a, b] : directed)
    if (!directed.count({b, a})) u.still[a] = u.still[b] = true;
  for (std::size_t v = 0; v < fixed.size() && v < mesh.points.size(); ++v)
    if (fixed[v]) u.still[v] = true;

  std::vector<bool> moved(mesh.points.size(), false);
  int growth = 0;
  int bad_count = int(bad.size());
  while (stats.rounds < kMaxRounds && !bad.empty()) {
    ++stats.rounds;
    for (const int v : grown_region(mesh, u.faces_of, bad, growth))
      if (!u.still[v] && u.move(v)) moved[v] = true;
    bad = count(stats.flipped_after, stats.degenerate_after);
    if (int(bad.size()) >= bad_count && ++growth > kMaxGrowth) break;
    bad_count = std::min(bad_count, int(bad.size()));
  }
  // The moves watched the quads -> input samples around each vertex; the input -> quads maximum
  // is watched here, over the whole mesh, once (a tree of the quads before and after).
  std::vector<Vec3> samples;
  if (std::find(moved.begin(), moved.end(), true) != moved.end()) {
    samples = surface_samples(measured);
    if (restore_uncovered(mesh, u.faces_of, u.start, moved, samples, 0)) bad = count(stats.flipped_after, stats.degenerate_after);
    // Putting back a vertex whose neighbours moved may turn faces again: then nothing is kept.
    if (int(bad.size()) > stats.flipped_before + stats.degenerate_before) {
      mesh.points = u.start;
      std::fill(moved.begin(), moved.end(), false);
      bad = count(stats.flipped_after, stats.degenerate_after);
    }
  }
  // The folds left: each cluster of bad faces sharing vertices moves jointly (Untangler::joint),
  // alone, then with one ring of faces around it, then two, twice over. Kept only when fewer faces
  // are bad in all and neither distance of the metrics grows: the quads -> input samples of each
  // cluster stay within the farthest of the whole mesh, and the input -> quads samples that got
  // farther than the farthest put back the joint moves around them, as above.
  if (!bad.empty()) {
    const std::vector<Vec3> single = mesh.points;  // after the single-vertex moves
    const std::vector<bool> moved_single = moved;
    const int bad_single = int(bad.size());
    const int flipped_single = stats.flipped_after, degenerate_single = stats.degenerate_after;
    std::vector<Vec3> quad_samples = single;
    for (const auto& face : mesh.faces) {
      for (std::size_t i = 0; i < face.size(); ++i) quad_samples.push_back((single[face[i]] + single[face[(i + 1) % face.size()]]) / 2);
      quad_samples.push_back(polygon_centroid(mesh, face));  // (mesh.points are `single` here)
    }
    const double farthest = measured_tree.max_distance(quad_samples);
    std::vector<bool> moved_jointly(mesh.points.size(), false);
    // A pass after one that fixed nothing would repeat it.
    for (int pass = 0, bad_before_pass = bad_single + 1; pass < kJointPasses && int(bad.size()) < bad_before_pass; ++pass) {
      bad_before_pass = int(bad.size());
      for (int rings = 0; rings <= kJointRings && !bad.empty(); ++rings) {
        for (const std::set<int>& region : clusters(mesh, u.faces_of, grown_region(mesh, u.faces_of, bad, rings)))
          for (const int v : u.joint(region, farthest)) moved_jointly[v] = true;
        bad = count(stats.flipped_after, stats.degenerate_after);
      }
    }
    if (std::find(moved_jointly.begin(), moved_jointly.end(), true) != moved_jointly.end()) {
      if (samples.empty()) samples = surface_samples(measured);
      if (restore_uncovered(mesh, u.faces_of, single, moved_jointly, samples, 2))
        bad = count(stats.flipped_after, stats.degenerate_after);
    }
    if (int(bad.size()) < bad_single && stats.flipped_after <= flipped_single && stats.degenerate_after <= degenerate_single) {
      for (std::size_t v = 0; v < moved.size(); ++v) moved[v] = moved[v] || moved_jointly[v];
    } else {
      mesh.points = single;
      moved = moved_single;
      stats.flipped_after = flipped_single, stats.degenerate_after = degenerate_single;
    }
  }
  stats.moved_vertices = int(std::count(moved.begin(), moved.end(), true));
  return stats;
}

}  // namespace qr
