#include "field/design.h"

#include <Eigen/CholmodSupport>
#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <set>

namespace qr {
namespace {
constexpr double two_pi = 2 * std::numbers::pi;
using HH = OpenMesh::HalfedgeHandle;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Directions are snapped to faces: a face constrained twice or a zero vector is an input error.
void check_constraints(const TriMesh& mesh, const DesignConstraints& c, bool fill_holes) {
  if (c.N < 1 || c.N > 12) throw InputError("N must be between 1 and 12 (got " + std::to_string(c.N) + ")");
  const int nv = static_cast<int>(mesh.n_vertices()), nf = static_cast<int>(mesh.n_faces());
  std::set<int> seen;
  for (const auto& s : c.singularities) {
    if (s.vertex < 0 || s.vertex >= nv) throw InputError("singularity on unknown vertex " + std::to_string(s.vertex));
    const auto v = mesh.vertex_handle(s.vertex);
    if (mesh.is_isolated(v)) throw InputError("singularity on isolated vertex " + std::to_string(s.vertex));
    if (mesh.is_boundary(v) && !fill_holes)
      throw InputError("singularity prescribed on border vertex " + std::to_string(s.vertex) +
                       " (border vertices are unconstrained; use fill-holes to constrain them)");
    if (!seen.insert(s.vertex).second) throw InputError("vertex " + std::to_string(s.vertex) + " has two singularities");
  }
  seen.clear();
  for (const auto& d : c.directions) {
    if (d.face < 0 || d.face >= nf) throw InputError("direction constraint on unknown face " + std::to_string(d.face));
    if (!seen.insert(d.face).second) throw InputError("face " + std::to_string(d.face) + " has two direction constraints");
    if (!(d.direction.norm() > 0) || !std::isfinite(d.direction.norm()))
      throw InputError("direction constraint on face " + std::to_string(d.face) + " has a zero or non-finite vector");
  }
  for (int v : c.remainder_vertices)
    if (v < 0 || v >= nv) throw InputError("unknown remainder vertex " + std::to_string(v));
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

struct Solution {
  std::vector<double> theta;
  std::vector<int> k;
  std::vector<StageTime> times;
};

// Terms added to (16), per face (empty = none): soft alignment a_f (theta_f - target_f)^2, and the
// Laplacian smoothing term l_f (sum of w kappa_d over the face's dual edges, outwards)^2 — the
// discrete Laplacian of the angle, which the paper adds near constrained directions (§5.2).
struct SoftTerms {
  std::vector<double> align_weight, align_target, laplacian_weight;
};

// Minimizes (16) over theta and the integer variables k with the two passes of Alg. 2.
// Each dual edge e contributes w_e (theta_g - theta_f + gamma q_e·k + b_e)^2.
Solution two_pass_solve(const TriMesh& mesh, const std::vector<double>& w, const std::vector<double>& b,
                        const std::vector<SparseIntVector>& q, int m, const std::vector<int>& variable_of_face,
                        int n_vars, const std::vector<double>& fixed_theta, const SoftTerms& soft, double gamma,
                        bool quiet) {
  const std::vector<double>& diag_weight = soft.align_weight;
  const std::vector<double>& diag_target = soft.align_target;
  Solution sol;
  auto t0 = Clock::now();
  using SpMat = Eigen::SparseMatrix<double>;
  // Residual per dual edge: A theta + gamma Q k + b, with fixed faces folded into b.
  std::vector<Eigen::Triplet<double>> at, qt;
  const int ne = static_cast<int>(mesh.n_edges());
  Eigen::VectorXd be = Eigen::VectorXd::Zero(ne), we = Eigen::VectorXd::Zero(ne);
  for (auto e : mesh.edges()) {
    if (mesh.is_boundary(e)) continue;
    const HH h = mesh.halfedge_handle(e, 0);
    const int f = mesh.face_handle(h).idx(), g = mesh.face_handle(mesh.opposite_halfedge_handle(h)).idx();
    const int vf = variable_of_face[f], vg = variable_of_face[g], i = e.idx();
    we[i] = w[i];
    be[i] = b[i] + (vg < 0 ? fixed_theta[g] : 0.0) - (vf < 0 ? fixed_theta[f] : 0.0);
    if (vg >= 0) at.emplace_back(i, vg, 1.0);
    if (vf >= 0) at.emplace_back(i, vf, -1.0);
    for (const auto& [j, cj] : q[i]) qt.emplace_back(i, j, gamma * cj);
  }
  SpMat A(ne, n_vars), Q(ne, m);
  A.setFromTriplets(at.begin(), at.end());
  Q.setFromTriplets(qt.begin(), qt.end());
  const SpMat AtW = A.transpose() * we.asDiagonal(), QtW = Q.transpose() * we.asDiagonal();
  SpMat L = AtW * A;
  SpMat B = AtW * Q;
  Eigen::MatrixXd D = Eigen::MatrixXd(QtW * Q);
  Eigen::VectorXd r_theta = -(AtW * be);
  Eigen::VectorXd r_k = -(QtW * be);
  if (!soft.laplacian_weight.empty()) {
    // Rows: sqrt(l_f) * sum over the face's dual edges of +-w_e (residual of e), outwards from f.
    std::vector<Eigen::Triplet<double>> st;
    int rows = 0;
    for (auto f : mesh.faces()) {
      const double lf = soft.laplacian_weight[f.idx()];
      if (!(lf > 0)) continue;
      for (auto h : mesh.fh_range(f))
        if (!mesh.is_boundary(mesh.edge_handle(h)))
          st.emplace_back(rows, mesh.edge_handle(h).idx(), std::sqrt(lf) * ((h.idx() & 1) ? -1.0 : 1.0) * w[mesh.edge_handle(h).idx()]);
      ++rows;
    }
    SpMat S(rows, ne);
    S.setFromTriplets(st.begin(), st.end());
    const SpMat SA = S * A, SQ = S * Q;
    const Eigen::VectorXd sb = S * be;
    L += SpMat(SA.transpose() * SA);
    B += SpMat(SA.transpose() * SQ);
    D += Eigen::MatrixXd(SQ.transpose() * SQ);
    r_theta -= SA.transpose() * sb;
    r_k -= SQ.transpose() * sb;
  }
  if (!diag_weight.empty()) {
    // Soft alignment: + sum_f a_f (theta_f - target_f)^2.
    std::vector<Eigen::Triplet<double>> dt;
    for (size_t f = 0; f < variable_of_face.size(); ++f)
      if (const int v = variable_of_face[f]; v >= 0 && diag_weight[f] > 0) {
        dt.emplace_back(v, v, diag_weight[f]);
        r_theta[v] += diag_weight[f] * diag_target[f];
      }
    SpMat Dg(n_vars, n_vars);
    Dg.setFromTriplets(dt.begin(), dt.end());
    L += Dg;
  }
  sol.times.push_back({"assemble", seconds_since(t0)});
  t0 = Clock::now();
  Eigen::CholmodSupernodalLLT<SpMat> chol;
  // AMD alone: CHOLMOD's default also tries METIS, which costs more than it saves on these
  // near-planar dual graphs.
  chol.cholmod().nmethods = 1;
  chol.cholmod().method[0].ordering = CHOLMOD_AMD;
  chol.cholmod().postorder = 1;
  if (n_vars > 0) {
    chol.compute(L);
    if (chol.info() != Eigen::Success) throw std::runtime_error("field design: the smoothness system is not positive definite");
  }
  sol.times.push_back({"factorize", seconds_since(t0)});
  t0 = Clock::now();
  Eigen::VectorXd k_relaxed = Eigen::VectorXd::Zero(m);
  if (m > 0) {
    // Pass 1 through the Schur complement S = D - B^T L^-1 B of the free period jumps.
    Eigen::MatrixXd S = D;
    const SpMat Bt = B.transpose();
    constexpr int block = 32;
    for (int j0 = 0; j0 < m; j0 += block) {
      const int nb = std::min(block, m - j0);
      const Eigen::MatrixXd X = n_vars > 0 ? Eigen::MatrixXd(chol.solve(Eigen::MatrixXd(B.middleCols(j0, nb))))
                                           : Eigen::MatrixXd::Zero(0, nb);
      S.middleCols(j0, nb) -= Bt * X;
      if (!quiet) std::fprintf(stderr, "\r[field] pass 1: %3d%%", 100 * (j0 + nb) / m);
    }
    if (!quiet) std::fprintf(stderr, "\n");
    const Eigen::VectorXd y = n_vars > 0 ? Eigen::VectorXd(chol.solve(r_theta)) : Eigen::VectorXd();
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
    const Eigen::VectorXd theta = chol.solve(Eigen::VectorXd(r_theta - B * k_round));
    for (size_t f = 0; f < variable_of_face.size(); ++f)
      if (variable_of_face[f] >= 0) sol.theta[f] = theta[variable_of_face[f]];
  }
  sol.times.push_back({"pass 2", seconds_since(t0)});
  return sol;
}

DesignResult design_on(const TriMesh& mesh, const DesignConstraints& cons, const DesignOptions& opt,
                       const std::vector<bool>& zipped, const std::vector<int>& target) {
  DesignResult res;
  const int N = cons.N;
  const double gamma = two_pi / N;
  auto t0 = Clock::now();
  res.frames = compute_frames(mesh);
  res.topology = compute_topology(mesh);
  const Frames& fr = res.frames;
  const Topology& topo = res.topology;
  const int nf = static_cast<int>(mesh.n_faces()), ne = static_cast<int>(mesh.n_edges());
  res.times.push_back({"frames", seconds_since(t0)});

  t0 = Clock::now();
  std::vector<int> delta(mesh.n_vertices(), 0);
  for (auto v : mesh.vertices())
    if (zipped[v.idx()]) delta[v.idx()] = target[v.idx()] - N * fr.base_index[v.idx()];
  res.zipping = zip_period_jumps(mesh, delta, zipped);
  const Zipping& z = res.zipping;
  res.times.push_back({"zipping", seconds_since(t0)});

  // Fixed faces: direction constraints, and one gauge face per component with nothing to hold it.
  std::vector<double> fixed_theta(nf, 0.0);
  std::vector<int> variable_of_face(nf, 0);
  std::vector<int> constrained_in(topo.components.size(), 0);
  std::vector<char> aligned(topo.components.size(), 0);
  for (const auto& d : cons.directions) {
    const Vec3 dir = d.direction - OpenMesh::dot(d.direction, fr.normal[d.face]) * fr.normal[d.face];
    if (!(dir.norm() > 1e-12 * d.direction.norm()))
      throw InputError("direction constraint on face " + std::to_string(d.face) + " is normal to the face");
    fixed_theta[d.face] = angle_in_face(fr, d.face, dir);
    variable_of_face[d.face] = -1;
    ++constrained_in[topo.face_component[d.face]];
  }
  if (!opt.align_weight.empty())
    for (int f = 0; f < nf; ++f)
      if (opt.align_weight[f] > 0) aligned[topo.face_component[f]] = 1;
  for (size_t c = 0; c < topo.components.size(); ++c)
    if (!constrained_in[c] && !aligned[c]) variable_of_face[topo.components[c].first_face] = -1;

  // Which representative each constrained face takes: from the reference field when there is one
  // (or when the constraints are too many to relax), else relaxed in pass 1 like a free period jump.
  std::vector<double> reference;
  if (!opt.reference_theta.empty()) reference = reference_in_gauge(mesh, fr, opt.reference_theta, z, N, topo);
  constexpr size_t max_relaxed = 256;
  const bool relax_reps = reference.empty() && cons.directions.size() <= max_relaxed;
  if (reference.empty() && !relax_reps) reference = reference_in_gauge(mesh, fr, std::vector<double>(nf, 0.0), z, N, topo);
  const int m_free = static_cast<int>(z.free_edges.size());
  int m = m_free;
  std::vector<int> rep_var(nf, -1);
  std::vector<char> first_seen(topo.components.size(), 0);
  for (const auto& d : cons.directions) {
    if (relax_reps) {
      char& seen = first_seen[topo.face_component[d.face]];
      if (seen) rep_var[d.face] = m++;  // the first constraint of a component holds the gauge
      seen = 1;
    } else {
      fixed_theta[d.face] += gamma * std::round((reference[d.face] - fixed_theta[d.face]) / gamma);
    }
  }
  int n_vars = 0;
  for (int f = 0; f < nf; ++f)
    if (variable_of_face[f] == 0) variable_of_face[f] = n_vars++;
    else variable_of_face[f] = -1;

  const std::vector<double> w = edge_weights(mesh, opt.weights);
  std::vector<double> b(ne, 0.0);
  std::vector<SparseIntVector> q(ne);
  for (auto e : mesh.edges()) {
    if (mesh.is_boundary(e)) continue;
    const HH h = mesh.halfedge_handle(e, 0);
    const int f = mesh.face_handle(h).idx(), g = mesh.face_handle(mesh.opposite_halfedge_handle(h)).idx();
    b[e.idx()] = fr.kappa0[e.idx()] + gamma * z.p0[e.idx()];
    q[e.idx()] = z.c[e.idx()];
    if (rep_var[g] >= 0) q[e.idx()].push_back({rep_var[g], 1});
    if (rep_var[f] >= 0) q[e.idx()].push_back({rep_var[f], -1});
  }
  std::vector<double> diag_target;
  if (!opt.align_weight.empty()) {
    if (reference.empty()) reference = reference_in_gauge(mesh, fr, opt.align_theta, z, N, topo);
    diag_target.resize(nf);
    for (int f = 0; f < nf; ++f)
      diag_target[f] = opt.align_theta[f] + gamma * std::round((reference[f] - opt.align_theta[f]) / gamma);
  }
  SoftTerms soft{opt.align_weight, diag_target, {}};
  if (opt.constraint_smoothing > 0 && !cons.directions.empty()) {
    // The Laplacian term on the faces within a few rings of a constrained direction.
    soft.laplacian_weight.assign(nf, 0.0);
    std::vector<int> ring;
    for (const auto& d : cons.directions) ring.push_back(d.face), soft.laplacian_weight[d.face] = opt.constraint_smoothing;
    for (int r = 0; r < opt.constraint_smoothing_rings; ++r) {
      std::vector<int> next;
      for (int f : ring)
        for (auto g : mesh.ff_range(mesh.face_handle(f)))
          if (soft.laplacian_weight[g.idx()] == 0) soft.laplacian_weight[g.idx()] = opt.constraint_smoothing, next.push_back(g.idx());
      ring = std::move(next);
    }
  }
  Solution sol = two_pass_solve(mesh, w, b, q, m, variable_of_face, n_vars, fixed_theta, soft, gamma, opt.quiet);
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
  res.energy = field_energy(mesh, fr, field, w);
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

DesignResult design_field(const TriMesh& input, const DesignConstraints& cons, const DesignOptions& opt) {
  check_constraints(input, cons, opt.fill_holes);
  const int N = cons.N;
  const Topology input_topo = compute_topology(input);
  const TriMesh filled = opt.fill_holes ? fill_holes_virtually(input, input_topo) : TriMesh();
  const TriMesh& mesh = opt.fill_holes ? filled : input;
  const int nv_in = static_cast<int>(input.n_vertices());

  std::vector<int> target(mesh.n_vertices(), 0);
  std::vector<bool> zipped(mesh.n_vertices(), false);
  for (auto v : mesh.vertices()) zipped[v.idx()] = !mesh.is_boundary(v) && !mesh.is_isolated(v) && v.idx() < nv_in;
  for (const auto& s : cons.singularities) target[s.vertex] = s.numerator;
  for (int v : cons.remainder_vertices) zipped[v] = false;

  // Poincaré–Hopf (Theorem 2.3) on every closed component that has no vertex to take the remainder.
  if (!opt.fill_holes) {
    std::vector<long> sum(input_topo.components.size(), 0);
    std::vector<char> has_remainder(input_topo.components.size(), 0);
    for (const auto& s : cons.singularities) sum[input_topo.vertex_component[s.vertex]] += s.numerator;
    for (int v : cons.remainder_vertices) has_remainder[input_topo.vertex_component[v]] = 1;
    for (size_t c = 0; c < input_topo.components.size(); ++c) {
      const auto& comp = input_topo.components[c];
      if (comp.borders > 0 || has_remainder[c] || sum[c] == static_cast<long>(N) * comp.euler) continue;
      throw InputError("prescribed singularity indices on component " + std::to_string(c) + " sum to " +
                       std::to_string(sum[c]) + "/" + std::to_string(N) + " but its Euler characteristic is " +
                       std::to_string(comp.euler) + " (needs " + std::to_string(N * comp.euler) + "/" +
                       std::to_string(N) + "); add singularities, or name a remainder vertex that may take the rest");
    }
  }
  DesignResult res = design_on(mesh, cons, opt, zipped, target);
  for (int v : cons.remainder_vertices)
    res.remainder_indices.push_back({v, vertex_index(mesh, res.frames, res.field, mesh.vertex_handle(v))});
  if (!opt.fill_holes) return res;

  // Back to the input mesh: the filled mesh's first faces, edges and vertices are the input's.
  for (size_t l = 0; l < input_topo.border_loops.size(); ++l)
    res.hole_indices.push_back(vertex_index(mesh, res.frames, res.field, mesh.vertex_handle(nv_in + static_cast<int>(l))));
  DesignResult out;
  out.frames = compute_frames(input);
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
  out.energy = field_energy(input, out.frames, out.field, edge_weights(input, opt.weights));
  return out;
}

}  // namespace qr
