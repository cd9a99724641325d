// Closest points on a surface (CGAL AABB tree) and the projection of a quad mesh back onto the input.
#pragma once
#include "field/mesh.h"
#include "remesh/quad_mesh.h"
#include <cstddef>
#include <memory>
#include <vector>

namespace qr {

// AABB tree over triangles (a TriMesh, or the fan triangulation of a QuadMesh's polygons).
// Queries only read it (CGAL guards its lazy builds), so loops of them may run in parallel chunks.
class SurfaceTree {
 public:
  explicit SurfaceTree(const TriMesh& mesh);
  explicit SurfaceTree(const QuadMesh& mesh);
  ~SurfaceTree();
  SurfaceTree(const SurfaceTree&) = delete;
  SurfaceTree& operator=(const SurfaceTree&) = delete;

  // Closest surface point to p; `triangle` (optional) receives the index of its triangle
  // (the face index for a TriMesh, the polygon index for a QuadMesh).
  Vec3 closest_point(const Vec3& p, int* triangle = nullptr) const;
  double distance(const Vec3& p) const { return (closest_point(p) - p).norm(); }
  // distance() of each point, the queries in chunks on the cores (param/parallel_chunks.h).
  std::vector<double> distances(const std::vector<Vec3>& points) const;
  // The largest distance() of the points (0 for none), the same value as the maximum of
  // distances() but with most tree queries skipped: a point whose distance to the polygon nearest
  // the last point queried is below the largest so far (less a rounding margin) cannot change it.
  // The points are visited in a spatial (Morton) order, so most are settled so. In chunks on the
  // cores, each with its own largest and last polygon.
  double max_distance(const std::vector<Vec3>& points) const;
  // A point farther than the limit from the surface: its index, distance() and polygon.
  struct Far {
    int point;
    double distance;
    int polygon;
  };
  // The points farther than `limit`, in index order, with the same distances and polygons as
  // distance() and closest_point() give, but with most tree queries skipped: a point nearer than
  // the limit (less a rounding margin) to the polygon nearest the last point queried, or to
  // (*nearest)[i] when given (the polygon that settled or was found for point i before, updated
  // here: the hints of repeated calls on barely moved quads), is not farther. Visited in `order`
  // (spatial_order of the points) in chunks on the cores. `largest` (optional) receives the largest
  // distance of the points queried: that of all when any is farther, else at most the limit.
  std::vector<Far> farther_than(const std::vector<Vec3>& points, const std::vector<int>& order, double limit,
                                std::vector<int>* nearest = nullptr, double* largest = nullptr) const;
  // Distance from p to polygon / face `polygon` alone (no tree query): at least distance(p), up to
  // rounding.
  double polygon_distance(const Vec3& p, int polygon) const;
  // Unit normal of the polygon / face `triangle` as given to the tree (a polygon's Newell normal, a
  // face's from its corners).
  Vec3 normal(int triangle) const;

 private:
  double rounding_slack(const std::vector<Vec3>& points) const;
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::vector<Vec3> normals_;  // per polygon of a QuadMesh (a TriMesh's are computed when asked)
};

// The indices of `points` in Morton (Z-curve) order on their bounding box, ties by index: each point
// comes just after a neighbour, so that the polygon nearest the last one queried bounds its
// distance (SurfaceTree::max_distance, farther_than): in file order half of skull's 150k input
// samples needed a tree query at 5000 quads, in this order 6 %.
std::vector<int> spatial_order(const std::vector<Vec3>& points);

// A closest-point query costs microseconds: loops of them go on the cores (param/parallel_chunks.h,
// for_each_chunk's serial_below) from this many queries on.
inline constexpr std::size_t kTreeQueriesSerialBelow = 2048;

// The points an input surface is sampled at, for its distance to the quads: its vertices, then its
// face centroids, in index order (the metrics' input -> quads samples; snap_to_missed_points' and
// untangle's).
std::vector<Vec3> surface_samples(const TriMesh& mesh);

// Moves every vertex to its closest point on the input surface.
void project_onto(QuadMesh& quads, const SurfaceTree& input);

// `iterations` rounds of tangential smoothing: each interior vertex moves `step` (0..1) of the
// way to the centroid of its neighbours, within the input's tangent plane at the vertex, then back
// onto the input surface (unless the closest point there faces the other way). Border vertices stay.
void smooth_on_surface(QuadMesh& quads, const SurfaceTree& input, int iterations, double step = 0.5);

// Closes the largest input -> quads gaps. The quads' vertices lie on the input, so a tip, a corner
// or a thin rim that no vertex happened to sample is cut off by a chord (decimated_knight at 5000
// quads: its polyhedral corners, 1.6 h from the quads). Input points (vertices and face centroids)
// farther than `tolerance` from the quads are taken farthest first; each moves onto itself the
// nearest vertex of the quad polygon closest to it whose move is valid: no face around the vertex
// turns by more than 60 degrees or comes to face away from the input, no corner of those faces
// that was convex and within 15..165 degrees leaves that range, and their edge midpoints and
// centroids stay within max(tolerance, their distance before) of the input (the quads -> input
// samples of the metrics). `fixed` vertices (held on sharp features) and vertices already moved
// stay; no two vertices of one face move in one round, and no vertex is tried for more than 256
// gaps in one round (quads far from the input made nearly every input point a gap: m3x10_screw's
// PGP quads, 82 s). `rounds` rounds, each measuring the gaps anew; if the largest gap grew,
// nothing is kept. Returns the number of vertices moved.
int snap_to_missed_points(QuadMesh& quads, const TriMesh& input, const SurfaceTree& input_tree,
                          const std::vector<bool>& fixed, double tolerance, int rounds = 3);

// Bounds the distance of the quads' vertices to `reference`, the surface they are judged against
// when they were placed on another one (conditioning's rounding of a coarse smooth input onto the
// Phong surface of its facets lifts it up to one quad edge off them: suzanne's eyes, 1 h = 1.3 % of
// the diagonal at 5000 quads, docs/conditioning.md). Every vertex farther than `max_distance` from
// `reference` moves along the segment to its closest point there until it is max_distance away:
// the rounded surface keeps guiding the field, the map and the smoothing, and the lift is kept up
// to max_distance, so the quads stay smooth where it is small. Returns the number of vertices moved.
int limit_distance(QuadMesh& quads, const SurfaceTree& reference, double max_distance);

}  // namespace qr
