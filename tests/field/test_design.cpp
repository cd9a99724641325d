// The field core's guarantees: Poincaré–Hopf, Theorem 2.1, Zipping's counts, and designed fields
// that have exactly the prescribed singularities, checked through the period jumps and,
// independently, by principal matching of the output angles alone.
#include <catch2/catch.hpp>

#include "field/design.h"
#include "tests/shapes.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <random>

using namespace qr;

namespace {
constexpr double two_pi = 2 * std::numbers::pi;

std::map<int, int> as_map(const std::vector<Singularity>& s) {
  std::map<int, int> m;
  for (const auto& x : s) m[x.vertex] = x.numerator;
  return m;
}

// Indices recomputed from the output vectors only (principal matching), ignoring the period jumps.
std::map<int, int> principal_singularities(const TriMesh& mesh, const Frames& frames, const DirectionField& field) {
  DirectionField pf{field.N, field.theta, principal_period_jumps(mesh, frames, field.theta, field.N)};
  return as_map(singularities(mesh, frames, pf));
}

int nearest_vertex(const TriMesh& mesh, const Vec3& p) {
  int best = 0;
  double d = 1e300;
  for (auto v : mesh.vertices())
    if (double dv = (mesh.point(v) - p).sqrnorm(); dv < d) d = dv, best = v.idx();
  return best;
}

// Laplacian smoothing: rounds the corners of generated polycubes so curvature spreads out.
TriMesh smoothed(TriMesh mesh, int iterations) {
  for (int it = 0; it < iterations; ++it) {
    std::vector<Vec3> next(mesh.n_vertices());
    for (auto v : mesh.vertices()) {
      Vec3 sum(0, 0, 0);
      int n = 0;
      for (auto w : mesh.vv_range(v)) sum += mesh.point(w), ++n;
      next[v.idx()] = 0.5 * mesh.point(v) + 0.5 * sum / n;
    }
    for (auto v : mesh.vertices()) mesh.set_point(v, next[v.idx()]);
  }
  return mesh;
}

DesignConstraints with_singularities(int N, const std::vector<int>& vertices, int numerator) {
  DesignConstraints c;
  c.N = N;
  for (int v : vertices) c.singularities.push_back({v, numerator});
  return c;
}

void require_exact_singularities(const TriMesh& mesh, const DesignResult& r, const DesignConstraints& c,
                                 bool check_principal = true) {
  std::map<int, int> want;
  for (const auto& s : c.singularities)
    if (s.numerator != 0) want[s.vertex] = s.numerator;
  CHECK(as_map(singularities(mesh, r.frames, r.field)) == want);
  if (check_principal) CHECK(principal_singularities(mesh, r.frames, r.field) == want);
}
}  // namespace

TEST_CASE("base-field indices sum to the Euler characteristic", "[frames]") {
  for (const TriMesh& mesh : {make_sphere(2), make_torus(24, 12, 1.0, 0.4), make_genus2(2), make_cube(3), make_uv_sphere(12, 8)}) {
    const Frames fr = compute_frames(mesh);
    const Topology topo = compute_topology(mesh);
    int sum = 0;
    for (auto v : mesh.vertices()) sum += fr.base_index[v.idx()];
    CHECK(sum == topo.components[0].euler);
    double defect = 0;
    for (double a : fr.angle_defect) defect += a;
    CHECK(defect == Approx(two_pi * topo.components[0].euler).margin(1e-9));
  }
}

