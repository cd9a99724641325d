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
};

// Puts back the moved vertices that let an input sample get farther from the quads than any was
// before the pass (a vertex moved off a tip it sampled): the moved corners of the polygon nearest
// each such sample, until none is; after kMaxRestores such rounds, every vertex. Returns whether
// any vertex was put back.
bool restore_uncovered(QuadMesh& mesh, const std::vector<Vec3>& start, std::vector<bool>& moved,
                       const std::vector<Vec3>& samples, double before) {
  constexpr int kMaxRestores = 8;
  const double limit = before * (1 + 1e-9);  // the two trees' roundings
  for (int round = 0;; ++round) {
    const SurfaceTree quads(mesh);
    const std::vector<double> distances = quads.distances(samples);
    std::vector<bool> back(mesh.points.size(), false);
    bool any = false;
    for (std::size_t i = 0; i < samples.size(); ++i) {
      if (distances[i] <= limit) continue;
      int polygon = -1;
      quads.closest_point(samples[i], &polygon);
      if (polygon < 0) continue;
      for (const int v : mesh.faces[polygon])
        if (moved[v]) back[v] = any = true;
    }
    if (!any) return round > 0;
    const bool all = round == kMaxRestores;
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
    // The region: the bad faces' vertices and `growth` rings of faces around them.
    std::set<int> region;
    for (const int f : bad) region.insert(mesh.faces[f].begin(), mesh.faces[f].end());
    for (int ring = 0; ring < growth; ++ring) {
      std::set<int> grown = region;
      for (const int v : region)
        for (const int f : u.faces_of[v]) grown.insert(mesh.faces[f].begin(), mesh.faces[f].end());
      region = std::move(grown);
    }
    for (const int v : region)
      if (!u.still[v] && u.move(v)) moved[v] = true;
    bad = count(stats.flipped_after, stats.degenerate_after);
    if (int(bad.size()) >= bad_count && ++growth > kMaxGrowth) break;
    bad_count = std::min(bad_count, int(bad.size()));
  }
  // The moves watched the quads -> input samples around each vertex; the input -> quads maximum
  // is watched here, over the whole mesh, once (a tree of the quads before and after).
  if (std::find(moved.begin(), moved.end(), true) != moved.end()) {
    const std::vector<Vec3> samples = surface_samples(measured);
    QuadMesh original = mesh;
    original.points = u.start;
    const double before = SurfaceTree(original).max_distance(samples);
    if (restore_uncovered(mesh, u.start, moved, samples, before)) bad = count(stats.flipped_after, stats.degenerate_after);
    // Putting back a vertex whose neighbours moved may turn faces again: then nothing is kept.
    if (int(bad.size()) > stats.flipped_before + stats.degenerate_before) {
      mesh.points = u.start;
      std::fill(moved.begin(), moved.end(), false);
      count(stats.flipped_after, stats.degenerate_after);
    }
  }
  stats.moved_vertices = int(std::count(moved.begin(), moved.end(), true));
  return stats;
}

}  // namespace qr
