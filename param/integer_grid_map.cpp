#include "param/integer_grid_map.h"

#include "param/pgp.h"
#include "param/stage_timer.h"

#include <Eigen/CholmodSupport>
#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <map>
#include <numeric>
#include <set>
#include <stdexcept>
#include <string>
#include <sys/mman.h>
#include <unistd.h>

namespace qr {
namespace {

using OpenMesh::HalfedgeHandle;
using SpMat = Eigen::SparseMatrix<double>;
using Triplets = std::vector<Eigen::Triplet<double>>;

int mod4(int k) { return ((k % 4) + 4) % 4; }

// One CHOLMOD supernodal factorization serves both the solves with the continuous block A and the
// Schur complement onto the lattice coordinates: factoring the whole system [[A, G], [G^T, C]] in
// A's own (AMD) ordering with the lattice coordinates appended last gives L = [[L11, 0], [L21, L22]]
// with L11 L11^T = P A P^T and L21 L21^T = G^T A^-1 G, so S = C - G^T A^-1 G = L22 L22^T, read from
// the factor's last m columns. The supernodal factorization forms L21 L21^T with dense kernels on
// the supernodes (the earlier way, Y = L11^-1 P G by blocks of solves and the sparse product Y^T Y,
// took 161 s of the map's 195 on tower_holes at 5000 quads, this 6 s). A x = b is solved with L11
// alone: L w = P [b; 0], the lattice part of w set to 0, L^T v = w leaves v = [P x; 0]. Until
// session 7 A was factored on its own as well, for the solves: twice the time and, at 1M faces,
// two factors (and a simplicial copy of the second) alive at once.
class LatticeFactor {
 public:
  LatticeFactor() { cholmod_start(&common_); }
  ~LatticeFactor() {
    cholmod_free_factor(&factor_, &common_);
    cholmod_finish(&common_);
  }
  LatticeFactor(const LatticeFactor&) = delete;
  LatticeFactor& operator=(const LatticeFactor&) = delete;

  // Factors [[A, G], [G^T, C]] (A n x n and C m x m symmetric, their lower triangles are read; G
  // n x m), with the factor's entries and flops (CHOLMOD's lnz and fl). A second call with the same
  // sparsity (stiffened weights) keeps the ordering and the symbolic factor and only refactors.
  // Throws std::runtime_error when it is not positive definite.
  void factor(const SpMat& A, const SpMat& G, const SpMat& C, double& entries, double& flops) {
    const bool again = factor_ != nullptr;
    n_ = static_cast<int>(A.rows());
    const int m = static_cast<int>(C.rows());
    std::vector<int> order(n_ + m);
    if (!again) {
      // A's fill-reducing ordering (AMD, postordered: what a factorization of A alone would use).
      cholmod_sparse view = Eigen::viewAsCholmod(A);
      view.stype = -1;  // CHOLMOD reads the lower triangle
      common_.supernodal = CHOLMOD_SIMPLICIAL;  // only the permutation is read: no supernodal analysis
      common_.nmethods = 1;
      common_.method[0].ordering = CHOLMOD_AMD;
      cholmod_factor* symbolic = cholmod_analyze(&view, &common_);
      if (!symbolic) throw std::runtime_error("integer grid map: the ordering failed");
      const int* perm = static_cast<const int*>(symbolic->Perm);
      std::copy(perm, perm + n_, order.begin());
      std::iota(order.begin() + n_, order.end(), n_);
      cholmod_free_factor(&symbolic, &common_);
    }
    // The whole system's lower triangle, written column by column with rows increasing (no
    // triplets and their sort: 0.44 s at 1.07M faces): column k < n holds A's rows >= k, then
    // n + j for G's entries (k, j); column n + j holds C's rows >= j.
    SpMat whole(n_ + m, n_ + m);
    {
      const SpMat Gt = G.transpose();  // G's row k as column k, rows increasing (freed before the factorization)
      Eigen::Index lower = 0;  // reserved exactly: the matrix stays alive through the factorization
      for (int k = 0; k < n_; ++k)
        for (SpMat::InnerIterator it(A, k); it; ++it) lower += it.row() >= k;
      for (int j = 0; j < m; ++j)
        for (SpMat::InnerIterator it(C, j); it; ++it) lower += it.row() >= j;
      whole.reserve(lower + G.nonZeros());
      for (int k = 0; k < n_; ++k) {
        whole.startVec(k);
        for (SpMat::InnerIterator it(A, k); it; ++it)
          if (it.row() >= k) whole.insertBack(it.row(), k) = it.value();
        for (SpMat::InnerIterator it(Gt, k); it; ++it) whole.insertBack(n_ + it.row(), k) = it.value();
      }
      std::vector<std::pair<int, double>> column;
      for (int j = 0; j < m; ++j) {
        whole.startVec(n_ + j);
        column.clear();
        for (SpMat::InnerIterator it(C, j); it; ++it)
          if (it.row() >= j) column.emplace_back(static_cast<int>(it.row()), it.value());
        std::sort(column.begin(), column.end());  // a product's rows need not be in order
        for (const auto& [row, value] : column) whole.insertBack(n_ + row, n_ + j) = value;
      }
      whole.finalize();
    }
    cholmod_sparse view = Eigen::viewAsCholmod(whole);
    view.stype = -1;
    if (!again) {
      common_.method[0].ordering = CHOLMOD_GIVEN, common_.postorder = false;  // keep the lattice block last
      common_.supernodal = CHOLMOD_SUPERNODAL;
      factor_ = cholmod_analyze_p(&view, order.data(), nullptr, 0, &common_);
      if (!factor_) throw std::runtime_error("integer grid map: the symbolic analysis failed");
      allocate_prefaulted();
    }
    if (!cholmod_factorize(&view, factor_, &common_) || factor_->minor != factor_->n)
      throw std::runtime_error("integer grid map: the system is not positive definite");
    SpMat().swap(whole);  // the factor holds all it needs: not alive beside the Schur complement's matrices
    entries = common_.lnz, flops = common_.fl;
    const int* last = static_cast<const int*>(factor_->Perm) + n_;
    if (!again && !std::equal(last, last + m, order.begin() + n_)) throw std::logic_error("integer grid map: lattice block moved");
  }

  // S = C - G^T A^-1 G of the factored system.
  Eigen::MatrixXd schur() const {
    const int m = static_cast<int>(factor_->n) - n_;
    // L22 from the supernodes holding columns n.. (each column-major, its rows from the diagonal down).
    Eigen::MatrixXd L22 = Eigen::MatrixXd::Zero(m, m);
    const int* super = static_cast<const int*>(factor_->super);
    const int* pi = static_cast<const int*>(factor_->pi);
    const int* px = static_cast<const int*>(factor_->px);
    const int* rows = static_cast<const int*>(factor_->s);
    const double* x = static_cast<const double*>(factor_->x);
    for (std::size_t s = 0; s < factor_->nsuper; ++s) {
      const int k1 = super[s], k2 = super[s + 1], nsrow = pi[s + 1] - pi[s];
      for (int k = std::max(k1, n_); k < k2; ++k)
        for (int r = k - k1; r < nsrow; ++r) L22(rows[pi[s] + r] - n_, k - n_) = x[px[s] + (k - k1) * nsrow + r];
    }
    Eigen::MatrixXd S = Eigen::MatrixXd::Zero(m, m);
    S.selfadjointView<Eigen::Lower>().rankUpdate(L22);
    // The upper triangle mirrored in place, L22 gone first: one m x m matrix alive at the return,
    // where a full copy of the self-adjoint view made three (tower_holes at 5000 quads: m = 1384,
    // 15 MB each).
    L22.resize(0, 0);
    S.triangularView<Eigen::StrictlyUpper>() = S.transpose();
    return S;
  }