TEST_CASE("topology and homology basis sizes", "[topology]") {
  struct Case { TriMesh mesh; int chi, genus, borders; };
  std::vector<Case> cases;
  cases.push_back({make_sphere(1), 2, 0, 0});
  cases.push_back({make_torus(20, 10, 1.0, 0.3), 0, 1, 0});
  cases.push_back({make_genus2(2), -2, 2, 0});
  cases.push_back({make_disk_with_holes(3, 3), -2, 0, 4});
  cases.push_back({make_cylinder(12, 4, 1.0, 2.0), 0, 0, 2});
  for (const auto& c : cases) {
    const Topology t = compute_topology(c.mesh);
    REQUIRE(t.components.size() == 1);
    CHECK(t.components[0].euler == c.chi);
    CHECK(t.components[0].genus == c.genus);
    CHECK(t.components[0].borders == c.borders);
    const HomologyBasis h = homology_basis(c.mesh, t);
    CHECK(static_cast<int>(h.generators.size()) == 2 * c.genus);
    CHECK(static_cast<int>(h.border_rings.size()) == std::max(0, c.borders - 1));
    // Every basis cycle is a closed walk of the dual graph.
    auto closed = [&](const DualCycle& cyc) {
      for (size_t i = 0; i < cyc.halfedges.size(); ++i) {
        auto h0 = cyc.halfedges[i], h1 = cyc.halfedges[(i + 1) % cyc.halfedges.size()];
        if (c.mesh.face_handle(c.mesh.opposite_halfedge_handle(h0)) != c.mesh.face_handle(h1)) return false;
      }
      return !cyc.halfedges.empty();
    };
    for (const auto& g : h.generators) CHECK(closed(g));
    for (const auto& g : h.border_rings) CHECK(closed(g));
  }
}

TEST_CASE("turning number of a vertex cycle is its index minus one (eq. 8, 10, 11)", "[field]") {
  // A random field: every vertex cycle obeys T(∂v*) = I(v) - 1 for whatever the period jumps are.
  const TriMesh mesh = make_torus(16, 8, 1.0, 0.4);
  const Frames fr = compute_frames(mesh);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-3, 3);
  std::uniform_int_distribution<int> jump(-2, 2);
  for (int N : {1, 2, 4, 6}) {
    DirectionField f{N, std::vector<double>(mesh.n_faces()), std::vector<int>(mesh.n_edges())};
    for (auto& t : f.theta) t = angle(rng);
    for (auto& p : f.period_jump) p = jump(rng);
    for (auto v : mesh.vertices())
      REQUIRE(turning_number(mesh, fr, f, vertex_cycle(mesh, v)) == vertex_index(mesh, fr, f, v) - N);
  }
}

TEST_CASE("Theorem 2.1 on random sub-regions: T(dS) = sum of indices inside - chi(S)", "[field]") {
  // Regions are vertex balls (unions of dual cells) of a random field; their boundary is walked
  // as dual cycles and its turning number compared with the indices enclosed.
  const TriMesh mesh = make_sphere(3);
  const Frames fr = compute_frames(mesh);
  std::mt19937 rng(3);
  const int N = 4;
  DirectionField f{N, std::vector<double>(mesh.n_faces()), {}};
  for (auto& t : f.theta) t = std::uniform_real_distribution<double>(-3, 3)(rng);
  f.period_jump = principal_period_jumps(mesh, fr, f.theta, N);
  int tested = 0;
  for (int trial = 0; trial < 30; ++trial) {
    const int seed = std::uniform_int_distribution<int>(0, static_cast<int>(mesh.n_vertices()) - 1)(rng);
    const int radius = 1 + trial % 4;
    std::vector<char> in(mesh.n_vertices(), 0);
    std::vector<int> ring{seed};
    in[seed] = 1;
    for (int r = 0; r < radius; ++r) {
      std::vector<int> next;
      for (int v : ring)
        for (auto w : mesh.vv_range(mesh.vertex_handle(v)))
          if (!in[w.idx()]) in[w.idx()] = 1, next.push_back(w.idx());
      ring = next;
    }
    // Boundary crossings: halfedges x -> u with u inside and x outside, oriented as in ∂u*.
    std::map<int, OpenMesh::HalfedgeHandle> from_face;
    bool simple = true;
    for (auto h : mesh.halfedges())
      if (in[mesh.to_vertex_handle(h).idx()] && !in[mesh.from_vertex_handle(h).idx()])
        simple &= from_face.emplace(mesh.face_handle(h).idx(), h).second;
    if (!simple) continue;
    int total = 0;
    std::map<int, bool> used;
    for (const auto& [face, h0] : from_face) {
      if (used[face]) continue;
      DualCycle cyc;
      for (auto h = h0; !used[mesh.face_handle(h).idx()];) {
        used[mesh.face_handle(h).idx()] = true;
        cyc.halfedges.push_back(h);
        h = from_face.at(mesh.face_handle(mesh.opposite_halfedge_handle(h)).idx());
      }
      total += turning_number(mesh, fr, f, cyc);
    }
    // chi of the union of dual cells: |U| - (edges touching U) + (faces touching U).
    int nu = 0, ne = 0, nf = 0, index_sum = 0;
    for (auto v : mesh.vertices())
      if (in[v.idx()]) ++nu, index_sum += vertex_index(mesh, fr, f, v);
    for (auto e : mesh.edges()) {
      auto h = mesh.halfedge_handle(e, 0);
      ne += in[mesh.to_vertex_handle(h).idx()] || in[mesh.from_vertex_handle(h).idx()];
    }
    for (auto fh : mesh.faces()) {
      bool touch = false;
      for (auto v : mesh.fv_range(fh)) touch |= in[v.idx()];
      nf += touch;
    }
    CHECK(total == index_sum - N * (nu - ne + nf));
    ++tested;
  }
  CHECK(tested >= 10);
}

