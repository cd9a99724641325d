#include "field/curvature.h"

#include <cmath>
#include <complex>

namespace qr {

PrincipalCurvature principal_curvature(const TriMesh& mesh, const Frames& frames, int smoothing_rounds) {
  std::vector<Vec3> vertex_normal(mesh.n_vertices(), Vec3(0, 0, 0));
  for (auto f : mesh.faces())
    for (auto v : mesh.fv_range(f)) vertex_normal[v.idx()] += frames.area[f.idx()] * frames.normal[f.idx()];
  for (Vec3& n : vertex_normal)
    if (n.norm() > 0) n /= n.norm();

  PrincipalCurvature pc;
  const size_t nf = mesh.n_faces();
  pc.k1.resize(nf), pc.k2.resize(nf), pc.angle_max.resize(nf);
  for (auto f : mesh.faces()) {
    const int i = f.idx();
    const Vec3& u = frames.d0[i];
    const Vec3 w = OpenMesh::cross(frames.normal[i], u);
    // Normal equations of: for each edge (a, b) with e = (eu, ev) and dn = (nu, nv),
    // [eu ev 0; 0 eu ev] (e, f, g)^T = (nu, nv), where II = [e f; f g].
    double m[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}}, r[3] = {0, 0, 0};
    for (auto h : mesh.fh_range(f)) {
      const auto a = mesh.from_vertex_handle(h), b = mesh.to_vertex_handle(h);
      const Vec3 e = mesh.point(b) - mesh.point(a), dn = vertex_normal[b.idx()] - vertex_normal[a.idx()];
      const double eu = OpenMesh::dot(e, u), ev = OpenMesh::dot(e, w);
      const double nu = OpenMesh::dot(dn, u), nv = OpenMesh::dot(dn, w);
      const double rows[2][3] = {{eu, ev, 0}, {0, eu, ev}}, rhs[2] = {nu, nv};
      for (int k = 0; k < 2; ++k)
        for (int p = 0; p < 3; ++p) {
          r[p] += rows[k][p] * rhs[k];
          for (int q = 0; q < 3; ++q) m[p][q] += rows[k][p] * rows[k][q];
        }
    }
    // 3x3 solve by Cramer's rule (the system is well conditioned on a non-degenerate triangle).
    auto det3 = [](const double a[3][3]) {
      return a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
             a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
    };
    const double d = det3(m);
    double x[3] = {0, 0, 0};
    if (std::abs(d) > 0)
      for (int c = 0; c < 3; ++c) {
        double mc[3][3];
        for (int p = 0; p < 3; ++p)
          for (int q = 0; q < 3; ++q) mc[p][q] = q == c ? r[p] : m[p][q];
        x[c] = det3(mc) / d;
      }
    const double e2 = x[0], f2 = x[1], g2 = x[2];
    // Eigen-decomposition of the symmetric 2x2 [e f; f g]: the k1 direction is at half the angle
    // of (e - g, 2f).
    const double mean = 0.5 * (e2 + g2), radius = std::hypot(0.5 * (e2 - g2), f2);
    pc.k1[i] = mean + radius;
    pc.k2[i] = mean - radius;
    pc.angle_max[i] = 0.5 * std::atan2(2 * f2, e2 - g2);
  }
  if (smoothing_rounds <= 0) return pc;

  // Diffusion of z and the mean curvature. A 2-direction in g seen from f: a parallel field has
  // theta_f = theta_g + kappa0(h) for h from f to g (frames.h), so z_g contributes exp(2 i kappa0) z_g.
  std::vector<std::complex<double>> z(nf);
  std::vector<double> mean(nf);
  for (size_t f = 0; f < nf; ++f) {
    z[f] = std::polar(0.5 * (pc.k1[f] - pc.k2[f]), 2 * pc.angle_max[f]);
    mean[f] = 0.5 * (pc.k1[f] + pc.k2[f]);
  }
  for (int round = 0; round < smoothing_rounds; ++round) {
    std::vector<std::complex<double>> z_next(nf);
    std::vector<double> mean_next(nf);
    for (auto f : mesh.faces()) {
      const int i = f.idx();
      double weight = frames.area[i];
      std::complex<double> zs = weight * z[i];
      double ms = weight * mean[i];
      for (auto h : mesh.fh_range(f)) {
        const auto g = mesh.face_handle(mesh.opposite_halfedge_handle(h));
        if (!g.is_valid()) continue;
        const double a = frames.area[g.idx()];
        zs += a * std::polar(1.0, 2 * kappa0(mesh, frames, h)) * z[g.idx()];
        ms += a * mean[g.idx()];
        weight += a;
      }
      z_next[i] = zs / weight;
      mean_next[i] = ms / weight;
    }
    z.swap(z_next);
    mean.swap(mean_next);
  }
  for (size_t f = 0; f < nf; ++f) {
    pc.k1[f] = mean[f] + std::abs(z[f]);
    pc.k2[f] = mean[f] - std::abs(z[f]);
    pc.angle_max[f] = 0.5 * std::arg(z[f]);
  }
  return pc;
}

}  // namespace qr