  // Allocates the symbolic factor's numeric values (the factorization then fills them in place)
  // and has the kernel map their pages at once (MADV_POPULATE_WRITE, Linux 5.14; elsewhere a no-op
  // hint): touched first by the factorization, the 1 GB of values at 1.07M faces took a page fault
  // per 4 KiB, 1.0 of its 8.0 s (7.0 s prefaulted, of which 0.15 s the prefault).
  void allocate_prefaulted() {
    if (!cholmod_change_factor(CHOLMOD_REAL, true, true, true, true, factor_, &common_))
      throw std::runtime_error("integer grid map: out of memory for the factor");
    const std::uintptr_t page = static_cast<std::uintptr_t>(sysconf(_SC_PAGESIZE));
    const std::uintptr_t begin = reinterpret_cast<std::uintptr_t>(factor_->x);
    const std::uintptr_t first = (begin + page - 1) / page * page, end = (begin + factor_->xsize * sizeof(double)) / page * page;
    if (end > first) madvise(reinterpret_cast<void*>(first), end - first, MADV_POPULATE_WRITE);
  }

  // A^-1 b for the factored A.
  Eigen::VectorXd solve(const Eigen::VectorXd& b) const {
    const int size = static_cast<int>(factor_->n);
    const auto check = [](const cholmod_dense* d) {
      if (!d) throw std::runtime_error("integer grid map: out of memory in a solve");
    };
    cholmod_dense* w = cholmod_zeros(size, 1, CHOLMOD_REAL, &common_);
    check(w);
    const int* perm = static_cast<const int*>(factor_->Perm);
    double* wx = static_cast<double*>(w->x);
    for (int k = 0; k < n_; ++k) wx[k] = b[perm[k]];
    cholmod_dense* forward = cholmod_solve(CHOLMOD_L, factor_, w, &common_);
    cholmod_free_dense(&w, &common_);
    check(forward);
    double* fx = static_cast<double*>(forward->x);
    std::fill(fx + n_, fx + size, 0.0);
    cholmod_dense* back = cholmod_solve(CHOLMOD_Lt, factor_, forward, &common_);
    cholmod_free_dense(&forward, &common_);
    check(back);
    const double* bx = static_cast<const double*>(back->x);
    Eigen::VectorXd out(n_);
    for (int k = 0; k < n_; ++k) out[perm[k]] = bx[k];
    cholmod_free_dense(&back, &common_);
    return out;
  }

