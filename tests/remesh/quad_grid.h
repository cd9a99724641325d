// A plane grid of quads, and faces replaced in it, for the tests of the passes on finished quad meshes (quadrangulate,
// all quads, untangle).
#pragma once
#include "remesh/quad_mesh.h"
#include <algorithm>
#include <vector>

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

// Replaces the faces `cells` of `q` by `polygons` (appended at the end of the face list).
inline void replace_cells(QuadMesh& q, std::vector<int> cells, const std::vector<std::vector<int>>& polygons) {
  std::sort(cells.rbegin(), cells.rend());
  for (int c : cells) q.faces.erase(q.faces.begin() + c);
  for (const auto& p : polygons) q.faces.push_back(p);
}

}  // namespace qr::test
