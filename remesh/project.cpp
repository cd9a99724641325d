#include "remesh/project.h"
#include "param/parallel_chunks.h"

#include <CGAL/AABB_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/Simple_cartesian.h>
#include <boost/iterator/counting_iterator.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>

namespace qr {

namespace {
using Kernel = CGAL::Simple_cartesian<double>;
using Triangle = Kernel::Triangle_3;

// The tree's triangles as corner indices into one point array (24 bytes a triangle and the points,
// where CGAL's triangle primitive stores 72 and an iterator): the input's tree is built when
// quadremesh's memory peaks (igea: 14 MB less). Triangle t's datum is made from its corners when
// the tree asks; its reference point is its first corner, as CGAL's triangle primitive's.
struct Triangles {
  std::vector<Kernel::Point_3> points;
  std::vector<std::array<int, 3>> corners;
  Triangle operator[](int t) const {
    const auto& c = corners[t];
    return {points[c[0]], points[c[1]], points[c[2]]};
  }
};
struct TriangleMap {
  using key_type = int;
  using value_type = Triangle;
  using reference = Triangle;
  using category = boost::readable_property_map_tag;
  const Triangles* triangles;
  friend Triangle get(const TriangleMap& m, int t) { return (*m.triangles)[t]; }
};
struct FirstCornerMap {
  using key_type = int;
  using value_type = Kernel::Point_3;
  using reference = const Kernel::Point_3&;
  using category = boost::readable_property_map_tag;
  const Triangles* triangles;
  friend const Kernel::Point_3& get(const FirstCornerMap& m, int t) { return m.triangles->points[m.triangles->corners[t][0]]; }
};
using Primitive = CGAL::AABB_primitive<int, TriangleMap, FirstCornerMap, CGAL::Tag_true, CGAL::Tag_false>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;
Kernel::Point_3 to_cgal(const Vec3& p) { return {p[0], p[1], p[2]}; }
Vec3 to_vec3(const Kernel::Point_3& p) { return Vec3(p.x(), p.y(), p.z()); }

// The unit normal of the triangle a, b, c (zero when degenerate).
Vec3 unit_normal(const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 n = OpenMesh::cross(b - a, c - a);
  return n.norm() > 0 ? n / n.norm() : n;
}
}  // namespace

// A TriMesh's tree has one triangle per face, in face order: `owner`, `first` and the normals stay
// empty (the identity, and the triangle's own normal), 32 bytes a face less (35 MB at 1M faces,
// where the tree's construction makes quadremesh's peak).
struct SurfaceTree::Impl {
  Triangles triangles;
  std::vector<int> owner;  // polygon of each triangle (empty: triangle t is face t)
  std::vector<int> first;  // first triangle of each polygon, and their number at the end (empty: as owner)
  Tree tree;
  void build() {
    const int n = static_cast<int>(triangles.corners.size());
    if (!first.empty()) first.push_back(n);
    tree.insert(boost::counting_iterator<int>(0), boost::counting_iterator<int>(n), TriangleMap{&triangles},
                FirstCornerMap{&triangles});
    tree.accelerate_distance_queries();
  }
};

// Reserved and filled without a per-face vector: at 1M faces the growing vectors took a quarter of
// the construction (the tree itself is built at the first query).
SurfaceTree::SurfaceTree(const TriMesh& mesh) : impl_(std::make_unique<Impl>()) {
  Triangles& t = impl_->triangles;
  t.points.reserve(mesh.n_vertices());
  for (auto v : mesh.vertices()) t.points.push_back(to_cgal(mesh.point(v)));
  t.corners.reserve(mesh.n_faces());
  for (auto f : mesh.faces()) {
    const auto h = face_halfedges(mesh, f);
    // The corners in the face-vertex circulator's order.
    t.corners.push_back({mesh.to_vertex_handle(h[0]).idx(), mesh.to_vertex_handle(h[1]).idx(), mesh.to_vertex_handle(h[2]).idx()});
  }
  impl_->build();
}

SurfaceTree::SurfaceTree(const QuadMesh& mesh) : impl_(std::make_unique<Impl>()) {
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    const auto& face = mesh.faces[f];
    Vec3 n(0, 0, 0);
    for (size_t i = 0; i < face.size(); ++i)
      n += OpenMesh::cross(mesh.points[face[i]], mesh.points[face[(i + 1) % face.size()]]);
    normals_.push_back(n.norm() > 0 ? n / n.norm() : n);
    impl_->first.push_back(static_cast<int>(impl_->triangles.corners.size()));
    for (size_t i = 1; i + 1 < face.size(); ++i) {
      impl_->triangles.corners.push_back({face[0], face[i], face[i + 1]});
      impl_->owner.push_back(int(f));
    }
  }
  for (const Vec3& p : mesh.points) impl_->triangles.points.push_back(to_cgal(p));
  impl_->build();
}