 private:
  mutable cholmod_common common_;  // the solves' workspace
  cholmod_factor* factor_ = nullptr;
  int n_ = 0;
};

// Coordinate c of R^k x as (component of x, sign), R (u, v) = (-v, u).
std::pair<int, int> turned_component(int k, int c) {
  switch (mod4(k)) {
    case 0: return {c, 1};
    case 1: return c == 0 ? std::pair{1, -1} : std::pair{0, 1};
    case 2: return {c, -1};
    default: return c == 0 ? std::pair{1, 1} : std::pair{0, -1};
  }
}

UV turn(UV x, int r) {
  for (int k = 0; k < mod4(r); ++k) x = UV{-x.v, x.u};
  return x;
}

// A sparse integer row: variable -> coefficient (ordered, so every loop over it is deterministic).
using IntRow = std::map<int, long long>;

void add_to(IntRow& row, int variable, long long coefficient) {
  if (coefficient == 0) return;
  const auto it = row.emplace(variable, 0).first;
  if ((it->second += coefficient) == 0) row.erase(it);
}

// The coordinates of a wedge as an affine map of its vertex's unknowns:
// x_wedge = R^rot x_vertex + T, T[c] = sum over translation components k of T[c][k] t_k
// (t_k: component k % 2 of cut edge k / 2's translation).
struct WedgeMap {
  int rot = 0;
  std::array<IntRow, 2> T;
};

// R^k applied to a wedge map.
WedgeMap turned(const WedgeMap& w, int k) {
  WedgeMap out = w;
  out.rot = mod4(w.rot + k);
  for (int s = 0; s < mod4(k); ++s) {
    IntRow minus;
    for (const auto& [var, a] : out.T[1]) minus[var] = -a;
    out.T[1] = std::move(out.T[0]);
    out.T[0] = std::move(minus);
  }
  return out;
}

// Crossing cut edge number `cut` (combed transition y_g = R^r y_f + t) forwards (f -> g) or back.
WedgeMap crossed(const WedgeMap& w, int cut, int r, bool forward) {
  if (forward) {
    WedgeMap out = turned(w, r);
    add_to(out.T[0], 2 * cut, 1);
    add_to(out.T[1], 2 * cut + 1, 1);
    return out;
  }
  WedgeMap shifted = w;  // y_f = R^-r (y_g - t)
  add_to(shifted.T[0], 2 * cut, -1);
  add_to(shifted.T[1], 2 * cut + 1, -1);
  return turned(shifted, -r);
}

// A lattice basis of {z in Z^n : K z = 0} by unimodular column operations (integer Gaussian
// elimination with Euclid's algorithm on each row: the column of smallest coefficient reduces the
// others until one column is left, which the row then forces to zero). Columns are sparse; a
// variable -> columns index finds the columns a row touches. Pivot ties go to the highest column,
// so that the variables numbered first (singular and held coordinates) stay lattice coordinates.
std::vector<IntRow> integer_kernel(int n, const std::vector<IntRow>& rows) {
  std::vector<IntRow> column(n);
  std::vector<std::set<int>> holding(n);
  std::vector<bool> live(n, true);
  for (int k = 0; k < n; ++k) column[k][k] = 1, holding[k].insert(k);
  auto subtract = [&](int target, int source, long long q) {  // column[target] -= q column[source]
    for (const auto& [var, a] : IntRow(column[source])) {
      const bool had = column[target].count(var) > 0;
      add_to(column[target], var, -q * a);
      const bool has = column[target].count(var) > 0;
      if (had && !has) holding[var].erase(target);
      if (!had && has) holding[var].insert(target);
      if (has && std::llabs(column[target][var]) > (1LL << 40))
        throw std::runtime_error("integer grid map: lattice basis coefficients overflow");
    }
  };
  for (const IntRow& row : rows) {
    IntRow coefficient;  // column -> K_row . column
    for (const auto& [var, a] : row)
      for (int col : holding[var]) add_to(coefficient, col, a * column[col].at(var));
    while (coefficient.size() > 1) {
      int pivot = -1;
      for (const auto& [col, c] : coefficient)
        if (pivot < 0 || std::llabs(c) <= std::llabs(coefficient[pivot])) pivot = col;
      const long long cp = coefficient[pivot];
      IntRow next{{pivot, cp}};
      for (const auto& [col, c] : coefficient) {
        if (col == pivot) continue;
        const long long q = c / cp;
        if (q != 0) subtract(col, pivot, q);
        if (c - q * cp != 0) next[col] = c - q * cp;
      }
      coefficient = std::move(next);
    }
    if (coefficient.empty()) continue;  // the row was already implied
    const int dead = coefficient.begin()->first;
    for (const auto& [var, a] : column[dead]) holding[var].erase(dead);
    column[dead].clear();
    live[dead] = false;
  }
  std::vector<IntRow> basis;
  for (int k = 0; k < n; ++k)
    if (live[k]) basis.push_back(std::move(column[k]));
  return basis;
}

// Greedy rounding of min 1/2 y^T S y - b^T y over integers (MIQ §4.3 on the dense Schur
// complement): the free variable closest to an integer is fixed there (ties: the lowest number),
// and the others move to the minimizer given it, y_i += Q_ij / Q_jj (round(y_j) - y_j) with
// Q = S^-1, which is then updated by Q -= Q_j Q_j^T / Q_jj (the inverse of S restricted to the
// variables still free). The free variables are kept in the leading block of Q (a fixed one is
// swapped to the end of it), so each update costs (free count)^2: m^3 / 3 in all instead of m^3.
// Q is S^-1 (a copy: the rounding consumes it).
std::vector<long long> greedy_rounding(Eigen::MatrixXd Q, const Eigen::VectorXd& b, double& max_change) {
  const int m = static_cast<int>(Q.rows());
  Eigen::VectorXd y = Q * b;
  std::vector<int> variable(m);  // position in Q and y -> variable number
  std::iota(variable.begin(), variable.end(), 0);
  std::vector<long long> result(m, 0);
  max_change = 0;
  for (int free = m; free > 0; --free) {
    int j = -1;
    double best = 2;
    for (int i = 0; i < free; ++i) {
      const double d = std::abs(y[i] - std::round(y[i]));
      if (d < best || (d == best && variable[i] < variable[j])) best = d, j = i;
    }
    const double target = std::round(y[j]), delta = target - y[j];
    max_change = std::max(max_change, std::abs(delta));
    result[variable[j]] = static_cast<long long>(target);
    const int last = free - 1;  // j leaves the free block
    Q.row(j).head(free).swap(Q.row(last).head(free));
    Q.col(j).head(free).swap(Q.col(last).head(free));
    std::swap(y[j], y[last]);
    std::swap(variable[j], variable[last]);
    const double qjj = Q(last, last);
    if (!(qjj > 1e-300)) continue;
    const Eigen::VectorXd q = Q.col(last).head(last);
    y.head(last) += q * (delta / qjj);
    for (int c = 0; c < last; ++c) Q.col(c).head(last) -= q * (q[c] / qjj);
  }
  return result;
}

// Calls visit(f, h, grad, area) for every face f: its halfedges h[i] (corner i = to_vertex(h[i])),
// the gradients of its linear basis functions, grad B_i = n x e_i / (2 A_f) (e_i the edge opposite
// corner i), and its area times its stiffening weight (empty = 1); the energy's matrix and its
// right-hand side are sums over these.
//
// A sliver's gradients grow as 1 / its height, its matrix entries A_f grad_i . grad_j as |e_i|^2 /
// (4 A_f): a cap the coarsening left (tower_holes at 2000 quads, entries of 7e16 beside ones of
// about 1) made CHOLMOD find the whole system not positive definite. So a face's weight is capped
// where its largest entry would exceed kMaxFaceEntry (a face 2e5 times longer than high; none of a
// fine or remeshed input is that thin, and such a face holds no quad's shape anyway).
constexpr double kMaxFaceEntry = 1e5;
template <class Visit>
void for_each_face_gradients(const TriMesh& mesh, const Frames& frames, const std::vector<double>& weight, Visit visit) {
  for (auto fh : mesh.faces()) {
    const int f = fh.idx();
    const auto h = face_halfedges(mesh, fh);
    Vec3 grad[3];
    double largest = 0;
    for (int i = 0; i < 3; ++i) {
      grad[i] = OpenMesh::cross(frames.normal[f], edge_vector(mesh, h[(i + 2) % 3])) / (2 * frames.area[f]);
      largest = std::max(largest, frames.area[f] * OpenMesh::dot(grad[i], grad[i]));
    }
    const double cap = largest > kMaxFaceEntry ? kMaxFaceEntry / largest : 1.0;
    visit(f, h.data(), grad, frames.area[f] * cap * (weight.empty() ? 1.0 : weight[f]));
  }
}

// The halfedge out of v whose face the counterclockwise walk starts in: after the border on
// border vertices, else the first one with a face (invalid for isolated vertices).
HalfedgeHandle walk_start(const TriMesh& mesh, OpenMesh::VertexHandle v) {
  HalfedgeHandle start;
  for (auto h : mesh.voh_range(v)) {
    if (mesh.is_boundary(h)) continue;
    if (!start.is_valid()) start = h;
    if (mesh.is_boundary(mesh.opposite_halfedge_handle(h))) return h;
  }
  return start;
}

// Calls visit(p) for each halfedge p of a face pointing into v, counterclockwise from walk_start;
// the walk then crosses edge(p) from face(p) to face(opposite(p)). Returns true when it closed
// (interior vertex): the last call crossed back into the first face.
template <class Visit>
bool walk_corners(const TriMesh& mesh, OpenMesh::VertexHandle v, Visit visit) {
  const HalfedgeHandle start = walk_start(mesh, v);
  if (!start.is_valid()) return false;
  for (HalfedgeHandle h = start;;) {
    const auto p = mesh.prev_halfedge_handle(h);
    const auto next = mesh.opposite_halfedge_handle(p);
    const bool closes = next == start;
    visit(p, mesh.is_boundary(next), closes);
    if (mesh.is_boundary(next)) return false;
    if (closes) return true;
    h = next;
  }
}

// The options the solve reads (spacing and face scale).
void check_solve_options(const TriMesh& mesh, const IgmOptions& options) {
  if (!(options.edge_length > 0) || !std::isfinite(options.edge_length))
    throw InputError("param: the edge length must be positive and finite");
  if (!options.face_scale.empty() && options.face_scale.size() != mesh.n_faces())
    throw InputError("param: face_scale has " + std::to_string(options.face_scale.size()) + " values for " +
                     std::to_string(mesh.n_faces()) + " faces");
  for (double s : options.face_scale)
    if (!(s > 0) || !std::isfinite(s)) throw InputError("param: face_scale values must be positive and finite");
}

// The options and field the prepare reads.
void check_prepare_options(const TriMesh& mesh, const DirectionField& field, const IgmOptions& options) {
  for (const auto& [name, flags] : {std::pair{"feature_edge", &options.feature_edge}, {"released_edge", &options.released_edge}})
    if (!flags->empty() && flags->size() != mesh.n_edges())
      throw InputError(std::string("param: ") + name + " has " + std::to_string(flags->size()) + " values for " +
                       std::to_string(mesh.n_edges()) + " edges");
  if (field.N != 4) throw InputError("param: the field must be a 4-field (N = " + std::to_string(field.N) + ")");
}

// Per face the field's combed axes (U, V) / (h s_f): the target gradients of u and v.
std::vector<std::array<Vec3, 2>> combed_targets(const TriMesh& mesh, const Frames& frames, const DirectionField& field,
                                                const std::vector<int>& comb, double edge_length,
                                                const std::vector<double>& face_scale) {
  const int F = mesh.n_faces();
  std::vector<std::array<Vec3, 2>> target(F);
  for (int f = 0; f < F; ++f) {
    const double inv_h = 1.0 / (edge_length * (face_scale.empty() ? 1.0 : face_scale[f]));
    Vec3 U = direction_in_face(frames, f, field.theta[f]) * inv_h;
    Vec3 W = OpenMesh::cross(frames.normal[f], U);
    for (int k = 0; k < comb[f]; ++k) std::tie(U, W) = std::pair{-W, U};
    target[f] = {U, W};
  }
  return target;
}

// Coordinate c of a corner (combed chart) as (unknown, coefficient) terms: sign * slot +
// sum_k T[c][k] t_k, unknowns numbered continuous first, then z (offset by the continuous count).
struct Term {
  int unknown;
  double coefficient;
};

}  // namespace

// Everything of the map that does not depend on the spacing (see prepare_integer_grid_map).
struct IntegerGridMapSystem::Data {
  const TriMesh* mesh = nullptr;
  const Frames* frames = nullptr;
  const DirectionField* field = nullptr;
  IgmStats stats;                      // the counts (no times)
  std::vector<int> matching, comb;     // per edge; per face the combing rotation
  std::vector<bool> singular, cut;     // per vertex; per edge (pruned cut graph)
  std::vector<int> cut_index;          // per edge: its number among the cut edges, or -1
  std::vector<WedgeMap> wedges;
  std::vector<int> corner_wedge;       // per halfedge
  std::vector<int> slot_integer, slot_continuous;  // per vertex coordinate: its z or continuous number, or -1
  std::vector<std::pair<HalfedgeHandle, int>> held_edges;  // (halfedge with a face, combed coordinate)
  int continuous = 0, nz = 0, translation0 = 0, m = 0;
  std::vector<IntRow> basis;           // z = B y, y the lattice coordinates
  std::vector<double> face_weight;     // per face the stiffening weight of its energy term (empty = 1)
  SpMat Hcc, Hcz, Hzz, B, G;           // G = Hcz B
  LatticeFactor factor;                // of [[Hcc, G], [G^T, B^T Hzz B]]
  Eigen::LDLT<Eigen::MatrixXd> schur;  // of S
  Eigen::MatrixXd schur_inverse;       // S^-1, where the greedy rounding starts