TEST_CASE("Zipping frees 2g + b - 1 edges and leaves one remainder vertex per closed component", "[zipping]") {
  struct Case { TriMesh mesh; int free_edges, last; };
  std::vector<Case> cases;
  cases.push_back({make_sphere(2), 0, 1});
  cases.push_back({make_torus(20, 10, 1.0, 0.3), 2, 1});
  cases.push_back({make_genus2(2), 4, 1});
  cases.push_back({make_disk_with_holes(3, 3), 3, 0});
  for (const auto& c : cases) {
    std::vector<bool> zipped(c.mesh.n_vertices());
    for (auto v : c.mesh.vertices()) zipped[v.idx()] = !c.mesh.is_boundary(v);
    const Zipping z = zip_period_jumps(c.mesh, std::vector<int>(c.mesh.n_vertices(), 0), zipped);
    CHECK(static_cast<int>(z.free_edges.size()) == c.free_edges);
    CHECK(static_cast<int>(z.last_vertex.size()) == c.last);
  }
}

TEST_CASE("cube with 8 x +1/4 at its corners", "[design]") {
  const TriMesh mesh = make_cube(6);
  std::vector<int> corners;
  for (double x : {-0.5, 0.5})
    for (double y : {-0.5, 0.5})
      for (double z : {-0.5, 0.5}) corners.push_back(nearest_vertex(mesh, Vec3(x, y, z)));
  const auto c = with_singularities(4, corners, 1);
  for (auto weights : {EdgeWeights::uniform, EdgeWeights::geometric}) {
    DesignOptions opt;
    opt.weights = weights;
    const DesignResult r = design_field(mesh, c, opt);
    require_exact_singularities(mesh, r, c);
    // The natural cube field is aligned with the edges: almost no energy away from the corners.
    CHECK(r.energy < 1.0);
  }
}