SurfaceTree::~SurfaceTree() = default;

Vec3 SurfaceTree::closest_point(const Vec3& p, int* triangle) const {
  const auto [point, t] = impl_->tree.closest_point_and_primitive(to_cgal(p));
  if (triangle) *triangle = impl_->owner.empty() ? t : impl_->owner[t];
  return to_vec3(point);
}

double SurfaceTree::polygon_distance(const Vec3& p, int polygon) const {
  const Kernel::Point_3 q = to_cgal(p);
  const bool own = impl_->first.empty();
  double d = HUGE_VAL;
  for (int t = own ? polygon : impl_->first[polygon]; t < (own ? polygon + 1 : impl_->first[polygon + 1]); ++t)
    d = std::min(d, CGAL::squared_distance(q, impl_->triangles[t]));
  return std::sqrt(d);
}

Vec3 SurfaceTree::normal(int triangle) const {
  if (!normals_.empty()) return normals_[triangle];
  const Triangle t = impl_->triangles[triangle];
  return unit_normal(to_vec3(t.vertex(0)), to_vec3(t.vertex(1)), to_vec3(t.vertex(2)));
}

std::vector<double> SurfaceTree::distances(const std::vector<Vec3>& points) const {
  std::vector<double> d(points.size());
  for_each_chunk(points.size(), [&](int, std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) d[i] = distance(points[i]);
  }, kTreeQueriesSerialBelow);
  return d;
}

// The absolute part of the margin below which a polygon's distance bounds the tree's, whatever
// the rounding of either: relative to the coordinates' magnitude (the relative part, 1e-9, is the
// callers').
double SurfaceTree::rounding_slack(const std::vector<Vec3>& points) const {
  double magnitude = 0;
  const Triangles& triangles = impl_->triangles;
  for (const auto& corners : triangles.corners)
    for (const int c : corners) {
      const Kernel::Point_3& q = triangles.points[c];
      magnitude = std::max({magnitude, std::abs(q.x()), std::abs(q.y()), std::abs(q.z())});
    }
  for (const Vec3& p : points) magnitude = std::max(magnitude, p.l8_norm());
  return 1e-12 * magnitude;
}

double SurfaceTree::max_distance(const std::vector<Vec3>& points) const {
  const double slack = rounding_slack(points);
  std::array<double, chunk_count> part{};
  const std::vector<int> order = spatial_order(points);
  for_each_chunk(points.size(), [&](int c, std::size_t begin, std::size_t end) {
    int near = -1;  // polygon nearest the last point queried
    for (std::size_t k = begin; k < end; ++k) {
      const Vec3& p = points[order[k]];
      if (near >= 0 && polygon_distance(p, near) < part[c] * (1 - 1e-9) - slack) continue;
      part[c] = std::max(part[c], (closest_point(p, &near) - p).norm());
    }
  }, kTreeQueriesSerialBelow);
  return *std::max_element(part.begin(), part.end());
}

