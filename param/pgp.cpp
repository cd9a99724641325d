#include "param/pgp.h"
#include "param/huge_pages.h"
#include "param/parallel_chunks.h"
#include "param/stage_timer.h"

#include <Eigen/CholmodSupport>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <Eigen/Sparse>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>

namespace qr {
namespace {

using OpenMesh::HalfedgeHandle;
using Mat4 = Eigen::Matrix4d;
using Vec4 = Eigen::Vector4d;
using SpMat = Eigen::SparseMatrix<double>;
constexpr double two_pi = 2 * std::numbers::pi;

int mod4(int k) { return ((k % 4) + 4) % 4; }

// R^s on the phases (Re z_u, Im z_u, Re z_v, Im z_v): the quarter turn (u, v) -> (-v, u) sends
// (z_u, z_v) to (conj z_v, z_u). A signed permutation, (R^s x)[r] = sign[r] x[from[r]]: the
// assembly and the lifting apply it per corner, millions of times at 1M faces, as moves and sign
// flips (exact) rather than 4x4 products.
struct QuarterTurns {
  std::array<int, 4> from;
  std::array<double, 4> sign;
};

const QuarterTurns& quarter_turns(int s) {
  static const std::array<QuarterTurns, 4> powers = [] {
    Mat4 R;
    R << 0, 0, 1, 0,  //
        0, 0, 0, -1,  //
        1, 0, 0, 0,   //
        0, 1, 0, 0;
    std::array<QuarterTurns, 4> p;
    Mat4 Rs = Mat4::Identity();
    for (int k = 0; k < 4; ++k, Rs = R * Rs)
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c)
          if (Rs(r, c) != 0) p[k].from[r] = c, p[k].sign[r] = Rs(r, c);
    return p;
  }();
  return powers[mod4(s)];
}

// R^s x.
Vec4 turned(int s, const Vec4& x) {
  const QuarterTurns& q = quarter_turns(s);
  return Vec4(q.sign[0] * x[q.from[0]], q.sign[1] * x[q.from[1]], q.sign[2] * x[q.from[2]], q.sign[3] * x[q.from[3]]);
}

// R^a M R^b; (M R^b)(r, c) = M(r, from_-b[c]) sign_-b[c] since R^b = (R^-b)^T.
Mat4 turned(int a, const Mat4& M, int b) {
  const QuarterTurns &qa = quarter_turns(a), &qb = quarter_turns(-b);
  Mat4 out;
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) out(r, c) = qa.sign[r] * qb.sign[c] * M(qa.from[r], qb.from[c]);
  return out;
}

// Multiplication of z_u by exp(2 pi i du) and of z_v by exp(2 pi i dv).
Mat4 phase_shift(double du, double dv) {
  Mat4 E = Mat4::Zero();
  const double cu = std::cos(two_pi * du), su = std::sin(two_pi * du);
  const double cv = std::cos(two_pi * dv), sv = std::sin(two_pi * dv);
  E.block<2, 2>(0, 0) << cu, -su, su, cu;
  E.block<2, 2>(2, 2) << cv, -sv, sv, cv;
  return E;
}

UV turn(UV x, int r) {
  for (int k = 0; k < mod4(r); ++k) x = UV{-x.v, x.u};
  return x;
}

// The field's two directions per face, and the metric scale 1 / (h s_f).
struct FaceAxes {
  std::vector<Vec3> U, V;
  std::vector<double> inv_h;
};

FaceAxes face_axes(const TriMesh& mesh, const Frames& frames, const DirectionField& field,
                   const PgpOptions& options) {
  const int F = mesh.n_faces();
  FaceAxes axes{std::vector<Vec3>(F), std::vector<Vec3>(F), std::vector<double>(F)};
  for_each_chunk(F, [&](int, std::size_t begin, std::size_t end) {
    for (std::size_t f = begin; f < end; ++f) {
      axes.U[f] = direction_in_face(frames, f, field.theta[f]);
      axes.V[f] = OpenMesh::cross(frames.normal[f], axes.U[f]);
      const double s = options.face_scale.empty() ? 1.0 : options.face_scale[f];
      axes.inv_h[f] = 1.0 / (options.edge_length * s);
    }
  });
  return axes;
}

// Matching of the dual edge of halfedge h, in the direction face(h) -> face(opposite(h)).
int matching_along(const TriMesh& mesh, const std::vector<int>& matching, HalfedgeHandle h) {
  const auto e = mesh.edge_handle(h);
  return mesh.halfedge_handle(e, 0) == h ? matching[e.idx()] : mod4(-matching[e.idx()]);
}

// A symmetric matrix on the 2F face unknowns of the curl correction: per row its diagonal and up
// to 3 off-diagonal couplings.
struct FaceGraphSystem {
  HugeVector<double> diagonal;
  HugeVector<std::array<int, 3>> neighbor;
  HugeVector<std::array<double, 3>> weight;
};

