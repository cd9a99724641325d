// Synthetic meshes with hand-made parameterizations for the remesh tests: a flat square, a torus
// with integer periods, a cube whose corners are the singularities. Transitions are derived from
// the corner coordinates, so any per-face change of chart (rotation, integer shift) is allowed.
#pragma once
#include "field/mesh.h"
#include "param/parameterization.h"
#include <cmath>
#include <functional>
#include <map>
#include <stdexcept>

namespace qr::test {

// Per-face corner coordinates -> Parameterization with exact transitions.
inline Parameterization make_param(const TriMesh& mesh, const std::function<UV(int face, int vertex)>& uv_at,
                                   const std::function<bool(int face)>& singular, double edge_length) {
  Parameterization p;
  p.edge_length = edge_length;
  p.halfedge_uv.resize(mesh.n_halfedges());
  p.transition.resize(mesh.n_edges());
  p.singular.resize(mesh.n_faces());
  for (auto f : mesh.faces()) {
    p.singular[f.idx()] = singular(f.idx());
    for (auto h : mesh.fh_range(f)) p.halfedge_uv[h.idx()] = uv_at(f.idx(), h.to().idx());
  }
  auto rot = [](UV x, int r) {
    for (int i = 0; i < r; ++i) x = {-x.v, x.u};
    return x;
  };
  for (auto e : mesh.edges()) {
    if (e.is_boundary()) continue;
    const auto h0 = e.h0();
    const int f = h0.face().idx(), g = h0.opp().face().idx();
    const int a = h0.from().idx(), b = h0.to().idx();
    const UV fa = uv_at(f, a), fb = uv_at(f, b), ga = uv_at(g, a), gb = uv_at(g, b);
    const UV df{fb.u - fa.u, fb.v - fa.v}, dg{gb.u - ga.u, gb.v - ga.v};
    int best = 0;
    double err = 1e300;
    for (int r = 0; r < 4; ++r) {
      const UV x = rot(df, r);
      const double d = std::hypot(x.u - dg.u, x.v - dg.v);
      if (d < err) err = d, best = r;
    }
    const UV ra = rot(fa, best);
    Transition t;
    t.r = best;
    t.t = {int(std::lround(ga.u - ra.u)), int(std::lround(ga.v - ra.v))};
    p.transition[e.idx()] = t;
  }
  return p;
}

// Square [0, n s]^2 of n x n cells (two triangles each, alternating diagonals), z = 0.
inline TriMesh flat_square(int n, double s) {
  TriMesh m;
  std::vector<TriMesh::VertexHandle> v;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) v.push_back(m.add_vertex(Vec3(i * s, j * s, 0)));
  auto at = [&](int i, int j) { return v[j * (n + 1) + i]; };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      if ((i + j) % 2) {
        m.add_face(at(i, j), at(i + 1, j), at(i + 1, j + 1));
        m.add_face(at(i, j), at(i + 1, j + 1), at(i, j + 1));
      } else {
        m.add_face(at(i, j), at(i + 1, j), at(i, j + 1));
        m.add_face(at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
      }
    }
  return m;
}

struct Shape {
  TriMesh mesh;
  Parameterization param;
};