std::vector<SurfaceTree::Far> SurfaceTree::farther_than(const std::vector<Vec3>& points, const std::vector<int>& order,
                                                       double limit, std::vector<int>* nearest, double* largest) const {
  const double settled = limit * (1 - 1e-9) - rounding_slack(points);
  std::array<std::vector<Far>, chunk_count> part;
  std::array<double, chunk_count> part_largest{};
  // A point the bound settles is not farther whichever polygon settled it: the result is that of
  // one pass in any order.
  for_each_chunk(points.size(), [&](int c, std::size_t begin, std::size_t end) {
    int near = -1;  // polygon nearest the last point queried
    for (std::size_t k = begin; k < end; ++k) {
      const int i = order[k];
      const Vec3& p = points[i];
      if (nearest && (*nearest)[i] >= 0 && polygon_distance(p, (*nearest)[i]) < settled) {
        near = (*nearest)[i];
        continue;
      }
      if (near >= 0 && polygon_distance(p, near) < settled) {
        if (nearest) (*nearest)[i] = near;
        continue;
      }
      const double d = (closest_point(p, &near) - p).norm();
      if (nearest) (*nearest)[i] = near;
      part_largest[c] = std::max(part_largest[c], d);
      if (d > limit) part[c].push_back({i, d, near});
    }
  }, kTreeQueriesSerialBelow);
  std::vector<Far> result;
  for (int c = 0; c < chunk_count; ++c) result.insert(result.end(), part[c].begin(), part[c].end());
  std::sort(result.begin(), result.end(), [](const Far& a, const Far& b) { return a.point < b.point; });
  if (largest) *largest = *std::max_element(part_largest.begin(), part_largest.end());
  return result;
}

std::vector<int> spatial_order(const std::vector<Vec3>& points) {
  Vec3 lo(HUGE_VAL, HUGE_VAL, HUGE_VAL), hi(-HUGE_VAL, -HUGE_VAL, -HUGE_VAL);
  for (const Vec3& p : points) lo.minimize(p), hi.maximize(p);
  const double extent = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
  constexpr double kCells = (1 << 21) - 1;
  const double scale = extent > 0 ? kCells / extent : 0;
  // Bit i of x goes to bit 3 i of the result.
  auto spread = [](std::uint64_t x) {
    x &= 0x1fffff;
    x = (x | x << 32) & 0x1f00000000ffffULL;
    x = (x | x << 16) & 0x1f0000ff0000ffULL;
    x = (x | x << 8) & 0x100f00f00f00f00fULL;
    x = (x | x << 4) & 0x10c30c30c30c30c3ULL;
    x = (x | x << 2) & 0x1249249249249249ULL;
    return x;
  };
  std::vector<std::pair<std::uint64_t, int>> keyed(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    std::uint64_t code = 0;
    for (int a = 0; a < 3; ++a) {
      // Within [0, kCells] for finite points (the mesh loaders refuse non-finite coordinates).
      const double cell = std::clamp((points[i][a] - lo[a]) * scale, 0.0, kCells);
      code |= spread(static_cast<std::uint64_t>(cell)) << a;
    }
    keyed[i] = {code, static_cast<int>(i)};
  }
  std::sort(keyed.begin(), keyed.end());
  std::vector<int> order(points.size());
  for (std::size_t i = 0; i < keyed.size(); ++i) order[i] = keyed[i].second;
  return order;
}

std::vector<Vec3> surface_samples(const TriMesh& mesh) {
  std::vector<Vec3> samples;
  samples.reserve(mesh.n_vertices() + mesh.n_faces());
  for (const auto v : mesh.vertices()) samples.push_back(mesh.point(v));
  for (const auto f : mesh.faces()) samples.push_back(mesh.calc_face_centroid(f));
  return samples;
}

void project_onto(QuadMesh& quads, const SurfaceTree& input) {
  for_each_chunk(quads.points.size(), [&](int, std::size_t begin, std::size_t end) {
    for (std::size_t v = begin; v < end; ++v) quads.points[v] = input.closest_point(quads.points[v]);
  }, kTreeQueriesSerialBelow);
}