// Jacobi-preconditioned conjugate gradients from x = 0, until |b - Ax| <= tolerance |b| or
// `iterations` steps (Hestenes-Stiefel). Written out rather than Eigen's ConjugateGradient: the
// fixed-width rows make the product a gather (no scatter of a symmetric half), the vector updates
// share two passes per step instead of six, and each pass runs in deterministic chunks on the
// cores (param/parallel_chunks.h); at 1M faces this solve is the largest part of PGP.
HugeVector<double> conjugate_gradients(const FaceGraphSystem& A, const HugeVector<double>& b, double tolerance,
                                       int iterations) {
  const std::size_t n = b.size();
  HugeVector<double> inverse_diagonal(n), x(n, 0.0), r = b, p(n), q(n);
  const double rr0 = chunked_sum(n, [&](std::size_t i) {
    inverse_diagonal[i] = A.diagonal[i] != 0 ? 1 / A.diagonal[i] : 1;
    p[i] = inverse_diagonal[i] * r[i];
    return b[i] * b[i];
  });
  double rz = chunked_sum(n, [&](std::size_t i) { return r[i] * p[i]; });
  const double threshold = tolerance * tolerance * rr0;
  for (int it = 0; it < iterations; ++it) {
    const double pq = chunked_sum(n, [&](std::size_t i) {
      const auto& j = A.neighbor[i];
      const auto& w = A.weight[i];
      q[i] = A.diagonal[i] * p[i] + w[0] * p[j[0]] + w[1] * p[j[1]] + w[2] * p[j[2]];
      return p[i] * q[i];
    });
    if (!(pq > 0)) break;  // p in the null space (r is then 0 up to rounding)
    const double alpha = rz / pq;
    std::array<double, chunk_count> rz_part{}, rr_part{};
    for_each_chunk(n, [&](int c, std::size_t begin, std::size_t end) {
      double rz_sum = 0, rr_sum = 0;
      for (std::size_t i = begin; i < end; ++i) {
        x[i] += alpha * p[i];
        r[i] -= alpha * q[i];
        rz_sum += r[i] * r[i] * inverse_diagonal[i];
        rr_sum += r[i] * r[i];
      }
      rz_part[c] = rz_sum, rr_part[c] = rr_sum;
    });
    double rz_next = 0, rr = 0;
    for (int c = 0; c < chunk_count; ++c) rz_next += rz_part[c], rr += rr_part[c];
    if (rr < threshold) break;
    const double beta = rz_next / rz;
    rz = rz_next;
    for_each_chunk(n, [&](int, std::size_t begin, std::size_t end) {
      for (std::size_t i = begin; i < end; ++i) p[i] = inverse_diagonal[i] * r[i] + beta * p[i];
    });
  }
  return x;
}

// Curl correction (PGP §4.3, here anisotropic): log-scales (a_u, a_v) per face so that the 1-forms
// e^a (E . U_f) / h of neighbouring faces agree on their shared edge (a discrete curl-free
// condition), on scale differences linearized around a = 0, in least squares (conjugate gradients
// from a = 0, capped), then shrunk into the spacing band. Returns the per-face factors e^a (all 1
// when disabled) and fills the RMS mismatch.
std::vector<std::array<double, 2>> curl_scales(const TriMesh& mesh, const FaceAxes& axes,
                                               const std::vector<int>& matching,
                                               const PgpOptions& options, PgpStats& stats) {
  const int F = mesh.n_faces();
  std::vector<std::array<double, 2>> scale(F, {1.0, 1.0});
  // Per interior edge and per component c of face f: the 1-form from f (alpha) and the matched
  // component c' of g with its sign (beta); x_f = R^-r x_g.
  struct Row {
    int f, cf, g, cg;
    double alpha, beta;
  };
  std::vector<int> interior;  // rows 2k and 2k + 1 come from edge interior[k]
  interior.reserve(mesh.n_edges());
  for (auto e : mesh.edges())
    if (!mesh.is_boundary(e)) interior.push_back(e.idx());
  HugeVector<Row> rows(2 * interior.size());
  for_each_chunk(interior.size(), [&](int, std::size_t begin, std::size_t end) {
    for (std::size_t k = begin; k < end; ++k) {
      const auto h = mesh.halfedge_handle(OpenMesh::EdgeHandle(interior[k]), 0);
      const int f = mesh.face_handle(h).idx(), g = mesh.opposite_face_handle(h).idx();
      const Vec3 E = edge_vector(mesh, h);
      const double g_uv[2] = {OpenMesh::dot(E, axes.U[g]) * axes.inv_h[g],
                              OpenMesh::dot(E, axes.V[g]) * axes.inv_h[g]};
      const double f_uv[2] = {OpenMesh::dot(E, axes.U[f]) * axes.inv_h[f],
                              OpenMesh::dot(E, axes.V[f]) * axes.inv_h[f]};
      // x_f = R^-r x_g with R^-1 (a, b) = (b, -a).
      const int r = matching[interior[k]];
      for (int c = 0; c < 2; ++c) {
        // Component of R^-r (a, b) for c: which g component and sign.
        static constexpr int comp[4][2] = {{0, 1}, {1, 0}, {0, 1}, {1, 0}};
        static constexpr double sign[4][2] = {{1, 1}, {1, -1}, {-1, -1}, {-1, 1}};
        const int cg = comp[r][c];
        rows[2 * k + c] = {f, c, g, cg, f_uv[c], sign[r][c] * g_uv[cg]};
      }
    }
  });
  auto rms = [&](const std::vector<std::array<double, 2>>& s) {
    const double sum = chunked_sum(rows.size(), [&](std::size_t k) {
      const Row& q = rows[k];
      const double d = q.alpha * s[q.f][q.cf] - q.beta * s[q.g][q.cg];
      return d * d;
    });
    return rows.empty() ? 0.0 : std::sqrt(sum / rows.size());
  };
  stats.curl_before = rms(scale);
  if (!options.curl_correction || rows.empty()) {
    stats.curl_after = stats.curl_before;
    return scale;
  }
  // Normal equations: per unknown its diagonal and its couplings, at most one per edge of its face
  // (3; unused slots couple to itself with weight 0).
  const int n = 2 * F;
  FaceGraphSystem A{HugeVector<double>(n, 0), HugeVector<std::array<int, 3>>(n),
                    HugeVector<std::array<double, 3>>(n, {0, 0, 0})};
  for (int i = 0; i < n; ++i) A.neighbor[i] = {i, i, i};
  std::vector<unsigned char> used(n, 0);
  HugeVector<double> rhs(n, 0.0);
  // Row: the mismatch alpha e^{d/2} - beta e^{-d/2}, d = a_f - a_g, linearized: it depends on
  // scale differences only, so a uniform shrink of the field (spacing drifting up) gains nothing.
  for (const Row& q : rows) {
    const int i = 2 * q.f + q.cf, j = 2 * q.g + q.cg;
    const double c = (q.alpha + q.beta) / 2, r = q.beta - q.alpha;
    A.diagonal[i] += c * c;
    A.diagonal[j] += c * c;
    A.neighbor[i][used[i]] = j, A.weight[i][used[i]++] = -c * c;
    A.neighbor[j][used[j]] = i, A.weight[j][used[j]++] = -c * c;
    rhs[i] += c * r;
    rhs[j] -= c * r;
  }
  // Jacobi-preconditioned CG, much cheaper than a factorization of this face graph. The solution
  // is shrunk into the spacing band afterwards, so a loose tolerance (and an iteration cap) is
  // enough; its smooth part, which CG finds last, matters least.
  HugeVector<double> a = conjugate_gradients(A, rhs, 1e-4, 150);
  // Spacing kept within the band: the log-scales are shrunk as a whole until 99 % of them are in it
  // (a smooth profile; clipping alone would make steps), the rest clipped. Beyond the band, the
  // field's non-integrability is left to dislocations.
  const double limit = std::log1p(options.curl_scale_limit);
  std::vector<double> magnitude(2 * F);
  for (int i = 0; i < 2 * F; ++i) magnitude[i] = std::abs(a[i]);
  std::nth_element(magnitude.begin(), magnitude.begin() + (2 * F - 1) * 99 / 100, magnitude.end());
  const double p99 = magnitude[(2 * F - 1) * 99 / 100];
  if (p99 > limit)
    for (double& ai : a) ai *= limit / p99;
  for (int f = 0; f < F; ++f)
    scale[f] = {std::exp(std::clamp(a[2 * f], -limit, limit)), std::exp(std::clamp(a[2 * f + 1], -limit, limit))};
  stats.curl_after = rms(scale);
  return scale;
}

