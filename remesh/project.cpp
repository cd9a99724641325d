#include "remesh/project.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

#include <cmath>
#include <map>

namespace qr {

namespace {
using Kernel = CGAL::Simple_cartesian<double>;
using Triangle = Kernel::Triangle_3;
using Iterator = std::vector<Triangle>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<Kernel, Iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;
Kernel::Point_3 to_cgal(const Vec3& p) { return {p[0], p[1], p[2]}; }
}  // namespace

struct SurfaceTree::Impl {
  std::vector<Triangle> triangles;
  std::vector<int> owner;  // polygon of each triangle
  Tree tree;
  void build() {
    tree.insert(triangles.begin(), triangles.end());
    tree.accelerate_distance_queries();
  }
};

SurfaceTree::SurfaceTree(const TriMesh& mesh) : impl_(std::make_unique<Impl>()) {
  for (auto f : mesh.faces()) {
    std::vector<Vec3> p;
    for (auto v : mesh.fv_range(f)) p.push_back(mesh.point(v));
    impl_->triangles.emplace_back(to_cgal(p[0]), to_cgal(p[1]), to_cgal(p[2]));
    impl_->owner.push_back(f.idx());
    const Vec3 n = OpenMesh::cross(p[1] - p[0], p[2] - p[0]);
    normals_.push_back(n.norm() > 0 ? n / n.norm() : n);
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
    for (size_t i = 1; i + 1 < face.size(); ++i) {
      impl_->triangles.emplace_back(to_cgal(mesh.points[face[0]]), to_cgal(mesh.points[face[i]]),
                                    to_cgal(mesh.points[face[i + 1]]));
      impl_->owner.push_back(int(f));
    }
  }
  impl_->build();
}

SurfaceTree::~SurfaceTree() = default;

Vec3 SurfaceTree::closest_point(const Vec3& p, int* triangle) const {
  const auto [point, it] = impl_->tree.closest_point_and_primitive(to_cgal(p));
  if (triangle) *triangle = impl_->owner[it - impl_->triangles.begin()];
  return Vec3(point.x(), point.y(), point.z());
}

void project_onto(QuadMesh& quads, const SurfaceTree& input) {
  for (auto& p : quads.points) p = input.closest_point(p);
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
    std::vector<Vec3> next = quads.points;
    std::vector<Vec3> normal(next.size());
    for (size_t v = 0; v < next.size(); ++v) {
      int here = -1;
      input.closest_point(quads.points[v], &here);
      normal[v] = input.normal(here);
    }
    for (size_t v = 0; v < next.size(); ++v) {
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
    quads.points = std::move(next);
  }
}

}  // namespace qr
