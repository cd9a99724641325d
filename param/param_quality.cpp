#include "param/param_quality.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <numbers>

namespace qr {
namespace {

double percentile(std::vector<double> values, double q) {
  if (values.empty()) return 0;
  const size_t k = std::min(values.size() - 1, static_cast<size_t>(q * (values.size() - 1) + 0.5));
  std::nth_element(values.begin(), values.begin() + k, values.end());
  return values[k];
}

// Rings of faces around the singular ones: 0 on singular faces, k on faces sharing a vertex with
// ring k - 1 (and no lower ring), INT_MAX without singular faces.
std::vector<int> singular_rings(const TriMesh& mesh, const std::vector<bool>& singular) {
  std::vector<int> ring(mesh.n_faces(), INT_MAX);
  std::vector<int> front;
  for (int f = 0; f < static_cast<int>(mesh.n_faces()); ++f)
    if (singular[f]) ring[f] = 0, front.push_back(f);
  for (int k = 1; !front.empty(); ++k) {
    std::vector<int> next;
    for (int f : front)
      for (auto v : mesh.fv_range(mesh.face_handle(f)))
        for (auto g : mesh.vf_range(v))
          if (ring[g.idx()] == INT_MAX) ring[g.idx()] = k, next.push_back(g.idx());
    front.swap(next);
  }
  return ring;
}

}  // namespace

ParamQuality measure_parameterization(const TriMesh& mesh, const Frames& frames, const DirectionField& field,
                                      const Parameterization& param, const std::vector<double>& face_scale,
                                      int away_rings) {
  ParamQuality q;
  const std::vector<int> ring = singular_rings(mesh, param.singular);
  std::vector<double> angles, spacings;
  int away_values = 0, away_good = 0;
  for (auto fh : mesh.faces()) {
    const int f = fh.idx();
    if (param.singular[f]) continue;
    ++q.measured_faces;
    const Vec3 U = direction_in_face(frames, f, field.theta[f]), V = OpenMesh::cross(frames.normal[f], U);
    const auto [h0, h1, h2] = face_halfedges(mesh, fh);
    const Vec3 X0 = mesh.point(mesh.to_vertex_handle(h0));
    const Vec3 e1 = mesh.point(mesh.to_vertex_handle(h1)) - X0, e2 = mesh.point(mesh.to_vertex_handle(h2)) - X0;
    const UV x0 = param.halfedge_uv[h0.idx()], x1 = param.halfedge_uv[h1.idx()], x2 = param.halfedge_uv[h2.idx()];
    // J maps face-frame positions (along U, V) to (u, v): J [p1 p2] = [x1 - x0, x2 - x0].
    const double p1u = OpenMesh::dot(e1, U), p1v = OpenMesh::dot(e1, V);
    const double p2u = OpenMesh::dot(e2, U), p2v = OpenMesh::dot(e2, V);
    const double det_p = p1u * p2v - p2u * p1v;
    const double du1 = x1.u - x0.u, du2 = x2.u - x0.u, dv1 = x1.v - x0.v, dv2 = x2.v - x0.v;
    const double J00 = (du1 * p2v - du2 * p1v) / det_p, J01 = (du2 * p1u - du1 * p2u) / det_p;
    const double J10 = (dv1 * p2v - dv2 * p1v) / det_p, J11 = (dv2 * p1u - dv1 * p2u) / det_p;
    if (!(J00 * J11 - J01 * J10 > 0)) ++q.flipped_faces;
    angles.push_back(std::abs(std::atan2(J01, J00)) * 180 / std::numbers::pi);
    angles.push_back(std::abs(std::atan2(J10, J11)) * 180 / std::numbers::pi);
    const double h = param.edge_length * (face_scale.empty() ? 1.0 : face_scale[f]);
    for (double s : {1 / (std::hypot(J00, J01) * h), 1 / (std::hypot(J10, J11) * h)}) {
      spacings.push_back(s);
      if (ring[f] > away_rings) ++away_values, away_good += std::abs(s - 1) <= 0.1;
    }
    if (ring[f] > away_rings) ++q.away_faces;
  }
  if (!angles.empty()) {
    double sum = 0;
    for (double a : angles) sum += a;
    q.angle_mean_deg = sum / angles.size();
    q.angle_p99_deg = percentile(angles, 0.99);
    sum = 0;
    for (double s : spacings) sum += s;
    q.spacing_mean = sum / spacings.size();
    q.spacing_p1 = percentile(spacings, 0.01);
    q.spacing_p99 = percentile(spacings, 0.99);
  }
  q.away_within_10pct = away_values ? static_cast<double>(away_good) / away_values : 0;
  for (auto e : mesh.edges()) {
    if (mesh.is_boundary(e)) continue;
    const auto h0 = mesh.halfedge_handle(e, 0), h1 = mesh.halfedge_handle(e, 1);
    if (param.singular[mesh.face_handle(h0).idx()] || param.singular[mesh.face_handle(h1).idx()]) continue;
    const Transition& t = param.transition[e.idx()];
    // from(h0): prev(h0) in f, h1 in g; to(h0): h0 in f, prev(h1) in g.
    const std::pair<OpenMesh::HalfedgeHandle, OpenMesh::HalfedgeHandle> corners[2] = {{mesh.prev_halfedge_handle(h0), h1},
                                                                    {h0, mesh.prev_halfedge_handle(h1)}};
    for (const auto& [cf, cg] : corners) {
      const UV y = apply_transition(t, param.halfedge_uv[cf.idx()], false), z = param.halfedge_uv[cg.idx()];
      q.transition_residual = std::max(q.transition_residual, std::max(std::abs(y.u - z.u), std::abs(y.v - z.v)));
    }
  }
  return q;
}

}  // namespace qr
