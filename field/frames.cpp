#include "field/frames.h"

#include <cmath>
#include <numbers>

namespace qr {

double wrap_angle(double a) {
  constexpr double two_pi = 2 * std::numbers::pi;
  a = std::fmod(a, two_pi);
  if (a <= -std::numbers::pi) a += two_pi;
  if (a > std::numbers::pi) a -= two_pi;
  return a;
}

double angle_in_face(const Frames& frames, int f, const Vec3& v) {
  const Vec3& d = frames.d0[f];
  const Vec3 d_perp = OpenMesh::cross(frames.normal[f], d);
  return std::atan2(OpenMesh::dot(v, d_perp), OpenMesh::dot(v, d));
}

Vec3 direction_in_face(const Frames& frames, int f, double theta) {
  const Vec3& d = frames.d0[f];
  const Vec3 d_perp = OpenMesh::cross(frames.normal[f], d);
  return std::cos(theta) * d + std::sin(theta) * d_perp;
}

double kappa0(const TriMesh& mesh, const Frames& frames, OpenMesh::HalfedgeHandle h) {
  const double k = frames.kappa0[mesh.edge_handle(h).idx()];
  return (h.idx() & 1) ? -k : k;
}

Frames compute_frames(const TriMesh& mesh) {
  Frames fr;
  const size_t nf = mesh.n_faces(), ne = mesh.n_edges(), nv = mesh.n_vertices();
  fr.normal.resize(nf);
  fr.d0.resize(nf);
  fr.area.resize(nf);
  for (auto f : mesh.faces()) {
    auto h = mesh.halfedge_handle(f);
    const Vec3 a = mesh.point(mesh.from_vertex_handle(h));
    const Vec3 b = mesh.point(mesh.to_vertex_handle(h));
    const Vec3 c = mesh.point(mesh.to_vertex_handle(mesh.next_halfedge_handle(h)));
    Vec3 n = OpenMesh::cross(b - a, c - a);
    const double twice_area = n.norm();
    const double e = (b - a).norm();
    if (!(twice_area > 0) || !(e > 0) || !std::isfinite(twice_area))
      throw InputError("face " + std::to_string(f.idx()) + " is degenerate (zero area)");
    fr.normal[f.idx()] = n / twice_area;
    fr.d0[f.idx()] = (b - a) / e;
    fr.area[f.idx()] = 0.5 * twice_area;
  }
  // kappa0 per edge: with alpha = angle of the shared edge vector in each face, transport across
  // the edge keeps the angle to the edge, so the angle from d0(f) to d0(g) is alpha_f - alpha_g.
  fr.kappa0.assign(ne, 0.0);
  for (auto e : mesh.edges()) {
    if (mesh.is_boundary(e)) continue;
    auto h0 = mesh.halfedge_handle(e, 0);
    const Vec3 ev = mesh.point(mesh.to_vertex_handle(h0)) - mesh.point(mesh.from_vertex_handle(h0));
    const int f = mesh.face_handle(h0).idx();
    const int g = mesh.face_handle(mesh.opposite_halfedge_handle(h0)).idx();
    fr.kappa0[e.idx()] = wrap_angle(angle_in_face(fr, f, ev) - angle_in_face(fr, g, ev));
  }
  fr.angle_defect.assign(nv, 0.0);
  fr.base_index.assign(nv, 0);
  for (auto v : mesh.vertices()) {
    double angle_sum = 0, kappa_sum = 0;
    for (auto h : mesh.vih_range(v)) {
      if (mesh.is_boundary(h)) continue;
      // Corner angle at v in face(h): between h reversed and next(h).
      const Vec3 p = mesh.point(v);
      const Vec3 u = mesh.point(mesh.from_vertex_handle(h)) - p;
      const Vec3 w = mesh.point(mesh.to_vertex_handle(mesh.next_halfedge_handle(h))) - p;
      angle_sum += std::atan2(OpenMesh::cross(u, w).norm(), OpenMesh::dot(u, w));
      if (!mesh.is_boundary(mesh.edge_handle(h))) kappa_sum += kappa0(mesh, fr, h);
    }
    const bool border = mesh.is_boundary(v);
    fr.angle_defect[v.idx()] = (border ? std::numbers::pi : 2 * std::numbers::pi) - angle_sum;
    if (!border && !mesh.is_isolated(v))  // eq. (12): 2 pi I0 = sum kappa0 + A_d, an integer
      fr.base_index[v.idx()] =
          static_cast<int>(std::lround((kappa_sum + fr.angle_defect[v.idx()]) / (2 * std::numbers::pi)));
  }
  return fr;
}

}  // namespace qr