TEST_CASE("spheres: 2 x +1 at the poles, 4 x +1/2, and every N", "[design]") {
  SECTION("latitude-longitude sphere with +1 at both poles (whole-number indices)") {
    const TriMesh mesh = make_uv_sphere(24, 12);
    const int north = nearest_vertex(mesh, Vec3(0, 0, 1)), south = nearest_vertex(mesh, Vec3(0, 0, -1));
    const auto c = with_singularities(4, {north, south}, 4);
    const DesignResult r = design_field(mesh, c);
    require_exact_singularities(mesh, r, c);  // valence 24 poles: principal matching sees +1
  }
  SECTION("icosphere with 4 x +1/2") {
    const TriMesh mesh = make_sphere(3);
    const auto c = with_singularities(4, spread_vertices(mesh, 4), 2);
    require_exact_singularities(mesh, design_field(mesh, c), c, false);
  }
  SECTION("N = 1, 2, 3, 4, 6 with indices 1/N spread over the sphere") {
    const TriMesh mesh = make_sphere(3);
    for (int N : {1, 2, 3, 4, 6}) {
      const auto c = with_singularities(N, spread_vertices(mesh, 2 * N), 1);
      const DesignResult r = design_field(mesh, c);
      require_exact_singularities(mesh, r, c, N >= 3);
      int sum = 0;
      for (const auto& s : singularities(mesh, r.frames, r.field)) sum += s.numerator;
      CHECK(sum == 2 * N);  // Poincaré–Hopf
    }
  }
}

TEST_CASE("torus needs no singularity; genus 2 takes 2 x -1 or 8 x -1/4", "[design]") {
  SECTION("torus") {
    const TriMesh mesh = make_torus(32, 16, 1.0, 0.4);
    DesignConstraints c;
    const DesignResult r = design_field(mesh, c);
    require_exact_singularities(mesh, r, c);
    CHECK(r.zipping.free_edges.size() == 2);
    // No field is smoother than the one along the parallels and meridians, up to discretization.
    DirectionField parallels{4, std::vector<double>(mesh.n_faces()), {}};
    for (auto f : mesh.faces()) {
      const Vec3 c = mesh.calc_face_centroid(f);
      parallels.theta[f.idx()] = angle_in_face(r.frames, f.idx(), Vec3(-c[1], c[0], 0));
    }
    parallels.period_jump = principal_period_jumps(mesh, r.frames, parallels.theta, 4);
    const double reference = field_energy(mesh, r.frames, parallels, edge_weights(mesh, EdgeWeights::geometric));
    CHECK(r.energy <= reference * 1.001);
    CHECK(r.energy >= reference * 0.5);
  }
  const TriMesh mesh = smoothed(make_genus2(3), 30);
  SECTION("2 x -1") {
    const auto c = with_singularities(4, spread_vertices(mesh, 2), -4);
    require_exact_singularities(mesh, design_field(mesh, c), c, false);
  }
  SECTION("8 x -1/4") {
    const auto c = with_singularities(4, spread_vertices(mesh, 8), -1);
    require_exact_singularities(mesh, design_field(mesh, c), c);
  }
}

TEST_CASE("turning numbers of the generators can be prescribed (Alg. 2)", "[design]") {
  const TriMesh mesh = make_torus(32, 16, 1.0, 0.4);
  const HomologyBasis basis = homology_basis(mesh, compute_topology(mesh));
  REQUIRE(basis.generators.size() == 2);
  const DesignResult free_design = design_field(mesh, DesignConstraints{});
  // A quarter turn along one generator and a whole turn along the other, with no singularity:
  // a field exists (Theorem 2.2), and it is less smooth than the free one.
  DesignConstraints c;
  c.loops = {{basis.generators[0], 1}, {basis.generators[1], -4}};
  const DesignResult r = design_field(mesh, c);
  require_exact_singularities(mesh, r, c);
  REQUIRE(r.loops_met == std::vector<bool>{true, true});
  CHECK(turning_number(mesh, r.frames, r.field, basis.generators[0]) == 1);
  CHECK(turning_number(mesh, r.frames, r.field, basis.generators[1]) == -4);
  CHECK(r.energy > free_design.energy);
  // Prescribing the free design's own turning numbers gives the free design back.
  DesignConstraints same;
  for (const auto& g : basis.generators) same.loops.push_back({g, turning_number(mesh, free_design.frames, free_design.field, g)});
  CHECK(design_field(mesh, same).energy == Approx(free_design.energy).epsilon(1e-9));
  // A vertex's cycle has the turning number its index fixes (-N + N I(v), eq. 12): another value is an error.
  DesignConstraints wrong;
  wrong.loops = {{vertex_cycle(mesh, mesh.vertex_handle(0)), 1}};
  CHECK_THROWS_AS(design_field(mesh, wrong), InputError);
  wrong.loops[0].turning = turning_number(mesh, free_design.frames, free_design.field, wrong.loops[0].cycle);
  CHECK(design_field(mesh, wrong).loops_met == std::vector<bool>{true});
  // Whole turns (mod 4) on both generators: the design picks whole numbers (the smoothest, so
  // smoother than the quarter turn above), with no singularity.
  DesignConstraints whole;
  whole.loops = {{basis.generators[0], 0, 4}, {basis.generators[1], 0, 4}};
  const DesignResult w = design_field(mesh, whole);
  require_exact_singularities(mesh, w, whole);
  for (const auto& g : basis.generators) CHECK(turning_number(mesh, w.frames, w.field, g) % 4 == 0);
  CHECK(w.energy < r.energy);
}