int limit_distance(QuadMesh& quads, const SurfaceTree& reference, double max_distance) {
  int moved = 0;
  for (auto& p : quads.points) {
    const Vec3 c = reference.closest_point(p);
    const double d = (p - c).norm();
    if (d <= max_distance) continue;
    p = c + (p - c) * (max_distance / d);
    ++moved;
  }
  return moved;
}

void smooth_on_surface(QuadMesh& quads, const SurfaceTree& input, int iterations, double step) {
  const double kSameSide = std::cos(M_PI / 6);
  // Neighbours from the polygon edges; a vertex is on the border when one of its edges has one face.
  std::map<std::pair<int, int>, int> edge_faces;
  for (const auto& face : quads.faces)
    for (size_t i = 0; i < face.size(); ++i) {
      const int a = face[i], b = face[(i + 1) % face.size()];
      ++edge_faces[{std::min(a, b), std::max(a, b)}];
    }
  std::vector<std::vector<int>> neighbours(quads.points.size());
  std::vector<bool> fixed(quads.points.size(), false);
  for (const auto& [e, n] : edge_faces) {
    neighbours[e.first].push_back(e.second);
    neighbours[e.second].push_back(e.first);
    if (n != 2) fixed[e.first] = fixed[e.second] = true;
  }
  // The move towards the centroid is made tangential (its component along the input's normal at
  // the vertex removed): the centroid of a vertex's neighbours lies inside a convex bump, and its
  // closest point slides the vertex off the bump's top, so plain Laplacian smoothing flattens tips
  // and ridges that extraction had sampled (camelhead: input -> quads 1.0% -> 1.8% of the diagonal).
  // A move whose closest point's normal turns by more than 30 degrees is refused: it would slide
  // the vertex over a rim (spot's ears: input -> quads 2.8% -> 4.0%) or onto another sheet.
  for (int it = 0; it < iterations; ++it) {
    // Each vertex moves from the previous iteration's positions (a Jacobi step), so the vertices
    // are independent: in chunks on the cores (param/parallel_chunks.h), with the same result as
    // in order.
    std::vector<Vec3> next = quads.points;
    std::vector<Vec3> normal(next.size());
    for_each_chunk(next.size(), [&](int, std::size_t begin, std::size_t end) {
      for (std::size_t v = begin; v < end; ++v) {
        int here = -1;
        input.closest_point(quads.points[v], &here);
        normal[v] = input.normal(here);
      }
    }, kTreeQueriesSerialBelow);
    for_each_chunk(next.size(), [&](int, std::size_t begin, std::size_t end) {
      for (std::size_t v = begin; v < end; ++v) {
        if (fixed[v] || neighbours[v].empty()) continue;
        const Vec3& p = quads.points[v];
        const Vec3& n = normal[v];
        // A vertex whose neighbours' normals turn by more than 45 degrees samples a tip or a rim
        // (curvature radius below the quads' size): it stays.
        bool tip = false;
        for (int w : neighbours[v]) tip = tip || OpenMesh::dot(normal[w], n) < std::cos(M_PI / 4);
        if (tip) continue;
        Vec3 c(0, 0, 0);
        for (int w : neighbours[v]) c += quads.points[w];
        c /= double(neighbours[v].size());
        int there = -1;
        const Vec3 move = (c - p) - n * OpenMesh::dot(c - p, n);
        const Vec3 q = input.closest_point(p + move * step, &there);
        if (OpenMesh::dot(input.normal(there), n) > kSameSide) next[v] = q;
      }
    }, kTreeQueriesSerialBelow);
    quads.points = std::move(next);
  }
}

