// Generated test meshes. Every shape is deterministic, has consistently oriented faces (outward
// normals on closed shapes, +z on flat ones), no degenerate faces, and is manifold. Header-only
// (the test CMake globs tests/<stage>/*.cpp only), so everything here is `inline`.
//
//   shape                          chi   genus  borders
//   make_sphere, make_uv_sphere,     2     0      0
//   make_cube
//   make_torus                       0     1      0
//   make_genus2                     -2     2      0
//   make_grid                        1     0      1
//   make_disk_with_holes       1 - holes   0   holes + 1
//   make_cylinder                    0     0      2
#pragma once
#include "field/mesh.h"
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace qr {

// Builds a TriMesh from points and triangles (vertex numbers, counterclockwise about the normal;
// vertex and face order kept). Throws std::logic_error
// if OpenMesh refuses a face: that is a bug in the generator, not bad user input.
inline TriMesh mesh_from_triangles(const std::vector<Vec3>& points, const std::vector<std::array<int, 3>>& triangles) {
  TriMesh mesh;
  std::vector<OpenMesh::VertexHandle> vertices;
  vertices.reserve(points.size());
  for (const Vec3& p : points) vertices.push_back(mesh.add_vertex(p));
  for (std::size_t f = 0; f < triangles.size(); ++f) {
    const std::array<int, 3>& t = triangles[f];
    if (!mesh.add_face(vertices[t[0]], vertices[t[1]], vertices[t[2]]).is_valid())
      throw std::logic_error("shapes: face " + std::to_string(f) + " is non-manifold");
  }
  return mesh;
}

namespace shape_detail {

// Splits quad a-b-c-d (counterclockwise seen from the side its normal points to) into two triangles.
inline void add_quad(std::vector<std::array<int, 3>>& triangles, int a, int b, int c, int d) {
  triangles.push_back({a, b, c});
  triangles.push_back({a, c, d});
}

}  // namespace shape_detail

// Icosphere: the icosahedron with each triangle split into 4, `subdivisions` times, projected to
// the unit sphere. 10 * 4^s + 2 vertices, 20 * 4^s faces.
inline TriMesh make_sphere(int subdivisions) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Vec3> points = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0},
                              {0, -1, t}, {0, 1, t}, {0, -1, -t}, {0, 1, -t},
                              {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<std::array<int, 3>> triangles = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                     {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                     {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                     {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (Vec3& p : points) p.normalize();
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<int, int>, int> midpoint;  // ordered map: vertex numbering is deterministic
    auto middle = [&](int a, int b) {
      const std::pair<int, int> key(std::min(a, b), std::max(a, b));
      auto [it, inserted] = midpoint.emplace(key, static_cast<int>(points.size()));
      if (inserted) points.push_back((points[a] + points[b]).normalized());
      return it->second;
    };
    std::vector<std::array<int, 3>> finer;
    finer.reserve(triangles.size() * 4);
    for (const std::array<int, 3>& f : triangles) {
      const int ab = middle(f[0], f[1]), bc = middle(f[1], f[2]), ca = middle(f[2], f[0]);
      finer.push_back({f[0], ab, ca});
      finer.push_back({f[1], bc, ab});
      finer.push_back({f[2], ca, bc});
      finer.push_back({ab, bc, ca});
    }
    triangles = std::move(finer);
  }
  return mesh_from_triangles(points, triangles);
}

// Latitude–longitude unit sphere: `slices` >= 3 meridians, `stacks` >= 2 bands; the two poles are
// single vertices of valence `slices`. Vertex 0 is the north pole (+z), the last the south pole.
inline TriMesh make_uv_sphere(int slices, int stacks) {
  std::vector<Vec3> points;
  points.push_back({0, 0, 1});
  for (int i = 1; i < stacks; ++i) {
    const double polar = std::numbers::pi * i / stacks;
    for (int j = 0; j < slices; ++j) {
      const double azimuth = 2 * std::numbers::pi * j / slices;
      points.push_back({std::sin(polar) * std::cos(azimuth), std::sin(polar) * std::sin(azimuth),
                        std::cos(polar)});
    }
  }
  const int south = static_cast<int>(points.size());
  points.push_back({0, 0, -1});
  auto ring = [&](int i, int j) { return 1 + (i - 1) * slices + (j % slices); };  // i in [1, stacks)
  std::vector<std::array<int, 3>> triangles;
  for (int j = 0; j < slices; ++j) triangles.push_back({0, ring(1, j), ring(1, j + 1)});
  for (int i = 1; i + 1 < stacks; ++i)
    for (int j = 0; j < slices; ++j)
      shape_detail::add_quad(triangles, ring(i, j), ring(i + 1, j), ring(i + 1, j + 1), ring(i, j + 1));
  for (int j = 0; j < slices; ++j)
    triangles.push_back({south, ring(stacks - 1, j + 1), ring(stacks - 1, j)});
  return mesh_from_triangles(points, triangles);
}

// Torus of major radius R about the z axis and tube radius r < R, with an n_major x n_minor grid
// (both >= 3).
inline TriMesh make_torus(int n_major, int n_minor, double R, double r) {
  std::vector<Vec3> points;
  for (int i = 0; i < n_major; ++i) {
    const double u = 2 * std::numbers::pi * i / n_major;
    for (int j = 0; j < n_minor; ++j) {
      const double v = 2 * std::numbers::pi * j / n_minor;
      points.push_back({(R + r * std::cos(v)) * std::cos(u), (R + r * std::cos(v)) * std::sin(u),
                        r * std::sin(v)});
    }
  }
  auto at = [&](int i, int j) { return (i % n_major) * n_minor + (j % n_minor); };
  std::vector<std::array<int, 3>> triangles;
  for (int i = 0; i < n_major; ++i)
    for (int j = 0; j < n_minor; ++j) shape_detail::add_quad(triangles, at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
  return mesh_from_triangles(points, triangles);
}

namespace shape_detail {

// The boundary of a union of unit voxels, each voxel face split into `resolution`^2 quads (two
// triangles each), scaled by `scale`. `filled(x, y, z)` says which voxels of the box
// [0, nx) x [0, ny) x [0, nz) are solid. The voxel set must not have two voxels touching only along
// an edge or at a corner (that would make the surface non-manifold). Faces point out of the solid.
template <class Filled>
inline TriMesh polycube_surface(int nx, int ny, int nz, int resolution, double scale, Filled filled) {
  const int n = resolution;
  auto solid = [&](int x, int y, int z) {  // fine-cell coordinates
    if (x < 0 || y < 0 || z < 0 || x >= nx * n || y >= ny * n || z >= nz * n) return false;
    return static_cast<bool>(filled(x / n, y / n, z / n));
  };
  std::vector<Vec3> points;
  std::map<std::array<int, 3>, int> lattice;  // ordered: deterministic numbering
  auto vertex = [&](std::array<int, 3> p) {
    auto [it, inserted] = lattice.emplace(p, static_cast<int>(points.size()));
    if (inserted) points.push_back(Vec3(p[0], p[1], p[2]) * (scale / n));
    return it->second;
  };
  std::vector<std::array<int, 3>> triangles;
  for (int x = 0; x < nx * n; ++x)
    for (int y = 0; y < ny * n; ++y)
      for (int z = 0; z < nz * n; ++z) {
        if (!solid(x, y, z)) continue;
        for (int axis = 0; axis < 3; ++axis)
          for (int side = 0; side < 2; ++side) {
            std::array<int, 3> c = {x, y, z};
            std::array<int, 3> neighbour = c;
            neighbour[axis] += side ? 1 : -1;
            if (solid(neighbour[0], neighbour[1], neighbour[2])) continue;
            // The face of the cell on the plane c[axis] + side, spanned by axes a and b with
            // e_a x e_b = e_axis; walk it counterclockwise seen from outside.
            const int a = (axis + 1) % 3, b = (axis + 2) % 3;
            std::array<int, 3> p = c;
            p[axis] += side;
            auto corner = [&](int da, int db) {
              std::array<int, 3> q = p;
              q[a] += da;
              q[b] += db;
              return vertex(q);
            };
            if (side)
              shape_detail::add_quad(triangles, corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1));
            else
              shape_detail::add_quad(triangles, corner(0, 0), corner(0, 1), corner(1, 1), corner(1, 0));
          }
      }
  return mesh_from_triangles(points, triangles);
}

}  // namespace shape_detail

// Surface of the unit cube [-1/2, 1/2]^3 with n x n quads (2n^2 triangles) per side.
inline TriMesh make_cube(int n) {
  TriMesh mesh = shape_detail::polycube_surface(1, 1, 1, n, 1.0, [](int, int, int) { return true; });
  for (auto v : mesh.vertices()) mesh.set_point(v, mesh.point(v) - Vec3(0.5, 0.5, 0.5));
  return mesh;
}

// The 8 corner vertices of make_cube's mesh, in vertex order.
inline std::vector<int> cube_corners(const TriMesh& mesh) {
  std::vector<int> corners;
  for (auto v : mesh.vertices()) {
    const Vec3 p = mesh.point(v);
    if (std::abs(std::abs(p[0]) - 0.5) < 1e-12 && std::abs(std::abs(p[1]) - 0.5) < 1e-12 &&
        std::abs(std::abs(p[2]) - 0.5) < 1e-12)
      corners.push_back(v.idx());
  }
  return corners;
}

// Closed genus-2 surface: the boundary of a 5 x 3 x 1 slab of unit voxels with two voxel holes
// through it (a thickened figure-eight), each voxel face split into resolution^2 quads.
inline TriMesh make_genus2(int resolution) {
  return shape_detail::polycube_surface(5, 3, 1, resolution, 1.0,
                          [](int x, int y, int) { return !(y == 1 && (x == 1 || x == 3)); });
}

// Flat rectangle [0, w] x [0, h] in the plane z = 0 with nx x ny quads, normals +z: a disk.
// Vertex (i, j) is number j * (nx + 1) + i.
inline TriMesh make_grid(int nx, int ny, double w, double h) {
  std::vector<Vec3> points;
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) points.push_back({w * i / nx, h * j / ny, 0});
  auto at = [&](int i, int j) { return j * (nx + 1) + i; };
  std::vector<std::array<int, 3>> triangles;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) shape_detail::add_quad(triangles, at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
  return mesh_from_triangles(points, triangles);
}

// Flat rectangle [0, 2 holes + 1] x [0, 3] in the plane z = 0 (normals +z) with `holes` (>= 1)
// unit square holes centred at (2k + 1.5, 1.5); each unit square is resolution x resolution quads.
// chi = 1 - holes, holes + 1 border loops.
inline TriMesh make_disk_with_holes(int resolution, int holes = 3) {
  const int n = resolution, nx = (2 * holes + 1) * n, ny = 3 * n;
  auto hole = [&](int i, int j) {  // cell (i, j) of the fine grid
    const int x = i / n, y = j / n;
    return y == 1 && x % 2 == 1;
  };
  std::vector<Vec3> points;
  std::vector<int> index((nx + 1) * (ny + 1), -1);
  auto vertex = [&](int i, int j) {
    int& k = index[j * (nx + 1) + i];
    if (k < 0) {
      k = static_cast<int>(points.size());
      points.push_back({static_cast<double>(i) / n, static_cast<double>(j) / n, 0});
    }
    return k;
  };
  std::vector<std::array<int, 3>> triangles;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      if (!hole(i, j)) shape_detail::add_quad(triangles, vertex(i, j), vertex(i + 1, j), vertex(i + 1, j + 1), vertex(i, j + 1));
  return mesh_from_triangles(points, triangles);
}

// Open cylinder of the given radius about the z axis from z = 0 to z = height, n_around (>= 3) x
// n_height quads, normals pointing away from the axis; two border loops.
inline TriMesh make_cylinder(int n_around, int n_height, double radius, double height) {
  std::vector<Vec3> points;
  for (int j = 0; j <= n_height; ++j)
    for (int i = 0; i < n_around; ++i) {
      const double u = 2 * std::numbers::pi * i / n_around;
      points.push_back({radius * std::cos(u), radius * std::sin(u), height * j / n_height});
    }
  auto at = [&](int i, int j) { return j * n_around + (i % n_around); };
  std::vector<std::array<int, 3>> triangles;
  for (int j = 0; j < n_height; ++j)
    for (int i = 0; i < n_around; ++i) shape_detail::add_quad(triangles, at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
  return mesh_from_triangles(points, triangles);
}

// Farthest-point samples from vertex 0 (Euclidean): well-spread vertices for prescribed
// singularities in tests and benchmarks.
inline std::vector<int> spread_vertices(const TriMesh& mesh, int count) {
  std::vector<int> chosen{0};
  std::vector<double> dist(mesh.n_vertices(), 1e300);
  while (static_cast<int>(chosen.size()) < count) {
    const Vec3 p = mesh.point(mesh.vertex_handle(chosen.back()));
    for (auto v : mesh.vertices()) dist[v.idx()] = std::min(dist[v.idx()], (mesh.point(v) - p).norm());
    chosen.push_back(static_cast<int>(std::max_element(dist.begin(), dist.end()) - dist.begin()));
  }
  return chosen;
}

// Midpoint subdivision: every triangle split into 4 (faces x 4), for meshes at larger scale.
inline TriMesh subdivide(const TriMesh& in) {
  TriMesh out;
  for (auto v : in.vertices()) out.add_vertex(in.point(v));
  std::vector<OpenMesh::VertexHandle> mid(in.n_edges());
  for (auto e : in.edges()) {
    auto h = in.halfedge_handle(e, 0);
    mid[e.idx()] = out.add_vertex(0.5 * (in.point(in.from_vertex_handle(h)) + in.point(in.to_vertex_handle(h))));
  }
  for (auto f : in.faces()) {
    OpenMesh::VertexHandle c[3], m[3];
    int i = 0;
    for (auto h : in.fh_range(f)) c[i] = in.from_vertex_handle(h), m[i] = mid[in.edge_handle(h).idx()], ++i;
    out.add_face(c[0], m[0], m[2]);
    out.add_face(m[0], c[1], m[1]);
    out.add_face(m[2], m[1], c[2]);
    out.add_face(m[0], m[1], m[2]);
  }
  return out;
}

}  // namespace qr
