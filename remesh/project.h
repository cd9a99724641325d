// Closest points on a surface (CGAL AABB tree) and the projection of a quad mesh back onto the input.
#pragma once
#include "field/mesh.h"
#include "remesh/quad_mesh.h"
#include <memory>
#include <vector>

namespace qr {

// AABB tree over triangles (a TriMesh, or the fan triangulation of a QuadMesh's polygons).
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
  // Unit normal of the polygon / face `triangle` as given to the tree.
  const Vec3& normal(int triangle) const { return normals_[triangle]; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::vector<Vec3> normals_;
};

// Moves every vertex to its closest point on the input surface.
void project_onto(QuadMesh& quads, const SurfaceTree& input);

// `iterations` rounds of tangential smoothing: each interior vertex moves `step` (0..1) of the
// way to the centroid of its neighbours, within the input's tangent plane at the vertex, then back
// onto the input surface (unless the closest point there faces the other way). Border vertices stay.
void smooth_on_surface(QuadMesh& quads, const SurfaceTree& input, int iterations, double step = 0.5);

}  // namespace qr