namespace {

// Corner i of `face` is convex about the normal n and neither sharper than 15 nor flatter than 165 degrees.
bool good_corner(const QuadMesh& quads, const std::vector<int>& face, size_t i, const Vec3& n) {
  const size_t k = face.size();
  const Vec3& p = quads.points[face[i]];
  const Vec3 a = quads.points[face[(i + 1) % k]] - p, b = quads.points[face[(i + k - 1) % k]] - p;
  return OpenMesh::dot(OpenMesh::cross(a, b), n) > std::sin(M_PI / 12) * a.norm() * b.norm() * n.norm();
}

// The polygon faces the same way as the input at its centroid's closest point.
bool faces_input(const QuadMesh& quads, const std::vector<int>& face, const Vec3& n, const SurfaceTree& input) {
  int triangle = -1;
  input.closest_point(polygon_centroid(quads, face), &triangle);
  return OpenMesh::dot(n, input.normal(triangle)) > 0;
}

// Distances to the input of the edge midpoints and the centroid of `face` (the samples the metrics take).
double face_gap(const QuadMesh& quads, const std::vector<int>& face, const SurfaceTree& input) {
  double gap = 0;
  for (size_t i = 0; i < face.size(); ++i)
    gap = std::max(gap, input.distance((quads.points[face[i]] + quads.points[face[(i + 1) % face.size()]]) / 2));
  return std::max(gap, input.distance(polygon_centroid(quads, face)));
}

// The input's `samples` (surface_samples, made once per snap_to_missed_points, not per round, and
// `order`, their spatial_order) farther than `tolerance` from the quads, farthest first (ties in
// input order); `largest` receives the largest distance of all when there is such a gap, else a
// distance of at most `tolerance` (all that snap_to_missed_points compares it with needs). By
// SurfaceTree::farther_than, which settles most points without a tree query (igea 1.07M at 10k
// quads: 1.6M queries, 1.2 s, before); `nearest` holds its hints from round to round, where the
// quads barely moved: the 400k skull at 10k quads queried 150k of its 600k points in every
// round, then in the first round only, and 0.6-2.8k after. Which points are gaps, their distances
// and polygons (tree queries) and so the moves do not depend on these bounds.
std::vector<SurfaceTree::Far> gaps(const QuadMesh& quads, const std::vector<Vec3>& samples, const std::vector<int>& order,
                                   double tolerance, double& largest, std::vector<int>& nearest) {
  std::vector<SurfaceTree::Far> result = SurfaceTree(quads).farther_than(samples, order, tolerance, &nearest, &largest);
  std::stable_sort(result.begin(), result.end(), [](const auto& a, const auto& b) { return a.distance > b.distance; });
  return result;
}

}  // namespace

