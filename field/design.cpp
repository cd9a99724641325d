#include "field/design.h"

#include <Eigen/CholmodSupport>
#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <set>
#include <stdexcept>

namespace qr {
namespace {
constexpr double two_pi = 2 * std::numbers::pi;
using HH = OpenMesh::HalfedgeHandle;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// A singularity on an unknown, isolated or (without fill_holes) border vertex, or two on one
// vertex, is an input error.
void check_singularities(const TriMesh& mesh, const std::vector<Singularity>& singularities, bool fill_holes) {
  const int nv = static_cast<int>(mesh.n_vertices());
  std::set<int> seen;
  for (const auto& s : singularities) {
    if (s.vertex < 0 || s.vertex >= nv) throw InputError("singularity on unknown vertex " + std::to_string(s.vertex));
    const auto v = mesh.vertex_handle(s.vertex);
    if (mesh.is_isolated(v)) throw InputError("singularity on isolated vertex " + std::to_string(s.vertex));
    if (mesh.is_boundary(v) && !fill_holes)
      throw InputError("singularity prescribed on border vertex " + std::to_string(s.vertex) +
                       " (border vertices are unconstrained; use fill-holes to constrain them)");
    if (!seen.insert(s.vertex).second) throw InputError("vertex " + std::to_string(s.vertex) + " has two singularities");
  }
}

// Remainder vertices must be vertices of the mesh.
void check_remainder_vertices(const TriMesh& mesh, const std::vector<int>& vertices) {
  for (int v : vertices)
    if (v < 0 || v >= static_cast<int>(mesh.n_vertices())) throw InputError("unknown remainder vertex " + std::to_string(v));
}

// Directions are snapped to faces: a face constrained twice or a zero vector is an input error.
void check_constraints(const TriMesh& mesh, const DesignConstraints& c) {
  if (c.N < 1 || c.N > 12) throw InputError("N must be between 1 and 12 (got " + std::to_string(c.N) + ")");
  const int nf = static_cast<int>(mesh.n_faces());
  std::set<int> seen;
  for (const auto& d : c.directions) {
    if (d.face < 0 || d.face >= nf) throw InputError("direction constraint on unknown face " + std::to_string(d.face));
    if (!seen.insert(d.face).second) throw InputError("face " + std::to_string(d.face) + " has two direction constraints");
    if (!(d.direction.norm() > 0) || !std::isfinite(d.direction.norm()))
      throw InputError("direction constraint on face " + std::to_string(d.face) + " has a zero or non-finite vector");
  }
  check_remainder_vertices(mesh, c.remainder_vertices);
}

// A loop constraint must walk interior dual edges of the mesh.
void check_loops(const TriMesh& mesh, const std::vector<LoopConstraint>& loops) {
  for (size_t i = 0; i < loops.size(); ++i) {
    if (loops[i].modulus < 0) throw InputError("loop constraint " + std::to_string(i) + " has a negative modulus");
    for (auto h : loops[i].cycle.halfedges)
      if (!h.is_valid() || h.idx() >= static_cast<int>(mesh.n_halfedges()) || mesh.is_boundary(mesh.edge_handle(h)))
        throw InputError("loop constraint " + std::to_string(i) + " crosses a border or unknown edge");
  }
}

// The mesh with every hole closed by a fan around a new vertex at the hole's centroid (§4.3).
TriMesh fill_holes_virtually(const TriMesh& mesh, const Topology& topo) {
  TriMesh filled = mesh;
  for (const auto& loop : topo.border_loops) {
    Vec3 centroid(0, 0, 0);
    for (HH h : loop) centroid += mesh.point(mesh.from_vertex_handle(h));
    const auto c = filled.add_vertex(centroid / static_cast<double>(loop.size()));
    for (HH h : loop) filled.add_face(mesh.from_vertex_handle(h), mesh.to_vertex_handle(h), c);
  }
  return filled;
}

// Representative choice in the Zipping gauge: propagate a reference field along the dual spanning
// tree (whose period jumps are 0), rounding each face's angle to the nearest representative.
std::vector<double> reference_in_gauge(const TriMesh& mesh, const Frames& fr, const std::vector<double>& ref,
                                       const Zipping& z, int N, const Topology& topo) {
  const double gamma = two_pi / N;
  std::vector<double> out(mesh.n_faces(), 0.0);
  std::vector<char> reached(mesh.n_faces(), 0), tree(mesh.n_edges(), 0);
  for (int e : z.null_edges) tree[e] = 1;
  std::vector<int> queue;
  for (const auto& comp : topo.components) {
    const int root = comp.first_face;
    out[root] = ref[root];
    reached[root] = 1;
    queue.assign(1, root);
    for (size_t i = 0; i < queue.size(); ++i)
      for (auto h : mesh.fh_range(mesh.face_handle(queue[i]))) {
        if (!tree[mesh.edge_handle(h).idx()]) continue;
        const int f = queue[i], g = mesh.face_handle(mesh.opposite_halfedge_handle(h)).idx();
        if (reached[g]) continue;
        // theta_g = theta_f - kappa0 makes kappa_d = 0; take the representative of ref closest to it.
        const double want = out[f] - kappa0(mesh, fr, h);
        out[g] = ref[g] + gamma * std::round((want - ref[g]) / gamma);
        reached[g] = 1;
        queue.push_back(g);
      }
  }
  return out;
}

using SpMat = Eigen::SparseMatrix<double>;

struct Solution {
  std::vector<double> theta;
  std::vector<int> k;
  std::vector<StageTime> times;
};
}  // namespace

// Everything of a design that the singularities do not change. The residual per dual edge e is
// A theta + gamma Q k + b, weighted by w_e; A (which faces are free) and the soft terms are fixed
// here, Q and b come from Zipping.
struct PreparedDesign::Data {
  const TriMesh* input = nullptr;
  TriMesh filled;  // the input with its holes closed, with fill_holes
  DesignConstraints constraints;  // without singularities
  DesignOptions options;
  Topology input_topology, topology;
  Frames input_frames, frames;  // input_frames only with fill_holes
  Frames connection;            // with DesignOptions::connection: frames with the energy's transport
  // The frames whose kappa0 the smoothness energy transports with: the connection given, else the mesh's.
  const Frames& transport() const { return connection.kappa0.empty() ? frames : connection; }
  std::vector<bool> zipped;     // vertices whose index Zipping prescribes
  std::vector<double> w, fixed_theta;  // fixed_theta: the direction constraints' angles, any representative
  std::vector<int> variable_of_face;  // -1 = fixed
  int n_vars = 0;
  // Whether the representatives of the constrained faces are relaxed in pass 1 (else rounded to a
  // reference), and the faces that get a variable for it, in order.
  bool relax_reps = false;
  std::vector<int> rep_faces;
  // Laplacian smoothing weight per face (empty = none).
  std::vector<double> laplacian_weight;
  Eigen::VectorXd we;
  SpMat A, AtW, S, SA;  // S: the Laplacian rows over the dual edges
  Eigen::CholmodSupernodalLLT<SpMat> chol;
  std::vector<StageTime> times;