// The PGP system A = L + lambda C in 4x4 blocks, one block row per vertex (or, on coarse levels, per
// cluster of vertices), stored flat: row i holds (column[k], block[k]) for k in [start[i],
// start[i + 1]), the diagonal block included. `mass` weighs each row in the shift sigma D of the
// inverse iteration (the vertex degree, summed over a cluster); `rhs` = lambda c is the pull of the
// held coordinates. E(x) = x^T A x - 2 rhs^T x.
struct PhaseSystem {
  std::vector<int> start;
  HugeVector<int> column;
  HugeVector<Mat4> block;
  std::vector<double> mass;
  Eigen::VectorXd rhs;
  int rows() const { return static_cast<int>(mass.size()); }
};

// z_u and z_v of every row back to unit modulus (the phases' constraint).
void normalize_phases(Eigen::VectorXd& x) {
  for (Eigen::Index i = 0; i < x.size() / 2; ++i) {
    const double n = std::sqrt(x[2 * i] * x[2 * i] + x[2 * i + 1] * x[2 * i + 1]);
    if (n > 1e-300) x.segment<2>(2 * i) /= n;
  }
}

// One level of the hierarchy: rows paired along their strongest coupling (greedy, in row order),
// with per fine row the transport T (orthogonal) such that z_fine ~ T z_cluster.
struct Coarsening {
  std::vector<int> cluster;
  HugeVector<Mat4> transport;
  int clusters = 0;
};

Mat4 orthogonal_part(const Mat4& M) {
  const Eigen::JacobiSVD<Mat4> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return svd.matrixU() * svd.matrixV().transpose();
}

Coarsening pair_rows(const PhaseSystem& A) {
  const int n = A.rows();
  Coarsening c{std::vector<int>(n, -1), HugeVector<Mat4>(n, Mat4::Identity()), 0};
  std::vector<int> coupling(n, -1);  // per paired row j: the block A_ij of its cluster's first row i
  for (int i = 0; i < n; ++i) {
    if (c.cluster[i] >= 0) continue;
    int best = -1, best_block = -1;
    double strongest = 0;
    for (int k = A.start[i]; k < A.start[i + 1]; ++k) {
      const int j = A.column[k];
      if (j != i && c.cluster[j] < 0 && A.block[k].squaredNorm() > strongest)
        strongest = A.block[k].squaredNorm(), best = j, best_block = k;
    }
    c.cluster[i] = c.clusters;
    if (best >= 0) c.cluster[best] = c.clusters, coupling[best] = best_block;
    ++c.clusters;
  }
  // With z_i fixed, the pair's energy is smallest near z_j = -A_ji z_i / A_jj (A_ji = A_ij^T).
  for_each_chunk(n, [&](int, std::size_t begin, std::size_t end) {
    for (std::size_t j = begin; j < end; ++j)
      if (coupling[j] >= 0) c.transport[j] = orthogonal_part(-A.block[coupling[j]].transpose());
  });
  return c;
}

