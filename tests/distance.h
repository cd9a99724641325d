// Distances between test meshes (CGAL AABB tree), shared by the stage tests.
#pragma once
#include "field/mesh.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace qr::test {

// Largest distance from the vertices of `from` to the facets of `to`.
inline double max_vertex_distance(const TriMesh& from, const TriMesh& to) {
  using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Triangles = std::vector<Kernel::Triangle_3>;
  using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, CGAL::AABB_triangle_primitive<Kernel, Triangles::const_iterator>>>;
  auto point = [](const Vec3& p) { return Kernel::Point_3(p[0], p[1], p[2]); };
  Triangles triangles;
  for (const auto f : to.faces()) {
    std::vector<Kernel::Point_3> corners;
    for (const auto v : to.fv_range(f)) corners.push_back(point(to.point(v)));
    triangles.emplace_back(corners[0], corners[1], corners[2]);
  }
  const Tree tree(triangles.begin(), triangles.end());
  double distance = 0;
  for (const auto v : from.vertices()) distance = std::max(distance, std::sqrt(tree.squared_distance(point(from.point(v)))));
  return distance;
}

}  // namespace qr::test
