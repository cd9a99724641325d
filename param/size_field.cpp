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

// The largest value of each face and the faces within `radius` mean edges of it (that many rounds
// over edge neighbours, at least 1, at most 100).
void dilate_over(const TriMesh& mesh, double radius, std::vector<double>& value) {
  const int rounds = std::clamp(static_cast<int>(std::lround(radius)), 1, 100);
  std::vector<double> next(value.size());
  for (int round = 0; round < rounds; ++round) {
    for (auto fh : mesh.faces()) {
      double largest = value[fh.idx()];
      for (auto g : mesh.ff_range(fh)) largest = std::max(largest, value[g.idx()]);
      next[fh.idx()] = largest;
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

std::vector<double> error_size_field(const TriMesh& mesh, const Frames& frames, const std::vector<double>& scale,
                                     const std::vector<double>& error, const ErrorSizeOptions& options) {
  const std::size_t F = mesh.n_faces();
  if (!(options.edge_length > 0) || !std::isfinite(options.edge_length))
    throw InputError("size field: the edge length must be positive");
  if (!(options.target > 0) || !std::isfinite(options.target)) throw InputError("size field: the target must be positive");
  if (!(options.min_factor > 0 && options.min_factor <= 1)) throw InputError("size field: min_factor must be in (0, 1]");
  if (!(options.exponent > 0)) throw InputError("size field: the exponent must be positive");
  if (!(options.max_growth >= 1)) throw InputError("size field: max_growth must be at least 1");
  if (error.size() != F || (!scale.empty() && scale.size() != F))
    throw InputError("size field: " + std::to_string(error.size()) + " errors and " + std::to_string(scale.size()) +
                     " scales for " + std::to_string(F) + " faces");
  const double mean_edge = mean_edge_length(mesh);
  // The error a face's quads see: the largest within `spread` h (one sample stands for the quads
  // around it, and a shrink confined to one face would be averaged away by the grading).
  std::vector<double> seen = error;
  dilate_over(mesh, options.spread * options.edge_length / mean_edge, seen);
  // log of the shrink factor, and the weight of the growth that gives the quads back.
  std::vector<double> shrink(F), slack(F);
  for (std::size_t f = 0; f < F; ++f) {
    const double ratio = seen[f] / options.target;
    shrink[f] = ratio > 1 ? std::max(std::log(options.min_factor), -options.exponent * std::log(ratio)) : 0.0;
    slack[f] = std::clamp(2 * (1 - ratio), 0.0, 1.0);
  }
  if (options.grading > 0) {
    const double radius = options.grading * options.edge_length / mean_edge;
    average_over(mesh, frames, radius, shrink);
    average_over(mesh, frames, radius, slack);
  }
  std::vector<double> shrunk(F);
  double quads_before = 0;  // sum A_f / s_f^2 of the measured map
  for (std::size_t f = 0; f < F; ++f) {
    const double before = scale.empty() ? 1.0 : scale[f];
    shrunk[f] = before * std::exp(shrink[f]);
    quads_before += frames.area[f] / (before * before);
  }
  const auto quads_at = [&](double g) {
    double quads = 0;
    for (std::size_t f = 0; f < F; ++f) quads += frames.area[f] / std::pow(shrunk[f] * std::pow(g, slack[f]), 2);
    return quads;
  };
  // The growth g: quads_at decreases in g; bisection on [1, max_growth] (a fixed number of steps:
  // deterministic, and 2^-50 of the interval is far below any effect on the map).
  double g = 1;
  if (quads_at(1) > quads_before) {
    double lo = 1, hi = options.max_growth;
    if (quads_at(hi) > quads_before) {
      lo = hi;
    } else {
      for (int step = 0; step < 50; ++step) {
        const double mid = (lo + hi) / 2;
        (quads_at(mid) > quads_before ? lo : hi) = mid;
      }
    }
    g = lo;
  }
  for (std::size_t f = 0; f < F; ++f) shrunk[f] *= std::pow(g, slack[f]);
  return shrunk;
}

}  // namespace qr
