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

// The mean of the corners of polygon `face`.
inline Vec3 polygon_centroid(const QuadMesh& quads, const std::vector<int>& face) {
  Vec3 c(0, 0, 0);
  for (const int v : face) c += quads.points[v];
  return c / double(face.size());
}

}  // namespace qr
