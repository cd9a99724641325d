#include "field/field.h"

#include <cmath>
#include <numbers>

namespace qr {
namespace {
constexpr double two_pi = 2 * std::numbers::pi;

int face_of(const TriMesh& mesh, OpenMesh::HalfedgeHandle h) { return mesh.face_handle(h).idx(); }
int opposite_face(const TriMesh& mesh, OpenMesh::HalfedgeHandle h) {
  return mesh.face_handle(mesh.opposite_halfedge_handle(h)).idx();
}
}  // namespace

int period_jump(const TriMesh& mesh, const DirectionField& field, OpenMesh::HalfedgeHandle h) {
  const int p = field.period_jump[mesh.edge_handle(h).idx()];
  return (h.idx() & 1) ? -p : p;
}

double field_curvature(const TriMesh& mesh, const Frames& frames, const DirectionField& field,
                       OpenMesh::HalfedgeHandle h) {
  return kappa0(mesh, frames, h) + field.theta[opposite_face(mesh, h)] - field.theta[face_of(mesh, h)] +
         two_pi * period_jump(mesh, field, h) / field.N;
}

std::vector<int> principal_period_jumps(const TriMesh& mesh, const Frames& frames,
                                        const std::vector<double>& theta, int N) {
  std::vector<int> p(mesh.n_edges(), 0);
  for (auto e : mesh.edges()) {
    if (mesh.is_boundary(e)) continue;
    auto h = mesh.halfedge_handle(e, 0);
    const double k = frames.kappa0[e.idx()] + theta[opposite_face(mesh, h)] - theta[face_of(mesh, h)];
    p[e.idx()] = static_cast<int>(-std::lround(k * N / two_pi));
  }
  return p;
}

int vertex_index(const TriMesh& mesh, const Frames& frames, const DirectionField& field,
                 OpenMesh::VertexHandle v) {
  int sum = field.N * frames.base_index[v.idx()];
  for (auto h : mesh.vih_range(v)) sum += period_jump(mesh, field, h);
  return sum;
}

std::vector<Singularity> singularities(const TriMesh& mesh, const Frames& frames,
                                       const DirectionField& field) {
  std::vector<Singularity> out;
  for (auto v : mesh.vertices()) {
    if (mesh.is_boundary(v) || mesh.is_isolated(v)) continue;
    if (const int k = vertex_index(mesh, frames, field, v); k != 0) out.push_back({v.idx(), k});
  }
  return out;
}

int turning_number(const TriMesh& mesh, const Frames& frames, const DirectionField& field,
                   const DualCycle& cycle) {
  // Eq. (10). The cycle's tangent in a face runs from the midpoint of its entry edge to the midpoint
  // of its exit edge; kappa_gamma at a crossing is the change of the tangent's angle to the crossed
  // edge, which unfolding across that edge preserves.
  const auto& hs = cycle.halfedges;
  const size_t n = hs.size();
  auto midpoint = [&](OpenMesh::HalfedgeHandle h) {
    return 0.5 * (mesh.point(mesh.from_vertex_handle(h)) + mesh.point(mesh.to_vertex_handle(h)));
  };
  double sum = 0;
  int p_sum = 0;
  for (size_t i = 0; i < n; ++i) {
    const auto h_in = hs[(i + n - 1) % n], h = hs[i], h_out = hs[(i + 1) % n];
    const Vec3 edge = mesh.point(mesh.to_vertex_handle(h)) - mesh.point(mesh.from_vertex_handle(h));
    const Vec3 t_before = midpoint(h) - midpoint(h_in);  // in face(h)
    const Vec3 t_after = midpoint(h_out) - midpoint(h);  // in face(opposite(h))
    const double a_before = angle_in_face(frames, face_of(mesh, h), t_before) - angle_in_face(frames, face_of(mesh, h), edge);
    const double a_after = angle_in_face(frames, opposite_face(mesh, h), t_after) -
                           angle_in_face(frames, opposite_face(mesh, h), edge);
    sum += kappa0(mesh, frames, h) - wrap_angle(a_after - a_before);
    p_sum += period_jump(mesh, field, h);
  }
  // The first sum is the base field's turning number: a whole number.
  return field.N * static_cast<int>(std::lround(sum / two_pi)) + p_sum;
}

double field_energy(const TriMesh& mesh, const Frames& frames, const DirectionField& field,
                    const std::vector<double>& weights) {
  double energy = 0;
  for (auto e : mesh.edges()) {
    if (mesh.is_boundary(e)) continue;
    const double k = field_curvature(mesh, frames, field, mesh.halfedge_handle(e, 0));
    energy += (weights.empty() ? 1.0 : weights[e.idx()]) * k * k;
  }
  return energy;
}

std::vector<Vec3> face_directions(const Frames& frames, const DirectionField& field, int f) {
  std::vector<Vec3> dirs(field.N);
  for (int k = 0; k < field.N; ++k) dirs[k] = direction_in_face(frames, f, field.theta[f] + two_pi * k / field.N);
  return dirs;
}

}  // namespace qr
