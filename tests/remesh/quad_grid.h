// A plane grid of quads for the tests of the passes on finished quad meshes (quadrangulate,
// all quads, untangle).
#pragma once
#include "remesh/quad_mesh.h"

namespace qr::test {

// n x n unit quads in the plane z = 0, counterclockwise about +z; vertex (i, j) is j * (n + 1) + i,
// cell (i, j) is face j * n + i.
inline QuadMesh quad_grid(int n) {
  QuadMesh q;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) q.points.push_back(Vec3(i, j, 0));
  auto id = [n](int i, int j) { return j * (n + 1) + i; };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) q.faces.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)});
  return q;
}

}  // namespace qr::test
