// The output of quad extraction: a polygon mesh (mostly quads) as plain arrays.
#pragma once
#include "field/mesh.h"
#include <vector>

namespace qr {

struct QuadMesh {
  std::vector<Vec3> points;
  std::vector<std::vector<int>> faces;  // vertex indices, counterclockwise about the surface normal
};

}  // namespace qr