TEST_CASE("direction constraints hold exactly and do not add singularities", "[design]") {
  const TriMesh mesh = make_torus(32, 16, 1.0, 0.4);
  DesignConstraints c;
  std::mt19937 rng(11);
  for (int i = 0; i < 5; ++i) {
    const int f = std::uniform_int_distribution<int>(0, static_cast<int>(mesh.n_faces()) - 1)(rng);
    c.directions.push_back({f, Vec3(std::cos(i), std::sin(i), 0.3 * i)});
  }
  const DesignResult r = design_field(mesh, c);
  require_exact_singularities(mesh, r, c, false);
  for (const auto& d : c.directions) {
    const Vec3 n = r.frames.normal[d.face];
    const Vec3 proj = d.direction - OpenMesh::dot(d.direction, n) * n;
    const double want = angle_in_face(r.frames, d.face, proj);
    const double diff = std::remainder(r.field.theta[d.face] - want, two_pi / 4);
    CHECK(std::abs(diff) < 1e-9);
  }
}

TEST_CASE("borders: unconstrained by default, constrained with fill-holes", "[design]") {
  const TriMesh mesh = make_disk_with_holes(4, 2);
  DesignConstraints c;
  c.directions.push_back({0, Vec3(1, 0, 0)});
  const DesignResult r = design_field(mesh, c);
  CHECK(singularities(mesh, r.frames, r.field).empty());  // no interior singularity appears
  DesignOptions opt;
  opt.fill_holes = true;
  const DesignResult rf = design_field(mesh, c, opt);
  CHECK(rf.field.theta.size() == mesh.n_faces());
  CHECK(singularities(mesh, rf.frames, rf.field).empty());
  CHECK(rf.hole_indices.size() == 3);
  // The constant field of the plane is the smoothest: the direction holds everywhere.
  for (auto f : mesh.faces()) {
    const Vec3 d = direction_in_face(r.frames, f.idx(), r.field.theta[f.idx()]);
    CHECK(std::abs(std::remainder(std::atan2(d[1], d[0]), two_pi / 4)) < 1e-6);
  }
}

TEST_CASE("inconsistent constraints are refused with a clear message", "[design]") {
  const TriMesh sphere = make_sphere(2);
  SECTION("indices not summing to chi") {
    const auto c = with_singularities(4, {0, 5, 9}, 1);
    REQUIRE_THROWS_WITH(design_field(sphere, c), Catch::Contains("sum to 3/4") && Catch::Contains("Euler characteristic is 2"));
    auto with_remainder = c;
    with_remainder.remainder_vertices = {40};
    const DesignResult r = design_field(sphere, with_remainder);
    REQUIRE(r.remainder_indices.size() == 1);
    CHECK(r.remainder_indices[0].numerator == 5);
    auto s = as_map(singularities(sphere, r.frames, r.field));
    CHECK(s.size() == 4);
    CHECK(s[40] == 5);
  }
  SECTION("a singularity on a border vertex") {
    const TriMesh grid = make_grid(4, 4, 1, 1);
    REQUIRE_THROWS_WITH(design_field(grid, with_singularities(4, {0}, 1)), Catch::Contains("border vertex 0"));
  }
  SECTION("a face constrained twice, an unknown vertex, a zero direction") {
    DesignConstraints c = with_singularities(4, spread_vertices(sphere, 8), 1);
    c.directions = {{3, Vec3(1, 0, 0)}, {3, Vec3(0, 1, 0)}};
    REQUIRE_THROWS_WITH(design_field(sphere, c), Catch::Contains("face 3 has two direction constraints"));
    c.directions = {{3, Vec3(0, 0, 0)}};
    REQUIRE_THROWS_WITH(design_field(sphere, c), Catch::Contains("zero"));
    c.directions.clear();
    c.singularities.push_back({100000, 1});
    REQUIRE_THROWS_WITH(design_field(sphere, c), Catch::Contains("unknown vertex 100000"));
  }
}

