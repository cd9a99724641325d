// Grouped nested dissection (field/fill_ordering.h): on a real mesh's two-coordinates-per-vertex
// system it returns a permutation that keeps each vertex's unknowns together in increasing order,
// the same one twice, a solve in it equals CHOLMOD's AMD solve to 1e-8, and its factor is much
// smaller than the numbering's own.
#include "field/fill_ordering.h"
#include "field/mesh.h"

#include <catch2/catch.hpp>

#include <Eigen/CholmodSupport>
#include <Eigen/SparseCholesky>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace {

using SpMat = Eigen::SparseMatrix<double>;

// Two coordinates per vertex, numbered u of all vertices then v of all (so a group's unknowns are
// not neighbours in the numbering): the uniform graph Laplacian on each, a u-v coupling along the
// edges whose two vertices are both even (like the rotations across a cut), and a small shift.
SpMat two_coordinate_system(const qr::TriMesh& mesh, std::vector<int>& vertex_of) {
  const int V = mesh.n_vertices();
  std::vector<Eigen::Triplet<double>> t;
  for (auto e : mesh.edges()) {
    const int a = mesh.from_vertex_handle(mesh.halfedge_handle(e, 0)).idx();
    const int b = mesh.to_vertex_handle(mesh.halfedge_handle(e, 0)).idx();
    const bool cross = a % 2 == 0 && b % 2 == 0;
    for (int c = 0; c < 2; ++c) {
      const int ia = c * V + a, ib = (cross ? 1 - c : c) * V + b;
      t.emplace_back(ia, ia, 1), t.emplace_back(ib, ib, 1), t.emplace_back(ia, ib, -1), t.emplace_back(ib, ia, -1);
    }
  }
  for (int i = 0; i < 2 * V; ++i) t.emplace_back(i, i, 1e-3 * (1 + i % 7));
  SpMat M(2 * V, 2 * V);
  M.setFromTriplets(t.begin(), t.end());
  vertex_of.resize(2 * V);
  for (int i = 0; i < 2 * V; ++i) vertex_of[i] = i % V;
  return M;
}

}  // namespace

TEST_CASE("grouped nested dissection: a permutation of grouped unknowns, same solve, smaller factor",
          "[field][ordering]") {
  const qr::TriMesh mesh = qr::load_mesh(std::string(QR_DATA_DIR) + "/fandisk.obj");
  const int V = mesh.n_vertices();
  std::vector<int> vertex_of;
  const SpMat M = two_coordinate_system(mesh, vertex_of);
  const int n = static_cast<int>(M.rows());
  const std::vector<int> order = qr::grouped_nested_dissection(M, vertex_of, V);

  // A permutation; each vertex's two unknowns consecutive, u first.
  REQUIRE(static_cast<int>(order.size()) == n);
  std::vector<int> position(n, -1);
  for (int k = 0; k < n; ++k) {
    REQUIRE(order[k] >= 0);
    REQUIRE(order[k] < n);
    REQUIRE(position[order[k]] < 0);
    position[order[k]] = k;
  }
  for (int v = 0; v < V; ++v) REQUIRE(position[V + v] == position[v] + 1);
  // Deterministic.
  CHECK(qr::grouped_nested_dissection(M, vertex_of, V) == order);
  // Only the lower triangle stored: the graph is symmetrized, so the same ordering.
  const SpMat lower = M.triangularView<Eigen::Lower>();
  CHECK(qr::grouped_nested_dissection(lower, vertex_of, V) == order);

  // The solve in this ordering (a simplicial factorization of P M P^T in its given order) equals
  // CHOLMOD's own (AMD) solve.
  Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> P(n);
  for (int k = 0; k < n; ++k) P.indices()[order[k]] = k;
  const SpMat permuted = P * M * P.transpose();
  Eigen::SimplicialLLT<SpMat, Eigen::Lower, Eigen::NaturalOrdering<int>> nested(permuted);
  REQUIRE(nested.info() == Eigen::Success);
  Eigen::VectorXd b(n);
  for (int i = 0; i < n; ++i) b[i] = std::sin(0.37 * i) + 0.1 * (i % 5);
  const Eigen::VectorXd x = P.inverse() * nested.solve(P * b);
  Eigen::CholmodSupernodalLLT<SpMat> amd;
  amd.cholmod().nmethods = 1;
  amd.cholmod().method[0].ordering = CHOLMOD_AMD;
  amd.compute(M);
  REQUIRE(amd.info() == Eigen::Success);
  const Eigen::VectorXd y = amd.solve(b);
  CHECK((x - y).norm() <= 1e-8 * y.norm());
  CHECK((M * x - b).norm() <= 1e-10 * b.norm());

  // Fill: against the numbering's own order (u's then v's, the mesh's vertex order).
  Eigen::SimplicialLLT<SpMat, Eigen::Lower, Eigen::NaturalOrdering<int>> natural(M);
  REQUIRE(natural.info() == Eigen::Success);
  const double nested_fill = double(SpMat(nested.matrixL()).nonZeros());
  const double natural_fill = double(SpMat(natural.matrixL()).nonZeros());
  std::printf("fandisk, 2 coordinates per vertex: factor entries %.0f in nested dissection, %.0f in the numbering\n",
              nested_fill, natural_fill);
  CHECK(nested_fill < 0.5 * natural_fill);
}