// a b, written out: Eigen's fixed-size product is not inlined in the restriction's loop, which
// makes millions of them at 1M faces.
Mat4 product(const Mat4& a, const Mat4& b) {
  Mat4 out;
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      out(r, c) = a(r, 0) * b(0, c) + a(r, 1) * b(1, c) + a(r, 2) * b(2, c) + a(r, 3) * b(3, c);
  return out;
}

// The Galerkin system P^T A P of the coarse level, P = the block prolongation of `c`.
PhaseSystem restrict_system(const PhaseSystem& A, const Coarsening& c) {
  const int n = A.rows();
  // Members of each cluster, in row order (a counting sort).
  std::vector<int> first(c.clusters + 1, 0), members(n);
  for (int i = 0; i < n; ++i) ++first[c.cluster[i] + 1];
  for (int k = 0; k < c.clusters; ++k) first[k + 1] += first[k];
  std::vector<int> fill(first.begin(), first.end() - 1);
  for (int i = 0; i < n; ++i) members[fill[c.cluster[i]]++] = i;

  // Transports of cluster leaders are the identity: their products are skipped (half the rows,
  // half the columns).
  std::vector<char> moved(n);
  for (int i = 0; i < n; ++i) moved[i] = c.transport[i] != Mat4::Identity();
  PhaseSystem C;
  C.start.assign(c.clusters + 1, 0);
  C.mass.assign(c.clusters, 0);
  C.rhs = Eigen::VectorXd::Zero(4 * c.clusters);
  // The coarse rows are built in chunks (param/parallel_chunks.h), each into its own arrays, then
  // copied into place. In a row, slot[cj] is where coarse column cj sits (-1: not yet), so that each
  // product is added in place; the row's distinct columns are then sorted (the Gauss-Seidel sums
  // run in column order) and its blocks copied out in that order.
  struct Rows {
    HugeVector<int> column;
    HugeVector<Mat4> block;
  };
  std::array<Rows, chunk_count> part;
  for_each_chunk(c.clusters, [&](int chunk, std::size_t begin, std::size_t end) {
    Rows& out = part[chunk];
    std::size_t bound = 0;  // the members' fine blocks: at least as many as the coarse ones
    for (int m = first[begin]; m < first[end]; ++m) bound += A.start[members[m] + 1] - A.start[members[m]];
    out.column.reserve(bound);
    out.block.reserve(bound);
    std::vector<int> slot(c.clusters, -1);
    std::vector<std::pair<int, int>> order;  // (coarse column, slot)
    std::vector<Mat4> row;
    for (std::size_t ci = begin; ci < end; ++ci) {
      row.clear();
      order.clear();
      for (int m = first[ci]; m < first[ci + 1]; ++m) {
        const int i = members[m];
        const Mat4 Tt = c.transport[i].transpose();
        C.mass[ci] += A.mass[i];
        C.rhs.segment<4>(4 * ci) += Tt * A.rhs.segment<4>(4 * i);
        for (int k = A.start[i]; k < A.start[i + 1]; ++k) {
          const int j = A.column[k], cj = c.cluster[j];
          Mat4 b = moved[i] ? product(Tt, A.block[k]) : A.block[k];
          if (moved[j]) b = product(b, c.transport[j]);
          if (slot[cj] < 0) {
            slot[cj] = static_cast<int>(row.size());
            order.push_back({cj, slot[cj]});
            row.push_back(b);
          } else {
            row[slot[cj]] += b;
          }
        }
      }
      std::sort(order.begin(), order.end());
      C.start[ci + 1] = static_cast<int>(order.size());
      for (const auto& [cj, s] : order) {
        slot[cj] = -1;
        out.column.push_back(cj);
        out.block.push_back(row[s]);
      }
    }
  });
  for (int ci = 0; ci < c.clusters; ++ci) C.start[ci + 1] += C.start[ci];
  C.column.resize(C.start[c.clusters]);
  C.block.resize(C.start[c.clusters]);
  for_each_chunk(c.clusters, [&](int chunk, std::size_t begin, std::size_t) {
    std::copy(part[chunk].column.begin(), part[chunk].column.end(), C.column.begin() + C.start[begin]);
    std::copy(part[chunk].block.begin(), part[chunk].block.end(), C.block.begin() + C.start[begin]);
  });
  return C;
}