  const TriMesh& mesh() const { return options.fill_holes ? filled : *input; }
};

namespace {
// Assembles L = A^T W A (+ Laplacian and alignment terms) and factorizes it.
void assemble_and_factorize(PreparedDesign::Data& d) {
  const TriMesh& mesh = d.mesh();
  auto t0 = Clock::now();
  std::vector<Eigen::Triplet<double>> at;
  const int ne = static_cast<int>(mesh.n_edges());
  d.we = Eigen::VectorXd::Zero(ne);
  for (auto e : mesh.edges()) {
    if (mesh.is_boundary(e)) continue;
    const HH h = mesh.halfedge_handle(e, 0);
    const int f = mesh.face_handle(h).idx(), g = mesh.face_handle(mesh.opposite_halfedge_handle(h)).idx();
    const int vf = d.variable_of_face[f], vg = d.variable_of_face[g], i = e.idx();
    d.we[i] = d.w[i];
    if (vg >= 0) at.emplace_back(i, vg, 1.0);
    if (vf >= 0) at.emplace_back(i, vf, -1.0);
  }
  d.A = SpMat(ne, d.n_vars);
  d.A.setFromTriplets(at.begin(), at.end());
  d.AtW = d.A.transpose() * d.we.asDiagonal();
  SpMat L = d.AtW * d.A;
  if (!d.laplacian_weight.empty()) {
    // Rows: sqrt(l_f) * sum over the face's dual edges of +-w_e (residual of e), outwards from f.
    std::vector<Eigen::Triplet<double>> st;
    int rows = 0;
    for (auto f : mesh.faces()) {
      const double lf = d.laplacian_weight[f.idx()];
      if (!(lf > 0)) continue;
      for (auto h : mesh.fh_range(f))
        if (!mesh.is_boundary(mesh.edge_handle(h)))
          st.emplace_back(rows, mesh.edge_handle(h).idx(), std::sqrt(lf) * ((h.idx() & 1) ? -1.0 : 1.0) * d.w[mesh.edge_handle(h).idx()]);
      ++rows;
    }
    d.S = SpMat(rows, ne);
    d.S.setFromTriplets(st.begin(), st.end());
    d.SA = d.S * d.A;
    L += SpMat(d.SA.transpose() * d.SA);
  }
  const std::vector<double>& diag_weight = d.options.align_weight;
  if (!diag_weight.empty()) {
    // Soft alignment: + sum_f a_f (theta_f - target_f)^2.
    std::vector<Eigen::Triplet<double>> dt;
    for (size_t f = 0; f < d.variable_of_face.size(); ++f)
      if (const int v = d.variable_of_face[f]; v >= 0 && diag_weight[f] > 0) dt.emplace_back(v, v, diag_weight[f]);
    SpMat Dg(d.n_vars, d.n_vars);
    Dg.setFromTriplets(dt.begin(), dt.end());
    L += Dg;
  }
  d.times.push_back({"assemble", seconds_since(t0)});
  t0 = Clock::now();
  // AMD alone: CHOLMOD's default also tries METIS, which costs more than it saves on these
  // near-planar dual graphs.
  d.chol.cholmod().nmethods = 1;
  d.chol.cholmod().method[0].ordering = CHOLMOD_AMD;
  d.chol.cholmod().postorder = 1;
  if (d.n_vars > 0) {
    d.chol.compute(L);
    if (d.chol.info() != Eigen::Success) throw std::runtime_error("field design: the smoothness system is not positive definite");
  }
  d.times.push_back({"factorize", seconds_since(t0)});
}

// Minimizes (16) over theta and the integer variables k with the two passes of Alg. 2, on the
// prepared factorization. Each dual edge e contributes w_e (theta_g - theta_f + gamma q_e·k + b_e)^2.
Solution two_pass_solve(const PreparedDesign::Data& d, const std::vector<double>& b, const std::vector<SparseIntVector>& q,
                        int m, const std::vector<double>& fixed_theta, const std::vector<double>& diag_target, double gamma) {
  const TriMesh& mesh = d.mesh();
  const std::vector<int>& variable_of_face = d.variable_of_face;
  const int n_vars = d.n_vars;
  Solution sol;
  auto t0 = Clock::now();
  // Fixed faces are folded into b.
  std::vector<Eigen::Triplet<double>> qt;
  const int ne = static_cast<int>(mesh.n_edges());
  Eigen::VectorXd be = Eigen::VectorXd::Zero(ne);
  for (auto e : mesh.edges()) {
    if (mesh.is_boundary(e)) continue;
    const HH h = mesh.halfedge_handle(e, 0);
    const int f = mesh.face_handle(h).idx(), g = mesh.face_handle(mesh.opposite_halfedge_handle(h)).idx();
    const int vf = variable_of_face[f], vg = variable_of_face[g], i = e.idx();
    be[i] = b[i] + (vg < 0 ? fixed_theta[g] : 0.0) - (vf < 0 ? fixed_theta[f] : 0.0);
    for (const auto& [j, cj] : q[i]) qt.emplace_back(i, j, gamma * cj);
  }
  SpMat Q(ne, m);
  Q.setFromTriplets(qt.begin(), qt.end());
  const SpMat QtW = Q.transpose() * d.we.asDiagonal();
  SpMat B = d.AtW * Q;
  Eigen::MatrixXd D = Eigen::MatrixXd(QtW * Q);
  Eigen::VectorXd r_theta = -(d.AtW * be);
  Eigen::VectorXd r_k = -(QtW * be);
  if (!d.laplacian_weight.empty()) {
    const SpMat SQ = d.S * Q;
    const Eigen::VectorXd sb = d.S * be;
    B += SpMat(d.SA.transpose() * SQ);
    D += Eigen::MatrixXd(SQ.transpose() * SQ);
    r_theta -= d.SA.transpose() * sb;
    r_k -= SQ.transpose() * sb;
  }
  const std::vector<double>& diag_weight = d.options.align_weight;
  for (size_t f = 0; f < variable_of_face.size() && !diag_weight.empty(); ++f)
    if (const int v = variable_of_face[f]; v >= 0 && diag_weight[f] > 0) r_theta[v] += diag_weight[f] * diag_target[f];
  sol.times.push_back({"assemble", seconds_since(t0)});
  t0 = Clock::now();
  Eigen::VectorXd k_relaxed = Eigen::VectorXd::Zero(m);
  if (m > 0) {
    // Pass 1 through the Schur complement S = D - B^T L^-1 B of the free period jumps.
    Eigen::MatrixXd S = D;
    const SpMat Bt = B.transpose();
    constexpr int block = 32;
    for (int j0 = 0; j0 < m; j0 += block) {
      const int nb = std::min(block, m - j0);
      const Eigen::MatrixXd X = n_vars > 0 ? Eigen::MatrixXd(d.chol.solve(Eigen::MatrixXd(B.middleCols(j0, nb))))
                                           : Eigen::MatrixXd::Zero(0, nb);
      S.middleCols(j0, nb) -= Bt * X;
      if (!d.options.quiet) std::fprintf(stderr, "\r[field] pass 1: %3d%%", 100 * (j0 + nb) / m);
    }
    if (!d.options.quiet) std::fprintf(stderr, "\n");
    const Eigen::VectorXd y = n_vars > 0 ? Eigen::VectorXd(d.chol.solve(r_theta)) : Eigen::VectorXd();
    const Eigen::VectorXd rhs = n_vars > 0 ? Eigen::VectorXd(r_k - Bt * y) : r_k;
    k_relaxed = Eigen::MatrixXd(0.5 * (S + S.transpose())).ldlt().solve(rhs);
  }
  sol.k.resize(m);
  Eigen::VectorXd k_round(m);
  for (int j = 0; j < m; ++j) sol.k[j] = static_cast<int>(std::lround(k_relaxed[j])), k_round[j] = sol.k[j];
  sol.times.push_back({"pass 1", seconds_since(t0)});
  t0 = Clock::now();
  // Pass 2: theta only, with the rounded integers.
  sol.theta = fixed_theta;
  if (n_vars > 0) {
    const Eigen::VectorXd theta = d.chol.solve(Eigen::VectorXd(r_theta - B * k_round));
    for (size_t f = 0; f < variable_of_face.size(); ++f)
      if (variable_of_face[f] >= 0) sol.theta[f] = theta[variable_of_face[f]];
  }
  sol.times.push_back({"pass 2", seconds_since(t0)});
  return sol;
}

// Fixed faces, soft terms and the factorization on the (hole-filled) mesh.
void prepare_on(PreparedDesign::Data& d) {
  const TriMesh& mesh = d.mesh();
  const DesignConstraints& cons = d.constraints;
  const DesignOptions& opt = d.options;
  auto t0 = Clock::now();
  d.frames = compute_frames(mesh);
  if (!opt.connection.empty()) {
    if (opt.fill_holes || opt.connection.size() != mesh.n_edges())
      throw std::invalid_argument("design: a connection needs one value per edge, and no fill_holes");
    d.connection = d.frames;
    d.connection.kappa0 = std::move(d.options.connection);  // kept here only
  }
  d.topology = compute_topology(mesh);
  const Frames& fr = d.frames;
  const Topology& topo = d.topology;
  const int nf = static_cast<int>(mesh.n_faces());
  d.times.push_back({"frames", seconds_since(t0)});

  // Fixed faces: direction constraints, and one gauge face per component with nothing to hold it.
  d.fixed_theta.assign(nf, 0.0);
  std::vector<int>& variable_of_face = d.variable_of_face;
  variable_of_face.assign(nf, 0);
  std::vector<int> constrained_in(topo.components.size(), 0);
  std::vector<char> aligned(topo.components.size(), 0);
  for (const auto& dc : cons.directions) {
    const Vec3 dir = dc.direction - OpenMesh::dot(dc.direction, fr.normal[dc.face]) * fr.normal[dc.face];
    if (!(dir.norm() > 1e-12 * dc.direction.norm()))
      throw InputError("direction constraint on face " + std::to_string(dc.face) + " is normal to the face");
    d.fixed_theta[dc.face] = angle_in_face(fr, dc.face, dir);
    variable_of_face[dc.face] = -1;
    ++constrained_in[topo.face_component[dc.face]];
  }
  if (!opt.align_weight.empty())
    for (int f = 0; f < nf; ++f)
      if (opt.align_weight[f] > 0) aligned[topo.face_component[f]] = 1;
  for (size_t c = 0; c < topo.components.size(); ++c)
    if (!constrained_in[c] && !aligned[c]) variable_of_face[topo.components[c].first_face] = -1;

  // Which representative each constrained face takes: from the reference field when there is one
  // (or when the constraints are too many to relax), else relaxed in pass 1 like a free period jump.
  constexpr size_t max_relaxed = 256;
  d.relax_reps = opt.reference_theta.empty() && cons.directions.size() <= max_relaxed;
  std::vector<char> first_seen(topo.components.size(), 0);
  for (const auto& dc : cons.directions)
    if (d.relax_reps) {
      char& seen = first_seen[topo.face_component[dc.face]];
      if (seen) d.rep_faces.push_back(dc.face);  // the first constraint of a component holds the gauge
      seen = 1;
    }
  for (int f = 0; f < nf; ++f)
    if (variable_of_face[f] == 0) variable_of_face[f] = d.n_vars++;
    else variable_of_face[f] = -1;

  d.w = edge_weights(mesh, opt.weights);
  if (opt.constraint_smoothing > 0 && !cons.directions.empty()) {
    // The Laplacian term on the faces within a few rings of a constrained direction.
    d.laplacian_weight.assign(nf, 0.0);
    std::vector<int> ring;
    for (const auto& dc : cons.directions) ring.push_back(dc.face), d.laplacian_weight[dc.face] = opt.constraint_smoothing;
    for (int r = 0; r < opt.constraint_smoothing_rings; ++r) {
      std::vector<int> next;
      for (int f : ring)
        for (auto g : mesh.ff_range(mesh.face_handle(f)))
          if (d.laplacian_weight[g.idx()] == 0) d.laplacian_weight[g.idx()] = opt.constraint_smoothing, next.push_back(g.idx());
      ring = std::move(next);
    }
  }
  assemble_and_factorize(d);
}

DesignResult design_on(const PreparedDesign::Data& d, const std::vector<int>& target, const std::vector<LoopConstraint>& loops,
                       const std::vector<bool>& zipped) {
  const TriMesh& mesh = d.mesh();
  const DesignConstraints& cons = d.constraints;
  const DesignOptions& opt = d.options;
  DesignResult res;
  const int N = cons.N;
  const double gamma = two_pi / N;
  res.frames = d.frames;
  res.topology = d.topology;
  const Frames& fr = res.frames;
  const Topology& topo = res.topology;
  const int nf = static_cast<int>(mesh.n_faces()), ne = static_cast<int>(mesh.n_edges());

  auto t0 = Clock::now();
  std::vector<int> delta(mesh.n_vertices(), 0);
  for (auto v : mesh.vertices())
    if (zipped[v.idx()]) delta[v.idx()] = target[v.idx()] - N * fr.base_index[v.idx()];
  res.zipping = zip_period_jumps(mesh, delta, zipped);
  // Eq. (10): N T = N round(base turning) + sum of p; the base part is the turning number with no period jumps.
  const DirectionField no_jumps{N, std::vector<double>(nf, 0.0), std::vector<int>(ne, 0)};
  std::vector<DualCycle> cycles;
  std::vector<int> period_sum, modulus;
  for (const auto& loop : loops) {
    cycles.push_back(loop.cycle);
    period_sum.push_back(loop.turning - turning_number(mesh, fr, no_jumps, loop.cycle));
    modulus.push_back(loop.modulus);
  }
  res.loops_met = constrain_cycle_sums(mesh, cycles, period_sum, modulus, res.zipping);
  const Zipping& z = res.zipping;
  res.times.push_back({"zipping", seconds_since(t0)});

  std::vector<double> reference;
  // The energy's transport: the frames' own, or the connection given (DesignOptions::connection).
  const Frames& transport = d.transport();
  if (!opt.reference_theta.empty()) reference = reference_in_gauge(mesh, transport, opt.reference_theta, z, N, topo);
  if (reference.empty() && !d.relax_reps) reference = reference_in_gauge(mesh, transport, std::vector<double>(nf, 0.0), z, N, topo);
  std::vector<double> fixed_theta = d.fixed_theta;
  if (!d.relax_reps)
    for (const auto& dc : cons.directions)
      fixed_theta[dc.face] += gamma * std::round((reference[dc.face] - fixed_theta[dc.face]) / gamma);
  int m = static_cast<int>(z.free_edges.size());
  std::vector<int> rep_var(nf, -1);
  for (int f : d.rep_faces) rep_var[f] = m++;

  std::vector<double> b(ne, 0.0);
  std::vector<SparseIntVector> q(ne);
  for (auto e : mesh.edges()) {
    if (mesh.is_boundary(e)) continue;
    const HH h = mesh.halfedge_handle(e, 0);
    const int f = mesh.face_handle(h).idx(), g = mesh.face_handle(mesh.opposite_halfedge_handle(h)).idx();
    b[e.idx()] = transport.kappa0[e.idx()] + gamma * z.p0[e.idx()];
    q[e.idx()] = z.c[e.idx()];
    if (rep_var[g] >= 0) q[e.idx()].push_back({rep_var[g], 1});
    if (rep_var[f] >= 0) q[e.idx()].push_back({rep_var[f], -1});
  }
  std::vector<double> diag_target;
  if (!opt.align_weight.empty()) {
    if (reference.empty()) reference = reference_in_gauge(mesh, transport, opt.align_theta, z, N, topo);
    diag_target.resize(nf);
    for (int f = 0; f < nf; ++f)
      diag_target[f] = opt.align_theta[f] + gamma * std::round((reference[f] - opt.align_theta[f]) / gamma);
  }
  Solution sol = two_pass_solve(d, b, q, m, fixed_theta, diag_target, gamma);
  res.times.insert(res.times.end(), sol.times.begin(), sol.times.end());

  DirectionField& field = res.field;
  field.N = N;
  field.theta = sol.theta;
  for (int f = 0; f < nf; ++f)
    if (rep_var[f] >= 0) field.theta[f] += gamma * sol.k[rep_var[f]];
  field.period_jump.assign(ne, 0);
  for (int e = 0; e < ne; ++e) {
    int p = z.p0[e];
    for (const auto& [j, cj] : z.c[e]) p += cj * sol.k[j];
    field.period_jump[e] = p;
  }
  res.energy = field_energy(mesh, transport, field, d.w);
  return res;
}
}  // namespace

std::vector<double> edge_weights(const TriMesh& mesh, EdgeWeights weights) {
  std::vector<double> w(mesh.n_edges(), 1.0);
  if (weights == EdgeWeights::uniform) return w;
  for (auto e : mesh.edges()) {
    if (mesh.is_boundary(e)) continue;
    const HH h = mesh.halfedge_handle(e, 0);
    const Vec3 a = mesh.point(mesh.from_vertex_handle(h)), c = mesh.point(mesh.to_vertex_handle(h));
    const Vec3 mid = 0.5 * (a + c);
    const double dual = (mesh.calc_face_centroid(mesh.face_handle(h)) - mid).norm() +
                        (mesh.calc_face_centroid(mesh.face_handle(mesh.opposite_halfedge_handle(h))) - mid).norm();
    w[e.idx()] = (c - a).norm() / std::max(dual, 1e-300);
  }
  return w;
}

PreparedDesign::PreparedDesign(const TriMesh& input, const DesignConstraints& constraints, const DesignOptions& options) {
  check_constraints(input, constraints);
  auto d = std::make_shared<Data>();
  d->input = &input;
  d->constraints = constraints;
  d->constraints.singularities.clear();
  d->constraints.loops.clear();
  d->options = options;
  d->input_topology = compute_topology(input);
  if (options.fill_holes) {
    d->filled = fill_holes_virtually(input, d->input_topology);
    d->input_frames = compute_frames(input);
  }
  const TriMesh& mesh = d->mesh();
  const int nv_in = static_cast<int>(input.n_vertices());
  d->zipped.assign(mesh.n_vertices(), false);
  for (auto v : mesh.vertices()) d->zipped[v.idx()] = !mesh.is_boundary(v) && !mesh.is_isolated(v) && v.idx() < nv_in;
  for (int v : constraints.remainder_vertices) d->zipped[v] = false;
  prepare_on(*d);
  data_ = std::move(d);
}

const std::vector<StageTime>& PreparedDesign::times() const { return data_->times; }

DesignResult design_field(const PreparedDesign& prepared, const std::vector<Singularity>& singularities,
                          const std::vector<LoopConstraint>& loops, const std::vector<int>& remainder_vertices) {
  const PreparedDesign::Data& d = *prepared.data_;
  const TriMesh& input = *d.input;
  const DesignConstraints& cons = d.constraints;
  const DesignOptions& opt = d.options;
  check_singularities(input, singularities, opt.fill_holes);
  check_loops(input, loops);
  check_remainder_vertices(input, remainder_vertices);
  std::vector<int> remainders = cons.remainder_vertices;
  std::vector<bool> zipped = d.zipped;
  for (int v : remainder_vertices) {
    if (zipped[v]) remainders.push_back(v);
    zipped[v] = false;
  }
  const int N = cons.N;
  const Topology& input_topo = d.input_topology;
  const TriMesh& mesh = d.mesh();
  const int nv_in = static_cast<int>(input.n_vertices());

  std::vector<int> target(mesh.n_vertices(), 0);
  for (const auto& s : singularities) target[s.vertex] = s.numerator;

  // Poincaré–Hopf (Theorem 2.3) on every closed component that has no vertex to take the remainder.
  if (!opt.fill_holes) {
    std::vector<long> sum(input_topo.components.size(), 0);
    std::vector<char> has_remainder(input_topo.components.size(), 0);
    for (const auto& s : singularities) sum[input_topo.vertex_component[s.vertex]] += s.numerator;
    for (int v : remainders) has_remainder[input_topo.vertex_component[v]] = 1;
    for (size_t c = 0; c < input_topo.components.size(); ++c) {
      const auto& comp = input_topo.components[c];
      if (comp.borders > 0 || has_remainder[c] || sum[c] == static_cast<long>(N) * comp.euler) continue;
      throw InputError("prescribed singularity indices on component " + std::to_string(c) + " sum to " +
                       std::to_string(sum[c]) + "/" + std::to_string(N) + " but its Euler characteristic is " +
                       std::to_string(comp.euler) + " (needs " + std::to_string(N * comp.euler) + "/" +
                       std::to_string(N) + "); add singularities, or name a remainder vertex that may take the rest");
    }
  }
  DesignResult res = design_on(d, target, loops, zipped);
  for (int v : remainders)
    res.remainder_indices.push_back({v, vertex_index(mesh, res.frames, res.field, mesh.vertex_handle(v))});
  if (!opt.fill_holes) return res;

  // Back to the input mesh: the filled mesh's first faces, edges and vertices are the input's.
  for (size_t l = 0; l < input_topo.border_loops.size(); ++l)
    res.hole_indices.push_back(vertex_index(mesh, res.frames, res.field, mesh.vertex_handle(nv_in + static_cast<int>(l))));
  DesignResult out;
  out.frames = d.input_frames;
  out.topology = input_topo;
  out.field.N = N;
  out.field.theta.assign(res.field.theta.begin(), res.field.theta.begin() + input.n_faces());
  out.field.period_jump.assign(res.field.period_jump.begin(), res.field.period_jump.begin() + input.n_edges());
  for (auto e : input.edges())
    if (input.is_boundary(e)) out.field.period_jump[e.idx()] = 0;
  out.zipping = std::move(res.zipping);
  out.times = std::move(res.times);
  out.remainder_indices = std::move(res.remainder_indices);
  out.hole_indices = std::move(res.hole_indices);
  out.loops_met = std::move(res.loops_met);
  out.energy = field_energy(input, out.frames, out.field, edge_weights(input, opt.weights));
  return out;
}

DesignResult design_field(const TriMesh& input, const DesignConstraints& cons, const DesignOptions& opt) {
  check_singularities(input, cons.singularities, opt.fill_holes);
  const PreparedDesign prepared(input, cons, opt);
  DesignResult res = design_field(prepared, cons.singularities, cons.loops);
  res.times.insert(res.times.begin(), prepared.times().begin(), prepared.times().end());
  return res;
}

}  // namespace qr