  Eigen::VectorXd solve(const Eigen::VectorXd& b) const { return continuous > 0 ? factor.solve(b) : Eigen::VectorXd(0); }

  // Whether face f has a singular vertex (its star's charts do not compose to the identity).
  bool touches_singular(OpenMesh::FaceHandle f) const {
    for (auto v : mesh->fv_range(f))
      if (singular[v.idx()]) return true;
    return false;
  }

  void corner_terms(HalfedgeHandle p, int c, std::vector<Term>& terms) const {
    terms.clear();
    const WedgeMap& w = wedges[corner_wedge[p.idx()]];
    const auto [component, sign] = turned_component(w.rot, c);
    const int s = 2 * mesh->to_vertex_handle(p).idx() + component;
    terms.push_back({slot_integer[s] >= 0 ? continuous + slot_integer[s] : slot_continuous[s], double(sign)});
    for (const auto& [k, a] : w.T[c]) terms.push_back({continuous + translation0 + k, double(a)});
  }

  // Corner (u, v) in the combed chart for continuous values xc and integer values zc (the integer
  // part summed first: exact when zc holds integers).
  UV corner_uv(HalfedgeHandle p, const Eigen::VectorXd& xc, const Eigen::VectorXd& zc) const {
    const WedgeMap& w = wedges[corner_wedge[p.idx()]];
    double value[2];
    for (int c = 0; c < 2; ++c) {
      const auto [component, sign] = turned_component(w.rot, c);
      const int s = 2 * mesh->to_vertex_handle(p).idx() + component;
      double shift = 0;
      for (const auto& [k, a] : w.T[c]) shift += double(a) * zc[translation0 + k];
      value[c] = sign * (slot_integer[s] >= 0 ? zc[slot_integer[s]] : xc[slot_continuous[s]]) + shift;
    }
    return UV{value[0], value[1]};
  }
};

namespace {

// The energy's right-hand side for per-face targets (combed charts), summed in the order of the
// energy's terms.
struct RightHandSide {
  Eigen::VectorXd bc, bz;  // continuous and integer parts
};

RightHandSide right_hand_side(const IntegerGridMapSystem::Data& sys, const std::vector<std::array<Vec3, 2>>& target) {
  RightHandSide r{Eigen::VectorXd::Zero(sys.continuous), Eigen::VectorXd::Zero(sys.nz)};
  std::vector<Term> terms;
  for_each_face_gradients(*sys.mesh, *sys.frames, sys.face_weight, [&](int f, const HalfedgeHandle* h, const Vec3* grad, double area) {
    for (int c = 0; c < 2; ++c) {
      for (int i = 0; i < 3; ++i) {
        const double rhs = area * OpenMesh::dot(grad[i], target[f][c]);
        sys.corner_terms(h[i], c, terms);
        for (const Term& a : terms) {
          if (a.unknown < sys.continuous) r.bc[a.unknown] += rhs * a.coefficient;
          else r.bz[a.unknown - sys.continuous] += rhs * a.coefficient;
        }
      }
    }
  });
  return r;
}

// The relaxed map (all integers real): z = B S^-1 rhs, rhs = B^T bz - G^T Hcc^-1 bc (the rounding's
// right-hand side), and x = Hcc^-1 (bc - Hcz z).
struct RelaxedMap {
  Eigen::VectorXd rhs, x, z;
};

RelaxedMap relaxed_map(const IntegerGridMapSystem::Data& sys, const RightHandSide& b) {
  RelaxedMap r;
  r.rhs = sys.B.transpose() * b.bz - sys.G.transpose() * sys.solve(b.bc);
  r.z = sys.B * Eigen::VectorXd(sys.schur.solve(r.rhs));
  r.x = sys.solve(b.bc - sys.Hcz * r.z);
  return r;
}

// Per face of the map (xc, zc) in the combed charts: the (u, v) triangle's doubled signed area,
// and the squared deviation of its gradients from the target's relative to the target's,
// (|grad u - t_u|^2 + |grad v - t_v|^2) / (|t_u|^2 + |t_v|^2): 0 where the map follows the field at
// the target size, about 4 on a face turned over. And the energy (MIQ eq. 3) relative to the
// target's, sum_f A_f |grad - t|^2 / sum_f A_f |t|^2, without stiffening weights, so that
// max_relaxed_energy means the same with or without them.
struct FaceDistortion {
  std::vector<double> det, deviation;
  double energy = 0;
};

FaceDistortion face_distortion(const IntegerGridMapSystem::Data& sys, const std::vector<std::array<Vec3, 2>>& target,
                               const Eigen::VectorXd& xc, const Eigen::VectorXd& zc) {
  const TriMesh& mesh = *sys.mesh;
  FaceDistortion d{std::vector<double>(mesh.n_faces()), std::vector<double>(mesh.n_faces())};
  double error = 0, total = 0;
  for_each_face_gradients(mesh, *sys.frames, {}, [&](int f, const HalfedgeHandle* h, const Vec3* grad, double area) {
    UV c[3];
    for (int i = 0; i < 3; ++i) c[i] = sys.corner_uv(h[i], xc, zc);
    d.det[f] = (c[1].u - c[0].u) * (c[2].v - c[0].v) - (c[1].v - c[0].v) * (c[2].u - c[0].u);
    const Vec3 gu = c[0].u * grad[0] + c[1].u * grad[1] + c[2].u * grad[2];
    const Vec3 gv = c[0].v * grad[0] + c[1].v * grad[1] + c[2].v * grad[2];
    const double norm = target[f][0].sqrnorm() + target[f][1].sqrnorm();
    const double deviation = (gu - target[f][0]).sqrnorm() + (gv - target[f][1]).sqrnorm();
    d.deviation[f] = norm > 0 ? deviation / norm : 0;
    error += area * deviation, total += area * norm;
  });
  d.energy = total > 0 ? error / total : 0;
  return d;
}

// The scale of the target that gives the relaxed map the target's (u, v) area, with that map's
// (u, v) area / the target's.
double area_scale(const IntegerGridMapSystem::Data& sys, const std::vector<std::array<Vec3, 2>>& target,
                  const FaceDistortion& d, double* area_ratio) {
  double uv_area = 0, target_area = 0;
  for (int f = 0; f < static_cast<int>(d.det.size()); ++f) {
    uv_area += std::max(d.det[f], 0.0) / 2;
    target_area += sys.frames->area[f] * OpenMesh::cross(target[f][0], target[f][1]).norm();
  }
  *area_ratio = target_area > 0 ? uv_area / target_area : 1;
  return std::clamp(1 / std::sqrt(std::max(*area_ratio, 1e-12)), 0.5, 2.0);
}

// The faces of the map that touch no singular vertex with (u, v) det <= 0.
int turned_faces(const IntegerGridMapSystem::Data& sys, const FaceDistortion& d) {
  int turned = 0;
  for (auto f : sys.mesh->faces()) turned += !(d.det[f.idx()] > 0) && !sys.touches_singular(f);
  return turned;
}

}  // namespace

IntegerGridMapSystem prepare_integer_grid_map(const TriMesh& mesh, const Frames& frames, const DirectionField& field,
                                              const IgmOptions& options, IgmStats* stats_out) {
  check_prepare_options(mesh, field, options);
  auto data = std::make_shared<IntegerGridMapSystem::Data>();
  IntegerGridMapSystem::Data& sys = *data;
  sys.mesh = &mesh, sys.frames = &frames, sys.field = &field;
  const int V = mesh.n_vertices(), E = mesh.n_edges(), F = mesh.n_faces();
  IgmStats& stats = sys.stats;
  stats.faces = F;
  std::vector<StageTime> times = stats_out ? stats_out->times : std::vector<StageTime>{};
  StageTimer timer(options.quiet, "igm", times);

  // 1. Combing along a dual spanning tree (BFS in face order): combed chart y = R^comb[f] x_f, so
  // the combed matching r'(e) = r(e) + comb[face(h1)] - comb[face(h0)] is 0 on tree edges.
  std::vector<int>& matching = sys.matching;
  std::vector<int>& comb = sys.comb;
  matching = field_matching(mesh, frames, field, &stats.matching_residual);
  comb.assign(F, -1);
  std::vector<int> roots;
  std::vector<bool> tree(E, false);
  for (int f0 = 0; f0 < F; ++f0) {
    if (comb[f0] >= 0) continue;
    roots.push_back(f0);
    comb[f0] = 0;
    std::deque<int> queue{f0};
    while (!queue.empty()) {
      const auto f = mesh.face_handle(queue.front());
      queue.pop_front();
      for (auto h : mesh.fh_range(f)) {
        const auto opposite = mesh.opposite_halfedge_handle(h);
        if (mesh.is_boundary(opposite)) continue;
        const int g = mesh.face_handle(opposite).idx();
        if (comb[g] >= 0) continue;
        const auto e = mesh.edge_handle(h);
        const int r = matching[e.idx()];
        comb[g] = mod4(mesh.halfedge_handle(e, 0) == h ? comb[f.idx()] - r : comb[f.idx()] + r);
        tree[e.idx()] = true;
        queue.push_back(g);
      }
    }
  }
  std::vector<int> combed(E, 0);
  for (auto e : mesh.edges())
    if (!mesh.is_boundary(e))
      combed[e.idx()] = mod4(matching[e.idx()] + comb[mesh.face_handle(mesh.halfedge_handle(e, 1)).idx()] -
                             comb[mesh.face_handle(mesh.halfedge_handle(e, 0)).idx()]);

  // Singular vertices: the field's, and every interior vertex whose combed holonomy is not 0 mod 4.
  std::vector<bool>& singular = sys.singular;
  singular.assign(V, false);
  for (const Singularity& s : singularities(mesh, frames, field)) singular[s.vertex] = true;
  for (auto v : mesh.vertices()) {
    int holonomy = 0;
    const bool closed = walk_corners(mesh, v, [&](HalfedgeHandle p, bool, bool) {
      const auto e = mesh.edge_handle(p);
      holonomy += mesh.halfedge_handle(e, 0) == p ? combed[e.idx()] : -combed[e.idx()];
    });
    if (closed && mod4(holonomy) != 0) singular[v.idx()] = true;
  }
  for (int v = 0; v < V; ++v) stats.singular_vertices += singular[v];

  // 2. Cut graph: interior edges off the tree, pruned of dangling edges at regular interior tips
  // (their combed matching is 0, the holonomy of a regular vertex being 0).
  std::vector<bool>& cut = sys.cut;
  cut.assign(E, false);
  std::vector<int> cut_degree(V, 0);
  for (auto e : mesh.edges())
    if (!mesh.is_boundary(e) && !tree[e.idx()]) {
      cut[e.idx()] = true;
      ++cut_degree[e.v0().idx()], ++cut_degree[e.v1().idx()];
    }
  auto prunable = [&](OpenMesh::VertexHandle v) {
    return cut_degree[v.idx()] == 1 && !singular[v.idx()] && !mesh.is_boundary(v);
  };
  std::deque<int> tips;
  for (auto v : mesh.vertices())
    if (prunable(v)) tips.push_back(v.idx());
  while (!tips.empty()) {
    const auto v = mesh.vertex_handle(tips.front());
    tips.pop_front();
    if (!prunable(v)) continue;
    for (auto e : mesh.ve_range(v))
      if (cut[e.idx()]) {
        cut[e.idx()] = false;
        const auto w = e.v0() == v ? e.v1() : e.v0();
        --cut_degree[v.idx()], --cut_degree[w.idx()];
        if (prunable(w)) tips.push_back(w.idx());
        break;
      }
  }
  std::vector<int>& cut_index = sys.cut_index;
  cut_index.assign(E, -1);
  int cuts = 0;
  for (int e = 0; e < E; ++e)
    if (cut[e]) cut_index[e] = cuts++;
  stats.cut_edges = cuts;

  // 3. Wedges: each vertex's corners, walked counterclockwise, as affine maps of its unknowns.
  std::vector<WedgeMap>& wedges = sys.wedges;
  std::vector<int>& corner_wedge = sys.corner_wedge;
  corner_wedge.assign(mesh.n_halfedges(), -1);
  std::vector<std::pair<int, WedgeMap>> closures;  // interior vertices: the map back to the first wedge
  for (auto v : mesh.vertices()) {
    WedgeMap current;
    int wedge = -1;
    walk_corners(mesh, v, [&](HalfedgeHandle p, bool border, bool closes) {
      if (wedge < 0) wedge = static_cast<int>(wedges.size()), wedges.push_back(current);
      corner_wedge[p.idx()] = wedge;
      if (border) return;
      const auto e = mesh.edge_handle(p);
      if (cut[e.idx()]) {
        current = crossed(current, cut_index[e.idx()], combed[e.idx()], mesh.halfedge_handle(e, 0) == p);
        if (!closes) wedge = static_cast<int>(wedges.size()), wedges.push_back(current);
      } else if (combed[e.idx()] != 0) {
        throw std::logic_error("integer grid map: a non-cut edge with a non-zero combed matching");
      }
      if (closes && (current.rot != 0 || !current.T[0].empty() || !current.T[1].empty()))
        closures.push_back({v.idx(), current});
    });
  }

  // Held coordinates: on border and feature edges the field follows (as PGP's hold_tolerance), the
  // combed coordinate constant along the edge is an integer at both ends. Measured on the unit
  // axes: a spacing scales both components alike, so the held edges are those of every h.
  const std::vector<std::array<Vec3, 2>> axes = combed_targets(mesh, frames, field, comb, 1.0, {});
  std::vector<unsigned char> held_slot(2 * V, 0);
  std::vector<std::pair<HalfedgeHandle, int>>& held_edges = sys.held_edges;
  std::vector<bool> released(E, false);
  for (auto h : mesh.halfedges()) {
    if (mesh.is_boundary(h)) continue;
    const auto e = mesh.edge_handle(h);
    if (!mesh.is_boundary(e) && !(!options.feature_edge.empty() && options.feature_edge[e.idx()])) continue;
    const int f = mesh.face_handle(h).idx();
    const Vec3 along = edge_vector(mesh, h);
    const double du = std::abs(OpenMesh::dot(along, axes[f][0])), dv = std::abs(OpenMesh::dot(along, axes[f][1]));
    if (std::min(du, dv) > options.hold_tolerance * std::max(du, dv)) continue;  // the field does not follow it
    if (!options.released_edge.empty() && options.released_edge[e.idx()]) {
      released[e.idx()] = true;
      continue;
    }
    const int c = du >= dv ? 1 : 0;
    held_edges.push_back({h, c});
    for (auto p : {h, mesh.prev_halfedge_handle(h)}) {
      const int slot = turned_component(wedges[corner_wedge[p.idx()]].rot, c).first;
      held_slot[2 * mesh.to_vertex_handle(p).idx() + slot] = 1;
    }
  }
  stats.released_edges = static_cast<int>(std::count(released.begin(), released.end(), true));

  // 4. Unknowns. Integer variables z: singular and held vertex coordinates (vertex order), then
  // the two translation components of each cut edge. The other coordinates of vertices with faces
  // are continuous. Unknown numbers: continuous first, then z (offset by the continuous count).
  std::vector<int>& slot_integer = sys.slot_integer;
  std::vector<int>& slot_continuous = sys.slot_continuous;
  slot_integer.assign(2 * V, -1), slot_continuous.assign(2 * V, -1);
  int slots_integer = 0, continuous = 0;
  for (auto v : mesh.vertices()) {
    if (!walk_start(mesh, v).is_valid()) continue;
    for (int c = 0; c < 2; ++c) {
      const int s = 2 * v.idx() + c;
      if (singular[v.idx()] || held_slot[s]) slot_integer[s] = slots_integer++;
      else slot_continuous[s] = continuous++;
      stats.held_coordinates += held_slot[s];
    }
  }
  const int nz = slots_integer + 2 * cuts;
  stats.integer_variables = nz;
  stats.continuous_variables = continuous;
  const int translation0 = slots_integer;  // z number of translation component 0
  sys.continuous = continuous, sys.nz = nz, sys.translation0 = translation0;

  // corner_row adds the coordinate c of a corner (sys.corner_terms) to a row over z (constraint
  // rows, whose slots are all integer).
  auto corner_row = [&](HalfedgeHandle p, int c, long long factor, IntRow& row) {
    const WedgeMap& w = wedges[corner_wedge[p.idx()]];
    const auto [component, sign] = turned_component(w.rot, c);
    add_to(row, slot_integer[2 * mesh.to_vertex_handle(p).idx() + component], factor * sign);
    for (const auto& [k, a] : w.T[c]) add_to(row, translation0 + k, factor * a);
  };

  // Constraint rows over z: each closing walk x_v = R^rot x_v + T, and each held edge.
  std::vector<IntRow> rows;
  for (const auto& [v, w] : closures)
    for (int c = 0; c < 2; ++c) {
      IntRow row;
      const auto [component, sign] = turned_component(w.rot, c);
      if (w.rot != 0) {  // singular: both coordinates are integer
        add_to(row, slot_integer[2 * v + c], 1);
        add_to(row, slot_integer[2 * v + component], -sign);
      }
      for (const auto& [k, a] : w.T[c]) add_to(row, translation0 + k, -a);
      if (!row.empty()) rows.push_back(std::move(row));
    }
  for (const auto& [h, c] : held_edges) {
    IntRow row;
    corner_row(h, c, 1, row);
    corner_row(mesh.prev_halfedge_handle(h), c, -1, row);
    if (!row.empty()) rows.push_back(std::move(row));
  }
  sys.basis = integer_kernel(nz, rows);
  const std::vector<IntRow>& basis = sys.basis;
  const int m = sys.m = static_cast<int>(basis.size());
  stats.lattice_variables = m;
  timer.done("cut graph and lattice");

  Triplets bt;
  for (int j = 0; j < m; ++j)
    for (const auto& [var, a] : basis[j]) bt.emplace_back(var, j, double(a));
  sys.B.resize(nz, m);
  sys.B.setFromTriplets(bt.begin(), bt.end());
  Triplets().swap(bt);

  // 5. Energy (MIQ eq. 3) per face and coordinate: w_f A_f |grad phi - g|^2 with phi linear,
  // grad phi = sum_i phi_i grad B_i, grad B_i = n x e_i / (2 A_f) (e_i the edge opposite corner i);
  // here its matrix (the target g, which holds h, is the solve's right-hand side). w_f = 1 but
  // where stiffening raised it (below).
  auto assemble = [&]() {
    Triplets cc, cz, zz;
    cc.reserve(18 * std::size_t(F));  // 2 coordinates x 3 x 3 corner pairs per face: no regrowth at 1M faces
    double diagonal = 0;
    std::vector<Term> terms[3];
    for_each_face_gradients(mesh, frames, sys.face_weight, [&](int, const HalfedgeHandle* h, const Vec3* grad, double area) {
      for (int c = 0; c < 2; ++c) {
        for (int i = 0; i < 3; ++i) sys.corner_terms(h[i], c, terms[i]);
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j) {
            const double k = area * OpenMesh::dot(grad[i], grad[j]);
            if (i == j) diagonal += k;
            for (const Term& a : terms[i])
              for (const Term& b : terms[j]) {
                const double value = k * a.coefficient * b.coefficient;
                if (a.unknown < continuous && b.unknown < continuous) cc.emplace_back(a.unknown, b.unknown, value);
                else if (a.unknown < continuous) cz.emplace_back(a.unknown, b.unknown - continuous, value);
                else if (b.unknown >= continuous) zz.emplace_back(a.unknown - continuous, b.unknown - continuous, value);
              }
          }
      }
    });
    // A soft anchor per component (the root face's first vertex): the relaxed problem is invariant
    // under translations, which this picks without changing the energy of anything else.
    const double anchor = 1e-6 * diagonal / std::max(1, V);
    for (int root : roots) {
      const int v = mesh.to_vertex_handle(mesh.halfedge_handle(mesh.face_handle(root))).idx();
      for (int c = 0; c < 2; ++c) {
        if (slot_continuous[2 * v + c] >= 0) cc.emplace_back(slot_continuous[2 * v + c], slot_continuous[2 * v + c], anchor);
        else zz.emplace_back(slot_integer[2 * v + c], slot_integer[2 * v + c], anchor);
      }
    }
    sys.Hcc.resize(continuous, continuous), sys.Hcz.resize(continuous, nz), sys.Hzz.resize(nz, nz);
    sys.Hcc.setFromTriplets(cc.begin(), cc.end());
    sys.Hcz.setFromTriplets(cz.begin(), cz.end());
    sys.Hzz.setFromTriplets(zz.begin(), zz.end());
  };
  // 6. One factorization of the whole system, the continuous block's factor and the Schur
  // complement onto the lattice coordinates y (z = B y): S = B^T Hzz B - G^T Hcc^-1 G, G = Hcz B.
  SpMat C;  // B^T Hzz B
  auto factor = [&]() {
    sys.G = sys.Hcz * sys.B;
    C = sys.B.transpose() * sys.Hzz * sys.B;
    if (continuous > 0) sys.factor.factor(sys.Hcc, sys.G, C, stats.factor_entries, stats.factor_flops);
  };
  // S and its LDLT, which the relaxed map solves with (relaxed_map), and then S^-1, where the greedy
  // rounding starts: the inverse is the larger dense cost (2 m^3 of about 3 m^3 flops: 2929
  // lattice coordinates on cheese_genus133), made once, for the weights kept.
  auto schur = [&]() {
    Eigen::MatrixXd S = continuous > 0 ? sys.factor.schur() : Eigen::MatrixXd(C);
    // Symmetrized in place (the same values as 0.5 (S + S^T), without its temporary), and freed
    // once the LDLT holds its copy.
    for (int j = 0; j < m; ++j)
      for (int i = 0; i <= j; ++i) S(i, j) = S(j, i) = 0.5 * (S(i, j) + S(j, i));
    sys.schur.compute(S);
  };
  assemble();
  timer.done("assembly");
  factor();
  schur();
  timer.done("factorization and Schur");
  // Local stiffening (MIQ's, Bommes et al. 2009): where the relaxed map turns faces over (the
  // least squares of a target the field cannot integrate: thin arches, close cone pairs), each
  // face's energy is weighted by 1 + c x (its relative deviation from the target, summed over the
  // rounds) and the system assembled and factored again (same ordering), until no face is turned
  // over, a round turns no fewer, or after stiffening_rounds; the weights of the round with the
  // fewest turned faces are kept (a round can turn more: armadillo 130 -> 135). A round needs S's
  // LDLT for its relaxed map, not S^-1: that is formed once, for the weights kept. The relaxed map
  // is linear in the target, so its flips do not depend on h: done here, at h = 1 and uniform size,
  // once for every spacing the solves are asked for. skull at 5000 quads: 1410 -> 45 turned over.
  if (options.stiffening_rounds > 0) {
    const std::vector<std::array<Vec3, 2>> target = combed_targets(mesh, frames, field, comb, 1.0, {});
    std::vector<double> best_weight;  // of the round with the fewest flips so far (empty = 1)
    int best = -1;
    for (int round = 0;; ++round) {
      const RelaxedMap r = relaxed_map(sys, right_hand_side(sys, target));
      const FaceDistortion d = face_distortion(sys, target, r.x, r.z);
      const int flipped = turned_faces(sys, d);
      if (round == 0) stats.relaxed_flipped_unstiffened = flipped;
      const bool better = best < 0 || flipped < best;
      if (better) best = flipped, best_weight = sys.face_weight, stats.stiffening_kept_round = round;
      // A few turned faces (fewer than stiffening_min_share of them: igea's one at 120k faces) are
      // not worth a refactorization; a round that turns no fewer ends it. (Stopping so after a
      // round too changed 11 of 112 outputs at 5000 quads, no better on the whole: session 25.)
      if (flipped == 0 || round == options.stiffening_rounds || !better ||
          (round == 0 && flipped < options.stiffening_min_share * F))
        break;
      // (The solve scales the target to the map's area; the deviation does not change with it.)
      sys.face_weight.resize(F, 1.0);
      for (int f = 0; f < F; ++f) sys.face_weight[f] += options.stiffening * d.deviation[f];
      ++stats.stiffening_rounds;
      assemble();
      factor();
      schur();
    }
    stats.relaxed_flipped_faces = best;
    if (sys.face_weight != best_weight) {  // the last round turned more faces over: back to the best
      sys.face_weight = best_weight;
      assemble();
      factor();
      schur();
    }
    timer.done("stiffening");
  }
  sys.schur_inverse = sys.schur.solve(Eigen::MatrixXd::Identity(m, m));
  timer.done("Schur inverse");
  if (!options.quiet)
    std::fprintf(stderr, "[igm] factor of %d unknowns: %.1fM entries, %.1f GFlop\n", continuous + m, stats.factor_entries / 1e6,
                 stats.factor_flops / 1e9);
  if (stats_out) {
    *stats_out = stats;
    stats_out->times = std::move(times);
  }
  return {std::move(data)};
}