// x <- normalize((A + sigma D)^-1 (sigma D x + rhs)), `iterations` times on one CHOLMOD
// factorization (AMD ordering: METIS's tries cost more than they save on these graphs).
void inverse_iteration(const PhaseSystem& A, double sigma, int iterations, Eigen::VectorXd& x) {
  const int n = A.rows();
  std::vector<Eigen::Triplet<double>> trip;
  Eigen::VectorXd shift(4 * n);
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < 4; ++k) shift[4 * i + k] = sigma * A.mass[i];
    for (int k = A.start[i]; k < A.start[i + 1]; ++k) {
      const int j = A.column[k];
      const Mat4& B = A.block[k];
      if (j > i) continue;
      for (int r = 0; r < 4; ++r)
        for (int s = 0; s < (j == i ? r + 1 : 4); ++s)
          if (B(r, s) != 0 || (j == i && r == s)) trip.emplace_back(4 * i + r, 4 * j + s, B(r, s) + (j == i && r == s ? shift[4 * i + r] : 0));
    }
  }
  SpMat M(4 * n, 4 * n);
  M.setFromTriplets(trip.begin(), trip.end());
  Eigen::CholmodSupernodalLLT<SpMat, Eigen::Lower> solver;
  solver.cholmod().nmethods = 1;
  solver.cholmod().method[0].ordering = CHOLMOD_AMD;
  solver.compute(M);
  if (solver.info() != Eigen::Success) throw std::runtime_error("param: PGP factorization failed");
  for (int it = 0; it < iterations; ++it) {
    x = solver.solve(Eigen::VectorXd(shift.cwiseProduct(x) + A.rhs));
    normalize_phases(x);
  }
}

// Gauss–Seidel on the phases: each row in turn takes the minimizer of E with the others fixed,
// projected back to unit z_u, z_v (Instant Meshes' smoothing, on PGP's energy).
void smooth_phases(const PhaseSystem& A, int sweeps, Eigen::VectorXd& x) {
  const int n = A.rows();
  HugeVector<Mat4> diagonal_inverse(n);
  for (int i = 0; i < n; ++i)
    for (int k = A.start[i]; k < A.start[i + 1]; ++k)
      if (A.column[k] == i) diagonal_inverse[i] = A.block[k].inverse();
  // The products are written out on the column-major blocks: this loop is PGP's largest (ten
  // sweeps over every level), and Eigen's fixed-size product is not inlined here.
  auto add_product = [](double sign, const Mat4& B, const double* z, double* g) {
    const double* b = B.data();
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) g[r] += sign * b[4 * c + r] * z[c];
  };
  double* const xs = x.data();
  for (int sweep = 0; sweep < sweeps; ++sweep)
    for (int i = 0; i < n; ++i) {
      double g[4] = {A.rhs[4 * i], A.rhs[4 * i + 1], A.rhs[4 * i + 2], A.rhs[4 * i + 3]};
      for (int k = A.start[i]; k < A.start[i + 1]; ++k)
        if (A.column[k] != i) add_product(-1, A.block[k], xs + 4 * A.column[k], g);
      double z[4] = {0, 0, 0, 0};
      add_product(1, diagonal_inverse[i], g, z);
      for (int c = 0; c < 2; ++c) {
        const double m = std::sqrt(z[2 * c] * z[2 * c] + z[2 * c + 1] * z[2 * c + 1]);
        if (m > 1e-300) xs[4 * i + 2 * c] = z[2 * c] / m, xs[4 * i + 2 * c + 1] = z[2 * c + 1] / m;
      }
    }
}

// The phases minimizing E on unit z_u, z_v: pair rows into a hierarchy down to
// `options.coarse_vertices` rows, solve the coarsest by inverse iteration from a deterministic
// pseudo-random start, then carry the phases up level by level (z_fine = T z_cluster) and smooth
// them with Gauss–Seidel. Small meshes are the coarsest level: plain inverse iteration.
Eigen::VectorXd solve_phases(PhaseSystem fine, const PgpOptions& options, StageTimer& progress) {
  std::vector<PhaseSystem> levels;
  std::vector<Coarsening> maps;
  levels.push_back(std::move(fine));
  while (static_cast<int>(levels.back().rows()) > options.coarse_vertices) {
    Coarsening c = pair_rows(levels.back());
    if (c.clusters > 0.9 * levels.back().rows()) break;  // nothing left to pair
    levels.push_back(restrict_system(levels.back(), c));
    maps.push_back(std::move(c));
  }
  progress.done("hierarchy");
  const int n = levels.back().rows();
  // Start: deterministic pseudo-random phases (a constant start sits near a poor stationary point).
  Eigen::VectorXd x(4 * n);
  for (int i = 0; i < 2 * n; ++i) {
    const double angle = two_pi * std::fmod(0.6180339887498949 * (i + 1) * (i + 1), 1.0);
    x.segment<2>(2 * i) << std::cos(angle), std::sin(angle);
  }
  inverse_iteration(levels.back(), options.shift, options.iterations, x);
  progress.done("coarse solve");
  for (int l = static_cast<int>(maps.size()) - 1; l >= 0; --l) {
    const Coarsening& c = maps[l];
    Eigen::VectorXd y(4 * c.cluster.size());
    for (size_t i = 0; i < c.cluster.size(); ++i) y.segment<4>(4 * i) = c.transport[i] * x.segment<4>(4 * c.cluster[i]);
    normalize_phases(y);
    smooth_phases(levels[l], options.sweeps, y);
    x = std::move(y);
    levels.pop_back();
  }
  return x;
}

