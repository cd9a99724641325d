#include "field/smooth_field.h"

#include "field/topology.h"

#include <Eigen/CholmodSupport>
#include <Eigen/Sparse>
#include <chrono>
#include <cmath>
#include <complex>
#include <Eigen/Eigenvalues>
#include <stdexcept>

namespace qr {
namespace {
using Complex = std::complex<double>;
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// The Hermitian matrix is factored as complex (CHOLMOD's complex supernodal LLT of the F x F form):
// about half the time and memory of its real 2F x 2F form, the same minimizer.
using Cholesky = Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<Complex>>;

struct LowestMode {
  Eigen::VectorXcd vector;  // unit M-norm
  double eigenvalue = 0;   // of H y = lambda M y
  int solves = 0;
};

// The lowest mode of H y = lambda M y (M diagonal, given as `mass`) in the span of `start`'s
// Krylov space: Lanczos on H^-1 M in the real M inner product Re <a, M b> (H^-1 M is self-adjoint
// in it, as in the real 2F form of the system), with full reorthogonalization, restarted
// from the best Ritz vector every kSteps solves, until the Ritz pair's residual is below 1e-4 of
// its value (checked after every solve), then two inverse-iteration steps. Plain inverse iteration
// converges at the rate lambda1 / lambda2, which on a remeshed torus (nearly degenerate lowest
// modes) was still far off after 200 solves; Lanczos converges there in 30. The M-norm residual
// says little about tiny faces: their values stay noisy (armadillo at 1e-6 without the final
// steps: 430 singularities instead of 170), and the inverse-iteration steps damp that noise by
// the ratio of the lowest to the high eigenvalues.
LowestMode lowest_mode(const Cholesky& chol, const Eigen::VectorXd& mass, const Eigen::VectorXcd& start) {
  constexpr int kSteps = 16, kCycles = 30, kPolish = 2;
  constexpr double kTolerance = 1e-4;
  auto inner = [&](const Eigen::VectorXcd& a, const Eigen::VectorXcd& b) { return a.dot(mass.cwiseProduct(b)).real(); };
  LowestMode out;
  auto inverse_step = [&](const Eigen::VectorXcd& q) {
    ++out.solves;
    return Eigen::VectorXcd(chol.solve(Eigen::VectorXcd(mass.cwiseProduct(q))));
  };
  out.vector = start / std::sqrt(inner(start, start));
  bool converged = false;
  for (int cycle = 0; cycle < kCycles && !converged; ++cycle) {
    std::vector<Eigen::VectorXcd> basis{out.vector};
    Eigen::MatrixXd T = Eigen::MatrixXd::Zero(kSteps, kSteps);
    for (int j = 0; j < kSteps; ++j) {
      Eigen::VectorXcd w = inverse_step(basis[j]);
      T(j, j) = inner(w, basis[j]);
      for (int pass = 0; pass < 2; ++pass)
        for (const Eigen::VectorXcd& q : basis) w -= inner(w, q) * q;
      const double beta = std::sqrt(inner(w, w));
      const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> ritz(T.topLeftCorner(j + 1, j + 1));
      const double theta = ritz.eigenvalues()[j];  // largest of H^-1 M: the lowest lambda
      const Eigen::VectorXd s = ritz.eigenvectors().col(j);
      converged = beta * std::abs(s[j]) <= kTolerance * theta || beta <= 1e-14 * theta;  // or an invariant subspace
      if (converged || j + 1 == kSteps) {
        Eigen::VectorXcd y = Eigen::VectorXcd::Zero(start.size());
        for (int i = 0; i <= j; ++i) y += s[i] * basis[i];
        out.vector = y / std::sqrt(inner(y, y));
        out.eigenvalue = 1 / theta;
        break;
      }
      T(j, j + 1) = T(j + 1, j) = beta;
      basis.push_back(w / beta);
    }
  }
  for (int k = 0; k < kPolish; ++k) {
    const Eigen::VectorXcd w = inverse_step(out.vector);
    out.vector = w / std::sqrt(inner(w, w));
  }
  return out;
}
}  // namespace

SmoothField smooth_field(const TriMesh& mesh, const Frames& fr, const SmoothFieldInput& in) {
  const int nf = static_cast<int>(mesh.n_faces()), N = in.N;
  const Topology topo = compute_topology(mesh);
  double total_area = 0;
  for (double a : fr.area) total_area += a;

  // Fixed faces and their values.
  std::vector<Complex> fixed(nf, 0.0);
  std::vector<int> var(nf, 0);
  for (const auto& d : in.hard) {
    const Vec3 t = d.direction - OpenMesh::dot(d.direction, fr.normal[d.face]) * fr.normal[d.face];
    fixed[d.face] = std::polar(1.0, N * angle_in_face(fr, d.face, t));
    var[d.face] = -1;
  }
  std::vector<double> align(nf, 0.0);
  if (!in.align_weight.empty())
    for (int f = 0; f < nf; ++f)
      if (var[f] == 0 && in.align_weight[f] > 0) align[f] = in.lambda / total_area * fr.area[f] * in.align_weight[f];
  int n = 0;
  for (int f = 0; f < nf; ++f) var[f] = var[f] == 0 ? n++ : -1;

  const std::vector<double> w = edge_weights(mesh, in.weights);
  std::vector<Eigen::Triplet<Complex>> t;
  t.reserve(static_cast<size_t>(mesh.n_edges()) * 2 + n);
  Eigen::VectorXcd b = Eigen::VectorXcd::Zero(n);
  std::vector<double> diag(n, 0.0);
  for (auto e : mesh.edges()) {
    if (mesh.is_boundary(e)) continue;
    const auto h = mesh.halfedge_handle(e, 0);
    const int f = mesh.face_handle(h).idx(), g = mesh.face_handle(mesh.opposite_halfedge_handle(h)).idx();
    const int vf = var[f], vg = var[g];
    const double we = w[e.idx()];
    const Complex r = std::polar(1.0, -N * fr.kappa0[e.idx()]);
    // w |u_g - r u_f|^2: H_gg += w, H_ff += w, H_gf -= w r, H_fg -= w conj(r).
    if (vf >= 0) diag[vf] += we;
    if (vg >= 0) diag[vg] += we;
    if (vf >= 0 && vg >= 0) {
      t.emplace_back(vg, vf, -we * r);
      t.emplace_back(vf, vg, -we * std::conj(r));
    } else if (vg >= 0) {
      b[vg] += we * r * fixed[f];
    } else if (vf >= 0) {
      b[vf] += we * std::conj(r) * fixed[g];
    }
  }
  // A tiny shift keeps the matrix definite on a flat torus (whose parallel field has zero energy);
  // the Lanczos iteration converges to the same smallest eigenvector.
  double mean_diag = 0;
  for (double d : diag) mean_diag += d;
  mean_diag = n > 0 ? mean_diag / n : 1;
  std::vector<double> mass(nf, 0.0);  // M: area / mean area
  for (int f = 0; f < nf; ++f) {
    if (var[f] < 0) continue;
    mass[f] = fr.area[f] / total_area * nf;
    diag[var[f]] += align[f] + 1e-9 * mean_diag * mass[f];
    if (align[f] > 0) b[var[f]] += align[f] * std::polar(1.0, N * in.align_angle[f]);
  }
  for (int i = 0; i < n; ++i) t.emplace_back(i, i, diag[i]);
  Eigen::VectorXd mass_diagonal(n);
  for (int f = 0; f < nf; ++f)
    if (var[f] >= 0) mass_diagonal[var[f]] = mass[f];

  SmoothField out;
  std::vector<Complex> u = fixed;
  if (n > 0) {
    auto t0 = Clock::now();
    Cholesky chol;
    {
      // H and its triplets are not needed past the factorization: freed before the Lanczos vectors
      // are allocated (about 20 MB at 120k faces, by their sizes).
      Eigen::SparseMatrix<Complex> H(n, n);
      H.setFromTriplets(t.begin(), t.end());
      std::vector<Eigen::Triplet<Complex>>().swap(t);
      chol.compute(H);
    }
    if (chol.info() != Eigen::Success) throw std::runtime_error("smooth field: the system is not positive definite");
    out.seconds_factorize = seconds_since(t0);
    t0 = Clock::now();
    Eigen::VectorXcd x = chol.solve(b);
    // Where the alignment binds, |x| ~ 1 (it follows |q| = 1). Where it is weak or absent, x is
    // small and merely the smoothing of the targets, noise included; there the smoothest field
    // takes over: the smallest eigenvector y of the same matrix (Lanczos on the same
    // factorization), phase-matched to x, is added per component with weight 1 - rms|x|.
    const int nc = static_cast<int>(topo.components.size());
    std::vector<double> x_norm2(nc, 0.0), comp_mass(nc, 0.0), gamma(nc, 0.0);
    for (int f = 0; f < nf; ++f)
      if (var[f] >= 0) {
        const int c = topo.face_component[f];
        x_norm2[c] += mass[f] * std::norm(x[var[f]]);
        comp_mass[c] += mass[f];
      }
    bool any_eigen = false;
    for (int c = 0; c < nc; ++c) {
      gamma[c] = comp_mass[c] > 0 ? std::max(0.0, 1 - std::sqrt(x_norm2[c] / comp_mass[c])) : 0.0;
      if (gamma[c] < 0.05) gamma[c] = 0;
      any_eigen = any_eigen || gamma[c] > 0;
    }
    if (any_eigen) {
      out.eigenvector = true;
      auto in_eigen = [&](int f) { return var[f] >= 0 && gamma[topo.face_component[f]] > 0; };
      // The matrix is block diagonal by component: the lowest mode of each component is found on
      // vectors supported on it. The start is the linear solution (it already leans towards the
      // smooth modes the alignment favours), or a constant where that is zero.
      Eigen::VectorXcd y = Eigen::VectorXcd::Zero(n);
      for (int c = 0; c < nc; ++c) {
        if (gamma[c] <= 0) continue;
        Eigen::VectorXcd start = Eigen::VectorXcd::Zero(n);
        for (int f = 0; f < nf; ++f)
          if (var[f] >= 0 && topo.face_component[f] == c) start[var[f]] = x[var[f]];
        if (x_norm2[c] <= 0)
          for (int f = 0; f < nf; ++f)
            if (var[f] >= 0 && topo.face_component[f] == c) start[var[f]] = 1;
        const LowestMode mode = lowest_mode(chol, mass_diagonal, start);
        out.eigen_iterations += mode.solves;
        out.eigenvalue = std::max(out.eigenvalue, mode.eigenvalue);
        // Unit mean |y|^2 on the component (the alignment's targets have |q| = 1).
        y += std::sqrt(comp_mass[c]) * mode.vector;
      }
      // Phase per component: the rotation of y closest to x, <y, x> / |<y, x>|.
      std::vector<Complex> overlap(nc, 0.0);
      for (int f = 0; f < nf; ++f)
        if (in_eigen(f)) {
          overlap[topo.face_component[f]] += mass[f] * std::conj(y[var[f]]) * x[var[f]];
        }
      for (int f = 0; f < nf; ++f)
        if (in_eigen(f)) {
          const int c = topo.face_component[f];
          const Complex phase = std::abs(overlap[c]) > 0 ? overlap[c] / std::abs(overlap[c]) : Complex(1.0);
          x[var[f]] += gamma[c] * phase * y[var[f]];
        }
    }
    for (int f = 0; f < nf; ++f)
      if (var[f] >= 0) u[f] = x[var[f]];
    out.seconds_solve = seconds_since(t0);
  }
  out.theta.resize(nf);
  out.magnitude.resize(nf);
  for (int f = 0; f < nf; ++f) {
    out.theta[f] = std::arg(u[f]) / N;
    out.magnitude[f] = std::abs(u[f]);
  }
  return out;
}

}  // namespace qr
