#include "field/spread_curvature.h"

#include "field/union_find.h"

#include <Eigen/CholmodSupport>
#include <Eigen/Sparse>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace qr {
namespace {
using SpMat = Eigen::SparseMatrix<double>;
constexpr double kDegree = 180 / std::numbers::pi;
constexpr int kHoldRounds = 4;
}  // namespace

Frames spread_curvature(const TriMesh& mesh, const Frames& frames, double length, double max_change_deg,
                        SpreadStats* stats) {
  SpreadStats local;
  SpreadStats& st = stats ? *stats : local;
  st = {};
  std::vector<int> slot(mesh.n_vertices(), -1);
  int n = 0;
  for (auto v : mesh.vertices())
    if (!mesh.is_boundary(v) && !mesh.is_isolated(v)) slot[v.idx()] = n++;
  if (n == 0 || !(length > 0)) return frames;
  Eigen::VectorXd mass = Eigen::VectorXd::Zero(n), delta(n);
  for (auto v : mesh.vertices())
    if (slot[v.idx()] >= 0) {
      delta[slot[v.idx()]] = frames.angle_defect[v.idx()];
      for (auto f : mesh.vf_range(v)) mass[slot[v.idx()]] += frames.area[f.idx()] / 3;
    }
  st.largest_defect_deg = delta.cwiseAbs().maxCoeff() * kDegree;
  // The edges between interior vertices (edge, row of its first halfedge's start, of its end):
  // the heat step's cotan weights, the potential's graph, and where the transport changes.
  struct InnerEdge {
    int edge, a, b;
  };
  std::vector<InnerEdge> inner;
  std::vector<Eigen::Triplet<double>> cotan, graph;
  UnionFind parts(n);
  for (auto e : mesh.edges()) {
    if (mesh.is_boundary(e)) continue;
    const auto h0 = mesh.halfedge_handle(e, 0);
    const int a = slot[mesh.from_vertex_handle(h0).idx()], b = slot[mesh.to_vertex_handle(h0).idx()];
    if (a < 0 || b < 0) continue;
    inner.push_back({e.idx(), a, b});
    double w = 0;
    for (auto h : {h0, mesh.opposite_halfedge_handle(h0)}) {
      const Vec3 apex = mesh.point(mesh.to_vertex_handle(mesh.next_halfedge_handle(h)));
      const Vec3 x = mesh.point(mesh.from_vertex_handle(h)) - apex, y = mesh.point(mesh.to_vertex_handle(h)) - apex;
      w += 0.5 * OpenMesh::dot(x, y) / OpenMesh::cross(x, y).norm();
    }
    if (w > 0) cotan.insert(cotan.end(), {{a, a, w}, {b, b, w}, {a, b, -w}, {b, a, -w}});
    graph.insert(graph.end(), {{a, a, 1.0}, {b, b, 1.0}, {a, b, -1.0}, {b, a, -1.0}});
    parts.unite(a, b);
  }
  // The potential's graph Laplacian has uniform weights: the change then spreads evenly over a
  // cone's edges (the heat step's own cotan flux, -t w (K(a) - K(b)), needs no second
  // factorization but concentrates on edges of large cotan weight: skull_lowres at its mean edge
  // 17 -> 55 singularities). One vertex per part of the graph held (a 1 added to its diagonal):
  // the right-hand side sums to 0 over each part, so the held vertex comes out 0 and the others
  // solve G u = rhs.
  for (int i = 0; i < n; ++i)
    if (parts.find(i) == i) graph.push_back({i, i, 1.0});
  SpMat laplacian(n, n), potential(n, n);
  laplacian.setFromTriplets(cotan.begin(), cotan.end());
  potential.setFromTriplets(graph.begin(), graph.end());
  // AMD alone, as the design's factorization (design.cpp): CHOLMOD's default also tries METIS,
  // which on these near-planar graphs costs more than it saves (igea at 1.07M faces: 11.6 -> 6.3 s).
  auto factorize = [](Eigen::CholmodSupernodalLLT<SpMat>& solver, const SpMat& matrix) {
    solver.cholmod().nmethods = 1;
    solver.cholmod().method[0].ordering = CHOLMOD_AMD;
    solver.cholmod().postorder = 1;
    solver.compute(matrix);
    if (solver.info() != Eigen::Success)
      throw std::runtime_error("spread_curvature: a Laplacian system is not positive definite");
  };
  Eigen::CholmodSupernodalLLT<SpMat> potential_solver, heat_solver;
  factorize(potential_solver, potential);
  SpMat heat = laplacian * (length * length);
  heat += SpMat(mass.asDiagonal());
  factorize(heat_solver, heat);
  // A cone too sharp to spread within max_change (a coarse tooth's tip, 155 degrees over three
  // faces) keeps its own defect: after each round the vertex of larger |defect| of every edge over
  // the limit is held, at most kHoldRounds rounds.
  std::vector<char> held(n, 0);
  for (int round = 0; round <= kHoldRounds; ++round) {
    Eigen::VectorXd moving = delta, kept = Eigen::VectorXd::Zero(n);
    for (int i = 0; i < n; ++i)
      if (held[i]) moving[i] = 0, kept[i] = delta[i];
    const Eigen::VectorXd spread = mass.cwiseProduct(heat_solver.solve(moving)) + kept;
    const Eigen::VectorXd u = potential_solver.solve(Eigen::VectorXd(spread - delta));
    // Over the halfedges into v the changes c = u_a - u_b sum to sum_a (u_a - u_v) = -(G u)(v) =
    // delta - delta'.
    double largest = 0;
    bool over = false;
    for (const auto& [edge, a, b] : inner) {
      const double c = std::abs(u[a] - u[b]);
      largest = std::max(largest, c);
      if (c * kDegree > max_change_deg) {
        held[std::abs(delta[a]) >= std::abs(delta[b]) ? a : b] = 1;
        over = true;
      }
    }
    if (over) continue;
    Frames out = frames;
    for (const auto& [edge, a, b] : inner) out.kappa0[edge] += u[a] - u[b];
    for (auto v : mesh.vertices())
      if (slot[v.idx()] >= 0) out.angle_defect[v.idx()] = spread[slot[v.idx()]];
    st.length = length;
    st.largest_change_deg = largest * kDegree;
    st.largest_spread_deg = spread.cwiseAbs().maxCoeff() * kDegree;
    st.held_vertices = static_cast<int>(std::count(held.begin(), held.end(), 1));
    return out;
  }
  return frames;
}

}  // namespace qr
