#include "param/size_field.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace qr {

namespace {

void check(const TriMesh& mesh, const SizeFieldOptions& options) {
  if (!(options.edge_length > 0) || !std::isfinite(options.edge_length))
    throw InputError("size field: the edge length must be positive");
  if (!(options.tolerance > 0) || !std::isfinite(options.tolerance))
    throw InputError("size field: the tolerance must be positive");
  if (!(options.min_scale > 0 && options.min_scale <= 1)) throw InputError("size field: min_scale must be in (0, 1]");
  if (!options.feature_edge.empty() && options.feature_edge.size() != mesh.n_edges())
    throw InputError("size field: feature_edge has " + std::to_string(options.feature_edge.size()) + " values for " +
                     std::to_string(mesh.n_edges()) + " edges");
}

// Area-weighted averaging of `value` over each face and its edge neighbours, repeated: after n
// rounds the support has a radius of about sqrt(n) mean edges, so `radius` (in mean edges) takes
// radius^2 rounds (at least 1, at most 400).
void average_over(const TriMesh& mesh, const Frames& frames, double radius, std::vector<double>& value) {
  const int rounds = std::clamp(static_cast<int>(std::lround(radius * radius)), 1, 400);
  std::vector<double> next(value.size());
  for (int round = 0; round < rounds; ++round) {
    for (auto fh : mesh.faces()) {
      const int f = fh.idx();
      double sum = frames.area[f] * value[f], weight = frames.area[f];
      for (auto g : mesh.ff_range(fh)) sum += frames.area[g.idx()] * value[g.idx()], weight += frames.area[g.idx()];
      next[f] = sum / weight;
    }
    value.swap(next);
  }
}

}  // namespace

std::vector<double> quad_scale_curvature(const TriMesh& mesh, const Frames& frames, const SizeFieldOptions& options) {
  check(mesh, options);
  const int F = static_cast<int>(mesh.n_faces());
  std::vector<double> k(F, 0.0);
  for (auto e : mesh.edges()) {
    if (mesh.is_boundary(e) || (!options.feature_edge.empty() && options.feature_edge[e.idx()])) continue;
    const int f = mesh.face_handle(mesh.halfedge_handle(e, 0)).idx(), g = mesh.face_handle(mesh.halfedge_handle(e, 1)).idx();
    // Half of the edge's integrated curvature |dihedral| |e| to each of its faces.
    const double angle = std::acos(std::clamp(OpenMesh::dot(frames.normal[f], frames.normal[g]), -1.0, 1.0));
    const double half = angle * mesh.calc_edge_length(e) / 2;
    k[f] += half;
    k[g] += half;
  }
  for (int f = 0; f < F; ++f) k[f] /= frames.area[f];
  average_over(mesh, frames, 0.5 * options.edge_length / mean_edge_length(mesh), k);
  return k;
}

double normalize_size_field(const Frames& frames, std::vector<double>& scale) {
  double area = 0, quads = 0;  // quads in units of 1 / h^2
  for (size_t f = 0; f < scale.size(); ++f) area += frames.area[f], quads += frames.area[f] / (scale[f] * scale[f]);
  const double g = area > 0 ? std::sqrt(quads / area) : 1.0;
  for (double& s : scale) s *= g;
  return g;
}

std::vector<double> curvature_size_field(const TriMesh& mesh, const Frames& frames, const SizeFieldOptions& options) {
  const std::vector<double> k = quad_scale_curvature(mesh, frames, options);
  std::vector<double> scale(k.size());
  for (size_t f = 0; f < k.size(); ++f) {
    // Sagitta k a^2 / 8 = tolerance h at side a = h sqrt(8 tolerance / (k h)).
    const double kh = k[f] * options.edge_length;
    scale[f] = kh > 0 ? std::clamp(std::sqrt(8 * options.tolerance / kh), options.min_scale, 1.0) : 1.0;
  }
  // Grading: a seamless map can only change its spacing gradually (a change of scale across a
  // band is curl the least squares turns into shear and flips), so log s is averaged over
  // `grading` h.
  if (options.grading > 0) {
    for (double& s : scale) s = std::log(s);
    average_over(mesh, frames, options.grading * options.edge_length / mean_edge_length(mesh), scale);
    for (double& s : scale) s = std::exp(s);
  }
  normalize_size_field(frames, scale);
  return scale;
}

}  // namespace qr
