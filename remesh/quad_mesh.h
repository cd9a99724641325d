// The output of quad extraction: a polygon mesh (mostly quads) as plain arrays.
#pragma once
#include "field/mesh.h"
#include <vector>

namespace qr {

struct QuadMesh {
  std::vector<Vec3> points;
  std::vector<std::vector<int>> faces;  // vertex indices, counterclockwise about the surface normal
};

// Twice the vector area of polygon `face` (the sum of its edges' cross products): its normal
// direction, and zero for a degenerate polygon.
inline Vec3 polygon_normal(const QuadMesh& quads, const std::vector<int>& face) {
  Vec3 n(0, 0, 0);
  for (size_t i = 0; i < face.size(); ++i) n += OpenMesh::cross(quads.points[face[i]], quads.points[face[(i + 1) % face.size()]]);
  return n;
}

// The length of the diagonal of the bounding box of `points` (0 when empty): the scale that
// distances are given in percent of.
inline double bbox_diagonal(const std::vector<Vec3>& points) {
  if (points.empty()) return 0;
  Vec3 lo = points[0], hi = points[0];
  for (const auto& p : points) {
    lo.minimize(p);
    hi.maximize(p);
  }
  return (hi - lo).norm();
}

// The mean of the corners of polygon `face`.
inline Vec3 polygon_centroid(const QuadMesh& quads, const std::vector<int>& face) {
  Vec3 c(0, 0, 0);
  for (const int v : face) c += quads.points[v];
  return c / double(face.size());
}

}  // namespace qr