TEST_CASE("real meshes from data/: exactly the prescribed singularities", "[design][data]") {
  // Closed meshes get 4|chi| singularities of index sign(chi)/4 spread over the surface; meshes
  // with borders get none (their border vertices take what the topology needs).
  for (const char* name : {"spot_lowres", "bunny_closed_lowres", "decimated_knight", "torus", "eight",
                           "rocker_arm_1250", "nefertiti_disk", "hand_lowres_open", "chipped_torus", "anchor"}) {
    INFO(name);
    const TriMesh mesh = load_mesh(std::string(QR_DATA_DIR) + "/" + name + ".obj");
    const Topology topo = compute_topology(mesh);
    REQUIRE(topo.components.size() == 1);
    const int chi = topo.components[0].euler;
    DesignConstraints c;
    if (topo.components[0].borders == 0 && chi != 0) c = with_singularities(4, spread_vertices(mesh, 4 * std::abs(chi)), chi > 0 ? 1 : -1);
    if (topo.components[0].borders > 0) c.directions.push_back({0, Vec3(1, 0, 0)});
    const DesignResult r = design_field(mesh, c);
    require_exact_singularities(mesh, r, c, false);
    // Principal matching of the output angles sees the same indices wherever the field turns by
    // less than pi/N per dual edge; coarse real meshes have cone tips (angle defect > 2 rad on
    // 3 edges) where no field can, and there it reads the defect as a singularity.
    std::map<int, int> want;
    for (const auto& s : c.singularities) want[s.vertex] = s.numerator;
    int invisible = 0;
    for (const auto& [v, k] : principal_singularities(mesh, r.frames, r.field)) {
      if (want.count(v) && want[v] == k) continue;
      double max_turn = 0;
      for (auto h : mesh.vih_range(mesh.vertex_handle(v))) max_turn = std::max(max_turn, std::abs(field_curvature(mesh, r.frames, r.field, h)));
      CHECK(max_turn >= std::numbers::pi / 4 - 1e-9);
      ++invisible;
    }
    WARN(name << ": " << invisible << " vertices where principal matching cannot see the field's index");
    int sum = 0;
    for (auto v : mesh.vertices()) sum += vertex_index(mesh, r.frames, r.field, v) * !mesh.is_boundary(v);
    if (topo.components[0].borders == 0) CHECK(sum == 4 * chi);
  }
}