// Torus of n x m cells, uv = (P i / n, Q j / m) unwrapped per face; optional random chart per face.
inline Shape torus(int n, int m, int P, int Q, bool scramble_charts) {
  Shape s;
  std::vector<TriMesh::VertexHandle> v;
  const double R = 2, r = 0.7;
  for (int j = 0; j < m; ++j)
    for (int i = 0; i < n; ++i) {
      const double a = 2 * M_PI * i / n, b = 2 * M_PI * j / m;
      v.push_back(s.mesh.add_vertex(Vec3((R + r * std::cos(b)) * std::cos(a), (R + r * std::cos(b)) * std::sin(a), r * std::sin(b))));
    }
  std::vector<std::array<int, 2>> base;  // per face: the cell (i, j)
  std::map<std::pair<int, int>, std::array<int, 2>> unwrapped;  // (face, vertex) -> (I, J)
  auto idx = [&](int i, int j) { return (j % m) * n + (i % n); };
  for (int j = 0; j < m; ++j)
    for (int i = 0; i < n; ++i) {
      const std::array<std::array<int, 2>, 6> c{{{i, j}, {i + 1, j}, {i + 1, j + 1}, {i, j}, {i + 1, j + 1}, {i, j + 1}}};
      for (int t = 0; t < 2; ++t) {
        const auto f = s.mesh.add_face(v[idx(c[3 * t][0], c[3 * t][1])], v[idx(c[3 * t + 1][0], c[3 * t + 1][1])],
                                       v[idx(c[3 * t + 2][0], c[3 * t + 2][1])]);
        for (int k = 0; k < 3; ++k) unwrapped[{f.idx(), idx(c[3 * t + k][0], c[3 * t + k][1])}] = c[3 * t + k];
      }
    }
  auto uv = [&](int f, int vertex) {
    const auto [I, J] = unwrapped.at({f, vertex});
    UV x{double(P) * I / n, double(Q) * J / m};
    if (scramble_charts) {
      const int rr = (f * 7 + 3) % 4, tu = (f * 13) % 5 - 2, tv = (f * 11) % 7 - 3;
      for (int k = 0; k < rr; ++k) x = {-x.v, x.u};
      x = {x.u + tu, x.v + tv};
    }
    return x;
  };
  s.param = make_param(s.mesh, uv, [](int) { return false; }, 1.0);
  return s;
}

// Unit cube, each side k x k cells, N grid units per side; faces touching a corner are singular.
inline Shape cube(int k, int N) {
  Shape s;
  struct Side {
    Vec3 o, a, b;
  };
  const Side sides[6] = {{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, {{0, 0, 0}, {0, 0, 1}, {0, 1, 0}},
                         {{0, 1, 0}, {0, 0, 1}, {1, 0, 0}}, {{0, 0, 0}, {1, 0, 0}, {0, 0, 1}},
                         {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}}, {{0, 0, 0}, {0, 1, 0}, {1, 0, 0}}};
  std::map<std::array<long, 3>, TriMesh::VertexHandle> verts;
  std::map<std::pair<int, int>, UV> uvs;
  std::vector<bool> corner_face;
  auto vertex = [&](const Vec3& p) {
    const std::array<long, 3> key{std::lround(p[0] * k), std::lround(p[1] * k), std::lround(p[2] * k)};
    auto it = verts.find(key);
    if (it != verts.end()) return it->second;
    return verts[key] = s.mesh.add_vertex(p);
  };
  auto is_corner = [&](int i, int j) { return (i == 0 || i == k) && (j == 0 || j == k); };
  for (const Side& sd : sides)
    for (int j = 0; j < k; ++j)
      for (int i = 0; i < k; ++i) {
        const int c[6][2] = {{i, j}, {i + 1, j}, {i + 1, j + 1}, {i, j}, {i + 1, j + 1}, {i, j + 1}};
        for (int t = 0; t < 2; ++t) {
          TriMesh::VertexHandle vh[3];
          bool corner = false;
          for (int q = 0; q < 3; ++q) {
            const auto [ci, cj] = c[3 * t + q];
            vh[q] = vertex(sd.o + sd.a * (double(ci) / k) + sd.b * (double(cj) / k));
            corner = corner || is_corner(ci, cj);
          }
          const auto f = s.mesh.add_face(vh[0], vh[1], vh[2]);
          for (int q = 0; q < 3; ++q)
            uvs[{f.idx(), vh[q].idx()}] = UV{double(c[3 * t + q][0]) * N / k, double(c[3 * t + q][1]) * N / k};
          corner_face.push_back(corner);
        }
      }
  s.param = make_param(s.mesh, [&](int f, int v) { return uvs.at({f, v}); },
                       [&](int f) { return bool(corner_face[f]); }, 1.0 / N);
  return s;
}

}  // namespace qr::test