// Per halfedge h with a face: s such that face(h)'s coordinates are R^s times the coordinates of
// the vertex frame of to_vertex(h). Each vertex takes the frame of its first face (the one after
// the border on border vertices) and walks counterclockwise, adding the matching of each crossed
// edge. `open` marks the vertices where the walk does not close (field singularities mod 4).
std::vector<int> corner_turns(const TriMesh& mesh, const std::vector<int>& matching,
                              std::vector<bool>& open) {
  std::vector<int> turns(mesh.n_halfedges(), 0);
  open.assign(mesh.n_vertices(), false);
  for (auto v : mesh.vertices()) {
    HalfedgeHandle start;
    for (auto h : mesh.voh_range(v)) {
      if (mesh.is_boundary(h)) continue;
      if (!start.is_valid()) start = h;
      if (mesh.is_boundary(mesh.opposite_halfedge_handle(h))) {
        start = h;
        break;
      }
    }
    if (!start.is_valid()) continue;
    int s = 0;
    for (HalfedgeHandle h = start;;) {
      const auto p = mesh.prev_halfedge_handle(h);  // the halfedge of face(h) into v
      turns[p.idx()] = s;
      const auto next = mesh.opposite_halfedge_handle(p);
      if (mesh.is_boundary(next)) break;
      s = mod4(s + matching_along(mesh, matching, p));
      if (next == start) {
        open[v.idx()] = s != 0;
        break;
      }
      h = next;
    }
  }
  return turns;
}

}  // namespace

std::vector<int> field_matching(const TriMesh& mesh, const Frames& frames, const DirectionField& field,
                                double* residual) {
  // With tau the representative of f carried into g by unfolding across the edge, the field
  // curvature is kappa_d = theta_g - tau + k pi/2 for an integer k whatever sign convention the
  // period jump uses; then R^k U_g ~ U_f, i.e. x_g = R^k x_f.
  std::vector<int> matching(mesh.n_edges(), 0);
  std::array<double, chunk_count> worst{};
  for_each_chunk(mesh.n_edges(), [&](int chunk, std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      const OpenMesh::EdgeHandle e(static_cast<int>(i));
      if (mesh.is_boundary(e)) continue;
      const auto h = mesh.halfedge_handle(e, 0);
      const int f = mesh.face_handle(h).idx(), g = mesh.opposite_face_handle(h).idx();
      const Vec3 E = edge_vector(mesh, h);
      const double tau = field.theta[f] - angle_in_face(frames, f, E) + angle_in_face(frames, g, E);
      const double k = (field_curvature(mesh, frames, field, h) - (field.theta[g] - tau)) / (std::numbers::pi / 2);
      const double kr = std::round(k);
      worst[chunk] = std::max(worst[chunk], std::abs(wrap_angle((k - kr) * std::numbers::pi / 2)));
      matching[i] = mod4(static_cast<int>(kr));
    }
  });
  if (residual) *residual = *std::max_element(worst.begin(), worst.end());
  return matching;
}

double edge_length_for_quads(const TriMesh& mesh, int target_quads) {
  if (target_quads <= 0) throw InputError("param: the target number of quads must be positive");
  double area = 0;
  for (auto f : mesh.faces()) area += mesh.calc_face_area(f);
  return std::sqrt(area / target_quads);
}