TEST_CASE("the Laplacian smoothing term near constraints keeps every guarantee and smooths there", "[design]") {
  const TriMesh mesh = make_torus(32, 16, 1.0, 0.4);
  DesignConstraints c;
  c.directions = {{10, Vec3(1, 0, 0)}, {700, Vec3(0, 0, 1)}, {900, Vec3(1, 1, 0)}};
  DesignOptions plain, smooth;
  smooth.constraint_smoothing = 10;
  const DesignResult a = design_field(mesh, c, plain), b = design_field(mesh, c, smooth);
  require_exact_singularities(mesh, b, c, false);
  // (Laplacian of theta)^2 on the constrained faces. The minimizer of
  // (16) alone is discrete-harmonic (zero Laplacian) at every free face, so all of it sits on the
  // constrained faces as a cone; the term spreads that turn over the rings around them.
  auto laplacian_near = [&](const DesignResult& r) {
    const auto w = edge_weights(mesh, EdgeWeights::geometric);
    double sum = 0;
    for (const auto& d : c.directions) {
      double div = 0;
      for (auto h : mesh.fh_range(mesh.face_handle(d.face)))
        div += w[mesh.edge_handle(h).idx()] * field_curvature(mesh, r.frames, r.field, h);
      sum += div * div;
    }
    return sum;
  };
  CHECK(laplacian_near(b) < laplacian_near(a));
  CHECK(b.energy >= a.energy * (1 - 1e-9));  // (16) alone is minimal without the extra term
  for (const auto& d : c.directions) {
    const Vec3 n = b.frames.normal[d.face];
    const double want = angle_in_face(b.frames, d.face, d.direction - OpenMesh::dot(d.direction, n) * n);
    CHECK(std::abs(std::remainder(b.field.theta[d.face] - want, two_pi / 4)) < 1e-9);
  }
}

TEST_CASE("a prepared design gives design_field's result for every singularity set", "[design]") {
  const TriMesh mesh = make_cube(6);
  std::vector<int> corners;
  for (double x : {-0.5, 0.5})
    for (double y : {-0.5, 0.5})
      for (double z : {-0.5, 0.5}) corners.push_back(nearest_vertex(mesh, Vec3(x, y, z)));
  const auto eight = with_singularities(4, corners, 1);
  // Four +1/2 on alternate corners: a different Zipping on the same matrix.
  const auto four = with_singularities(4, {corners[0], corners[3], corners[5], corners[6]}, 2);
  DesignOptions opt;
  opt.constraint_smoothing = 5;
  opt.align_theta.assign(mesh.n_faces(), 0.3);
  opt.align_weight.assign(mesh.n_faces(), 0.01);
  DesignConstraints base;
  for (int f : {3, 100}) {  // along an edge of the face
    const auto h = mesh.halfedge_handle(mesh.face_handle(f));
    base.directions.push_back({f, mesh.point(mesh.to_vertex_handle(h)) - mesh.point(mesh.from_vertex_handle(h))});
  }
  const PreparedDesign prepared(mesh, base, opt);
  for (const auto* set : {&eight, &four, &eight}) {
    DesignConstraints c = base;
    c.singularities = set->singularities;
    const DesignResult once = design_field(mesh, c, opt), reused = design_field(prepared, set->singularities);
    CHECK(reused.field.theta == once.field.theta);
    CHECK(reused.field.period_jump == once.field.period_jump);
    CHECK(reused.energy == once.energy);
    require_exact_singularities(mesh, reused, c, false);
  }
  // Remainder vertices per call: the same as preparing with them, and they take what is left.
  {
    DesignConstraints c = base;
    c.singularities.assign(eight.singularities.begin(), eight.singularities.begin() + 6);
    c.remainder_vertices = {corners[6], corners[7]};
    const DesignResult once = design_field(mesh, c, opt);
    const DesignResult reused = design_field(prepared, c.singularities, {}, c.remainder_vertices);
    CHECK(reused.field.theta == once.field.theta);
    CHECK(reused.field.period_jump == once.field.period_jump);
    REQUIRE(reused.remainder_indices.size() == 2);
    CHECK(reused.remainder_indices[0].numerator + reused.remainder_indices[1].numerator == 2);
    CHECK_THROWS_AS(design_field(prepared, c.singularities, {}, {static_cast<int>(mesh.n_vertices())}), InputError);
  }
  // Inconsistent sets are refused per call, the prepared design stays usable.
  CHECK_THROWS_AS(design_field(prepared, {{corners[0], 1}}), InputError);
  CHECK(design_field(prepared, eight.singularities).field.theta == design_field(prepared, eight.singularities).field.theta);
}