int snap_to_missed_points(QuadMesh& quads, const TriMesh& input, const SurfaceTree& input_tree,
                          const std::vector<bool>& fixed, double tolerance, int rounds) {
  if (quads.faces.empty()) return 0;
  // A vertex is tried for at most this many gaps a round. Where the quads lie far from the input
  // nearly every input point is a gap and the same few vertices were tried for each, at a cost
  // that grows with their valence: m3x10_screw's PGP quads at 5000 (368 faces, a vertex of valence
  // 112) had 19000 gaps, up to 14175 tries of one vertex a round, 82 s; at 64 tries 1 s, at 256
  // 4 s. On quads that fit, a vertex is a candidate at most 31 times a round on 15 of the 16
  // regression meshes of docs/remesh.md (session 13), 64 or more on rocker_arm; 64 changed
  // armadillo's and skull's placements at 5000 quads (armadillo's uniform map 1.33 -> 1.66 %),
  // 256 leaves them as unbounded.
  constexpr int kMaxTriesPerRound = 256;
  const double kMaxTurn = std::cos(M_PI / 3);
  std::vector<std::vector<int>> faces_of(quads.points.size());
  for (size_t f = 0; f < quads.faces.size(); ++f)
    for (int v : quads.faces[f]) faces_of[v].push_back(int(f));
  const std::vector<Vec3> original = quads.points;
  std::vector<bool> held = fixed;  // a vertex moved onto a point stays there
  held.resize(quads.points.size(), false);
  double first_largest = 0, largest = 0;
  int moves = 0;
  // Per face, its gap and whether it faces the input before the moves: a face changes only when a
  // vertex of it moves, which makes all its vertices busy for the rest of the round, and a refused
  // move puts its vertex back; so each is computed once a round (NaN, -1: not yet this round).
  std::vector<double> gap_before;
  std::vector<signed char> facing_before;
  // Moves v to p if the faces around v stay valid (see the header), else leaves it.
  auto try_move = [&](int v, const Vec3& p) {
    std::vector<Vec3> normals;
    std::vector<double> face_gaps;
    std::vector<std::vector<bool>> good;  // per face: its corners, then whether it faces the input
    for (int f : faces_of[v]) {
      const auto& face = quads.faces[f];
      normals.push_back(polygon_normal(quads, face));
      if (std::isnan(gap_before[f])) gap_before[f] = face_gap(quads, face, input_tree);
      face_gaps.push_back(std::max(tolerance, gap_before[f]));
      good.emplace_back(face.size() + 1);
      for (size_t c = 0; c < face.size(); ++c) good.back()[c] = good_corner(quads, face, c, normals.back());
      if (facing_before[f] < 0) facing_before[f] = faces_input(quads, face, normals.back(), input_tree);
      good.back()[face.size()] = facing_before[f] == 1;
    }
    const Vec3 before = quads.points[v];
    quads.points[v] = p;
    for (size_t i = 0; i < faces_of[v].size(); ++i) {
      const auto& face = quads.faces[faces_of[v][i]];
      const Vec3 n = polygon_normal(quads, face);
      bool valid = OpenMesh::dot(n, normals[i]) > kMaxTurn * n.norm() * normals[i].norm();
      for (size_t c = 0; c < face.size() && valid; ++c) valid = !good[i][c] || good_corner(quads, face, c, n);
      valid = valid && (!good[i][face.size()] || faces_input(quads, face, n, input_tree));
      if (!valid || face_gap(quads, face, input_tree) > face_gaps[i]) {
        quads.points[v] = before;
        return false;
      }
    }
    return true;
  };
  const std::vector<Vec3> samples = surface_samples(input);
  const std::vector<int> sample_order = spatial_order(samples);
  std::vector<int> nearest(samples.size(), -1);  // gaps()' hints
  for (int round = 0; round <= rounds; ++round) {
    const std::vector<SurfaceTree::Far> missed = gaps(quads, samples, sample_order, tolerance, largest, nearest);
    if (round == 0) first_largest = largest;
    if (round == rounds || missed.empty()) break;
    std::vector<bool> busy(quads.points.size(), false);  // on a face whose vertex moved this round
    gap_before.assign(quads.faces.size(), std::numeric_limits<double>::quiet_NaN());
    facing_before.assign(quads.faces.size(), -1);
    std::vector<int> tries(quads.points.size(), 0);  // moves tried this round, per vertex
    for (const SurfaceTree::Far& gap : missed) {
      const Vec3& point = samples[gap.point];
      // The vertices of the closest polygon that may move, nearest first; the first valid move is made.
      std::vector<int> order;
      for (int v : quads.faces[gap.polygon])
        if (!held[v] && !busy[v] && tries[v] < kMaxTriesPerRound) order.push_back(v);
      std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
        return (quads.points[a] - point).sqrnorm() < (quads.points[b] - point).sqrnorm();
      });
      const auto it = std::find_if(order.begin(), order.end(), [&](int v) { return ++tries[v], try_move(v, point); });
      if (it == order.end()) continue;
      const int best = *it;
      ++moves;
      held[best] = true;
      for (int f : faces_of[best])
        for (int v : quads.faces[f]) busy[v] = true;
    }
  }
  if (largest > first_largest) {  // a move opened a larger gap than it closed
    quads.points = original;
    return 0;
  }
  return moves;
}

}  // namespace qr