Parameterization periodic_parameterization(const TriMesh& mesh, const Frames& frames,
                                           const DirectionField& field, const PgpOptions& options,
                                           PgpStats* stats_out) {
  const int V = mesh.n_vertices(), F = mesh.n_faces();
  if (!(options.edge_length > 0) || !std::isfinite(options.edge_length))
    throw InputError("param: the edge length must be positive and finite");
  if (!options.face_scale.empty() && static_cast<int>(options.face_scale.size()) != F)
    throw InputError("param: face_scale has " + std::to_string(options.face_scale.size()) + " values for " +
                     std::to_string(F) + " faces");
  for (double s : options.face_scale)
    if (!(s > 0) || !std::isfinite(s)) throw InputError("param: face_scale values must be positive and finite");
  if (!options.feature_edge.empty() && options.feature_edge.size() != mesh.n_edges())
    throw InputError("param: feature_edge has " + std::to_string(options.feature_edge.size()) + " values for " +
                     std::to_string(mesh.n_edges()) + " edges");
  if (field.N != 4) throw InputError("param: the field must be a 4-field (N = " + std::to_string(field.N) + ")");

  PgpStats stats;
  stats.faces = F;
  StageTimer progress(options.quiet, "param", stats.times);

  const std::vector<int> matching = field_matching(mesh, frames, field, &stats.matching_residual);
  const FaceAxes axes = face_axes(mesh, frames, field, options);
  std::vector<bool> open_vertex;
  const std::vector<int> turns = corner_turns(mesh, matching, open_vertex);
  progress.done("matching");
  const auto scale = curl_scales(mesh, axes, matching, options, stats);
  progress.done("curl correction");

  // Field-predicted coordinate difference along halfedge h inside its face.
  auto predicted = [&](HalfedgeHandle h) {
    const int f = mesh.face_handle(h).idx();
    const Vec3 E = edge_vector(mesh, h);
    return UV{OpenMesh::dot(E, axes.U[f]) * axes.inv_h[f] * scale[f][0],
              OpenMesh::dot(E, axes.V[f]) * axes.inv_h[f] * scale[f][1]};
  };

  // Held coordinates: on border and feature edges the field follows, the face coordinate that is
  // constant along the edge is held at an integer; bit c of held[v] is the vertex-frame
  // component.
  std::vector<unsigned char> held(V, 0);
  for (auto h : mesh.halfedges()) {
    if (mesh.is_boundary(h)) continue;
    const auto e = mesh.edge_handle(h);
    if (!mesh.is_boundary(e) && !(options.feature_edge.size() && options.feature_edge[e.idx()])) continue;
    const UV d = predicted(h);
    const double along = std::max(std::abs(d.u), std::abs(d.v)), across = std::min(std::abs(d.u), std::abs(d.v));
    if (across > options.hold_tolerance * along) continue;  // the field does not follow this edge
    const int c = std::abs(d.u) >= std::abs(d.v) ? 1 : 0;
    held[mesh.to_vertex_handle(h).idx()] |= 1 << (c ^ (turns[h.idx()] & 1));
    held[mesh.from_vertex_handle(h).idx()] |= 1 << (c ^ (turns[mesh.prev_halfedge_handle(h).idx()] & 1));
  }
  for (int v = 0; v < V; ++v) stats.held_vertices += held[v] != 0;

  // Assembly of A = L + lambda C, edge by edge: the two faces of an edge each ask Z_b ~ B Z_a
  // (a = from(h0), b = to(h0)), B = R^-s_b E(Delta) R^s_a.
  // Row v: the diagonal block first, then one block per incident edge.
  PhaseSystem system;
  system.start.assign(V + 1, 0);
  for (auto e : mesh.edges()) {
    const auto h0 = mesh.halfedge_handle(e, 0);
    ++system.start[mesh.from_vertex_handle(h0).idx() + 1];
    ++system.start[mesh.to_vertex_handle(h0).idx() + 1];
  }
  for (int v = 0; v < V; ++v) system.start[v + 1] += system.start[v] + 1;
  system.column.resize(system.start[V]);
  system.block.resize(system.start[V]);
  system.mass.assign(V, 0);
  system.rhs = Eigen::VectorXd::Zero(4 * V);
  // The slots first, in edge order (they fix each row's order), then the blocks, in parallel.
  std::vector<int> fill(system.start.begin(), system.start.end() - 1);
  for (int v = 0; v < V; ++v) ++fill[v];
  const int E = mesh.n_edges();
  std::vector<std::array<int, 2>> slot(E);  // edge e's block in row to(h0) and in row from(h0)
  for (auto e : mesh.edges()) {
    const auto h0 = mesh.halfedge_handle(e, 0);
    const int a = mesh.from_vertex_handle(h0).idx(), b = mesh.to_vertex_handle(h0).idx();
    slot[e.idx()] = {fill[b]++, fill[a]++};
    const double faces = !mesh.is_boundary(h0) + !mesh.is_boundary(mesh.opposite_halfedge_handle(h0));
    system.mass[a] += faces;
    system.mass[b] += faces;
  }
  for_each_chunk(E, [&](int, std::size_t begin, std::size_t end) {
    for (std::size_t e = begin; e < end; ++e) {
      const auto h0 = mesh.halfedge_handle(OpenMesh::EdgeHandle(static_cast<int>(e)), 0);
      Mat4 K = Mat4::Zero();
      for (auto h : {h0, mesh.opposite_halfedge_handle(h0)}) {
        if (mesh.is_boundary(h)) continue;
        const UV d = predicted(h);
        const Mat4 B = turned(-turns[h.idx()], phase_shift(d.u, d.v),
                              turns[mesh.prev_halfedge_handle(h).idx()]);  // Z_to ~ B Z_from
        K += h == h0 ? B : Mat4(B.transpose());
      }
      system.column[slot[e][0]] = mesh.from_vertex_handle(h0).idx(), system.block[slot[e][0]] = -K;
      system.column[slot[e][1]] = mesh.to_vertex_handle(h0).idx(), system.block[slot[e][1]] = -K.transpose();
    }
  });
  for (int v = 0; v < V; ++v) {
    Mat4 D = Mat4::Identity() * system.mass[v];
    for (int k = 0; k < 4; ++k) {
      const double lambda = (held[v] >> (k / 2) & 1) ? options.hold_weight * std::max(system.mass[v], 1.0) : 0;
      D(k, k) += lambda;
      if (k % 2 == 0) system.rhs[4 * v + k] = lambda;  // target z = 1: phase 0, an integer coordinate
    }
    if (system.mass[v] == 0) system.mass[v] = 1;  // isolated vertices: a harmless shift
    system.column[system.start[v]] = v, system.block[system.start[v]] = D;
  }
  progress.done("assembly");

  Eigen::VectorXd x = solve_phases(std::move(system), options, progress);
  // Held coordinates exactly at integers, so that the quads follow borders and features exactly.
  for (int v = 0; v < V; ++v)
    for (int c = 0; c < 2; ++c)
      if (held[v] >> c & 1) x.segment<2>(4 * v + 2 * c) << 1, 0;
  progress.done("phases");

  // Lifting: per face, the corner phases rotated into the face frame, lifted to reals from corner
  // 0 along the field-predicted differences (each corner = its phase + an integer).
  Parameterization param;
  param.edge_length = options.edge_length;
  param.halfedge_uv.assign(mesh.n_halfedges(), UV{});
  param.transition.assign(mesh.n_edges(), Transition{});
  param.singular.assign(F, false);

  std::vector<bool> singular_vertex = open_vertex;
  for (const Singularity& s : singularities(mesh, frames, field)) singular_vertex[s.vertex] = true;

  // In chunks of faces (param/parallel_chunks.h): each writes its faces' corners, flags and
  // counts; the counts and the energy are combined in chunk order.
  struct FaceCounts {
    int field_singular = 0, phase_singular = 0, flipped = 0;
    double energy = 0;
  };
  std::array<FaceCounts, chunk_count> counts{};
  std::vector<char> singular_face(F, 0);
  for_each_chunk(F, [&](int chunk, std::size_t begin, std::size_t end) {
    FaceCounts& count = counts[chunk];
    for (std::size_t f = begin; f < end; ++f) {
      const auto h = face_halfedges(mesh, OpenMesh::FaceHandle(static_cast<int>(f)));
      Vec4 P[3];
      UV phase[3];
      bool touches_singularity = false;
      for (int c = 0; c < 3; ++c) {
        const int v = mesh.to_vertex_handle(h[c]).idx();
        touches_singularity = touches_singularity || singular_vertex[v];
        P[c] = turned(turns[h[c].idx()], x.segment<4>(4 * v));
        phase[c] = UV{std::atan2(P[c][1], P[c][0]) / two_pi, std::atan2(P[c][3], P[c][2]) / two_pi};
      }
      // Corner c is reached from corner c-1 along halfedge h[c].
      const UV d1 = predicted(h[1]), d2 = predicted(h[2]), d0 = predicted(h[0]);
      const UV d01 = d1, d02{d1.u + d2.u, d1.v + d2.v};
      UV lifted[3];
      lifted[0] = phase[0];
      lifted[1] = UV{phase[1].u - std::round(phase[1].u - phase[0].u - d01.u),
                     phase[1].v - std::round(phase[1].v - phase[0].v - d01.v)};
      lifted[2] = UV{phase[2].u - std::round(phase[2].u - phase[0].u - d02.u),
                     phase[2].v - std::round(phase[2].v - phase[0].v - d02.v)};
      for (int c = 0; c < 3; ++c) param.halfedge_uv[h[c].idx()] = lifted[c];
      // Corners 1 and 2 were lifted from corner 0; along the remaining edge 1 -> 2 a dislocation of
      // u or v (the phases winding around a point of the face) leaves a whole period.
      const bool open_phase = std::round(lifted[2].u - lifted[1].u - d2.u) != 0 ||
                              std::round(lifted[2].v - lifted[1].v - d2.v) != 0;
      const double det = (lifted[1].u - lifted[0].u) * (lifted[2].v - lifted[0].v) -
                         (lifted[1].v - lifted[0].v) * (lifted[2].u - lifted[0].u);
      if (touches_singularity) ++count.field_singular;
      else if (open_phase) ++count.phase_singular;
      else if (!(det > 0)) ++count.flipped;
      singular_face[f] = touches_singularity || open_phase || !(det > 0);
      for (int c = 0; c < 3; ++c) {
        const UV d = c == 0 ? d0 : c == 1 ? d1 : d2;
        count.energy += (P[c] - phase_shift(d.u, d.v) * P[(c + 2) % 3]).squaredNorm();
      }
    }
  });
  double energy = 0;
  for (const FaceCounts& count : counts) {
    stats.field_singular_faces += count.field_singular;
    stats.phase_singular_faces += count.phase_singular;
    stats.flipped_faces += count.flipped;
    energy += count.energy;
  }
  for (int f = 0; f < F; ++f) param.singular[f] = singular_face[f];
  stats.energy = F > 0 ? energy / (3.0 * F) : 0;

  // Transitions: the rotation is the field's matching; the translation rounds the shared corners'
  // difference (an integer up to rounding, since each corner is its vertex's phases plus an
  // integer). When the two corners ask for different integers, the two faces lifted the edge
  // differently (a phase residual near half a period): both faces are flagged singular.
  for (auto e : mesh.edges()) {
    if (mesh.is_boundary(e)) continue;
    const auto h0 = mesh.halfedge_handle(e, 0), h1 = mesh.halfedge_handle(e, 1);
    Transition& t = param.transition[e.idx()];
    t.r = matching[e.idx()];
    auto offset = [&](HalfedgeHandle in_f, HalfedgeHandle in_g) {
      const UV xf = turn(param.halfedge_uv[in_f.idx()], t.r), xg = param.halfedge_uv[in_g.idx()];
      return std::array<int, 2>{static_cast<int>(std::lround(xg.u - xf.u)), static_cast<int>(std::lround(xg.v - xf.v))};
    };
    t.t = offset(mesh.prev_halfedge_handle(h0), h1);  // from(h0) in f and in g
    if (t.t != offset(h0, mesh.prev_halfedge_handle(h1)))
      for (auto h : {h0, h1})
        if (!param.singular[mesh.face_handle(h).idx()]) {
          param.singular[mesh.face_handle(h).idx()] = true;
          ++stats.seam_faces;
        }
  }
  for (int f = 0; f < F; ++f) stats.singular_faces += param.singular[f];
  progress.done("lifting");
  if (!options.quiet)
    std::fprintf(stderr, "[param] %d faces: %d singular (%d at field singularities, %d phase, %d flipped, %d seam)\n",
                 F, stats.singular_faces, stats.field_singular_faces, stats.phase_singular_faces, stats.flipped_faces,
                 stats.seam_faces);
  if (stats_out) *stats_out = std::move(stats);
  return param;
}

}  // namespace qr