Parameterization integer_grid_map(const IntegerGridMapSystem& system, const IgmOptions& options, IgmStats* stats_out) {
  if (!system.data) throw std::logic_error("integer grid map: the system was not prepared");
  const IntegerGridMapSystem::Data& sys = *system.data;
  const TriMesh& mesh = *sys.mesh;
  const Frames& frames = *sys.frames;
  check_solve_options(mesh, options);
  const int E = mesh.n_edges(), F = mesh.n_faces();
  const int nz = sys.nz, m = sys.m;
  const SpMat& Hcz = sys.Hcz;
  IgmStats stats = sys.stats;
  if (stats_out) stats.times = stats_out->times;
  StageTimer timer(options.quiet, "igm", stats.times);

  // The energy's right-hand side for the target of this spacing and face scale (face targets in
  // the combed chart: R^comb applied to (U, V) / (h s_f)).
  const std::vector<std::array<Vec3, 2>> target =
      combed_targets(mesh, frames, *sys.field, sys.comb, options.edge_length, options.face_scale);
  RightHandSide b = right_hand_side(sys, target);
  Eigen::VectorXd &bc = b.bc, &bz = b.bz;
  timer.done("right-hand side");

  // The relaxed solution (all integers real): its energy tells whether the field has a seamless
  // grid at all, its (u, v) area how much the least squares shrank the map.
  RelaxedMap relaxed = relaxed_map(sys, b);
  Eigen::VectorXd& rhs = relaxed.rhs;
  const FaceDistortion relaxed_distortion = face_distortion(sys, target, relaxed.x, relaxed.z);
  stats.energy_relaxed = relaxed_distortion.energy;
  // A field whose rotations along the surface's loops need singularities it does not have (e.g. a
  // quarter or half turn around a torus without singular vertices) admits no seamless grid: the
  // lattice then forces a period to 0 and the relaxed map collapses (energy ~0.5, half the target).
  if (stats.energy_relaxed > options.max_relaxed_energy)
    throw NotIntegrable("the field admits no seamless grid (relaxed energy " + std::to_string(stats.energy_relaxed) +
                        " of the target's: its rotation along some loop of the surface needs singularities it does not have)");
  // Spacing: the least-squares fit of a non-integrable target is shorter than the target (a
  // projection), so the map covers less (u, v) area than area / h^2 — up to 20 % fewer quads on
  // organic meshes with few singularities. The target is scaled (a linear change of the right-hand
  // side, no new factorization) so that the relaxed map's area is the target's.
  const double scale = area_scale(sys, target, relaxed_distortion, &stats.area_ratio);
  stats.relaxed_flipped_faces = turned_faces(sys, relaxed_distortion);
  bc *= scale, bz *= scale, rhs *= scale;

  timer.done("relaxed map");

  const std::vector<long long> y = greedy_rounding(sys.schur_inverse, rhs, stats.max_rounding_change);
  timer.done("rounding");

  // Integer values z = B y exactly, then the continuous unknowns given them.
  std::vector<long long> z(nz, 0);
  for (int j = 0; j < m; ++j)
    for (const auto& [var, a] : sys.basis[j]) z[var] += a * y[j];
  Eigen::VectorXd zd(nz);
  for (int k = 0; k < nz; ++k) zd[k] = double(z[k]);
  const Eigen::VectorXd x = sys.solve(bc - Hcz * zd);
  stats.energy = face_distortion(sys, target, x / scale, zd / scale).energy;  // against the scaled target
  timer.done("back-substitution");

  // 7. Output in each face's own field chart: x_f = R^-comb[f] y.
  Parameterization param;
  param.edge_length = options.edge_length;
  param.halfedge_uv.assign(mesh.n_halfedges(), UV{});
  param.transition.assign(E, Transition{});
  param.singular.assign(F, false);
  for (auto fh : mesh.faces()) {
    const int f = fh.idx();
    UV corner[3];
    const bool touches = sys.touches_singular(fh);
    int i = 0;
    for (auto p : mesh.fh_range(fh)) {
      corner[i] = turn(sys.corner_uv(p, x, zd), -sys.comb[f]);
      param.halfedge_uv[p.idx()] = corner[i++];
    }
    const double det = (corner[1].u - corner[0].u) * (corner[2].v - corner[0].v) -
                       (corner[1].v - corner[0].v) * (corner[2].u - corner[0].u);
    if (touches) ++stats.field_singular_faces;
    else if (!(det > 0)) ++stats.flipped_faces;
    param.singular[f] = touches || !(det > 0);
    stats.singular_faces += param.singular[f];
  }
  // Transitions: r = the field's matching; t = 0 off the cut graph, else the cut edge's combed
  // translation seen from g's own chart: x_g = R^-comb[g] (R^r' y_f + t') = R^r x_f + R^-comb[g] t'.
  for (auto e : mesh.edges()) {
    if (mesh.is_boundary(e)) continue;
    Transition& t = param.transition[e.idx()];
    t.r = sys.matching[e.idx()];
    if (!sys.cut[e.idx()]) continue;
    const int k = sys.cut_index[e.idx()];
    const int g = mesh.face_handle(mesh.halfedge_handle(e, 1)).idx();
    const long long t0 = z[sys.translation0 + 2 * k], t1 = z[sys.translation0 + 2 * k + 1];
    const UV shift = turn(UV{double(t0), double(t1)}, -sys.comb[g]);
    t.t = {static_cast<int>(std::lround(shift.u)), static_cast<int>(std::lround(shift.v))};
  }
  timer.done("output");
  if (!options.quiet)
    std::fprintf(stderr,
                 "[igm] %d faces: %d cut edges, %d singular vertices, %d held coordinates, %d -> %d integers, "
                 "max rounding %.3f, energy %.4f -> %.4f, %d singular faces (%d flipped)\n",
                 F, stats.cut_edges, stats.singular_vertices, stats.held_coordinates, nz, m, stats.max_rounding_change,
                 stats.energy_relaxed, stats.energy, stats.singular_faces, stats.flipped_faces);
  if (stats_out) *stats_out = std::move(stats);
  return param;
}

std::vector<bool> collapsed_held_edges(const IntegerGridMapSystem& system, const Parameterization& param) {
  if (!system.data) throw std::logic_error("integer grid map: the system was not prepared");
  const IntegerGridMapSystem::Data& sys = *system.data;
  const TriMesh& mesh = *sys.mesh;
  std::vector<bool> collapsed(mesh.n_edges(), false);
  for (const auto& held : sys.held_edges) {
    const auto f = mesh.face_handle(held.first);
    if (param.singular[f.idx()] && !sys.touches_singular(f)) collapsed[mesh.edge_handle(held.first).idx()] = true;
  }
  return collapsed;
}

Parameterization integer_grid_map(const TriMesh& mesh, const Frames& frames, const DirectionField& field,
                                  const IgmOptions& options, IgmStats* stats_out) {
  // Both checked here, so that a bad spacing is refused before the prepare's work.
  check_prepare_options(mesh, field, options);
  check_solve_options(mesh, options);
  IgmStats stats;
  const IntegerGridMapSystem system = prepare_integer_grid_map(mesh, frames, field, options, &stats);
  Parameterization param = integer_grid_map(system, options, &stats);
  if (stats_out) *stats_out = std::move(stats);
  return param;
}

}  // namespace qr
