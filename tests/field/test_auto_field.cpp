// Automatic fields: singularities found on generated and real meshes, features followed, the
// final field having exactly the reported set (checked again by principal matching of the output
// angles alone), and the user's edits on top.
#include <catch2/catch.hpp>

#include "field/auto_field.h"
#include "field/conditioning.h"
#include "field/curvature.h"
#include "field/report.h"
#include "field/smooth_field.h"
#include "tests/shapes.h"

#include <algorithm>
#include <map>
#include <numbers>
#include <set>
#include <string>

using namespace qr;

namespace {

std::map<int, int> as_map(const std::vector<Singularity>& list) {
  std::map<int, int> m;
  for (const auto& s : list) m[s.vertex] = s.numerator;
  return m;
}

std::map<int, int> reported(const AutoFieldResult& r) {
  std::map<int, int> m;
  for (const auto& s : r.singularities) m[s.singularity.vertex] = s.singularity.numerator;
  return m;
}

// The final field's singularities by principal matching of its angles only, and by its period jumps.
void require_exactly_reported(const TriMesh& mesh, const AutoFieldResult& r) {
  const DirectionField& field = r.design.field;
  const DirectionField principal{field.N, field.theta, principal_period_jumps(mesh, r.design.frames, field.theta, field.N)};
  REQUIRE(as_map(singularities(mesh, r.design.frames, principal)) == reported(r));
  REQUIRE(as_map(singularities(mesh, r.design.frames, field)) == reported(r));
  REQUIRE(r.stats.principal_matches);
}

int index_sum(const AutoFieldResult& r) {
  int sum = 0;
  for (const auto& s : r.singularities) sum += s.singularity.numerator;
  return sum;
}

// The quad edge length h for about `quads` quads (as the remesher's edge_length_for_quads).
double quad_size(const TriMesh& mesh, int quads) {
  double area = 0;
  for (auto f : mesh.faces()) area += mesh.calc_face_area(f);
  return std::sqrt(area / quads);
}

// Options at the scale of `quads` quads with the mesh's own connection (no curvature spread), as
// quadremesh runs the automatic field.
AutoFieldOptions at_quads(const TriMesh& mesh, int quads) {
  AutoFieldOptions options;
  options.target_edge_length = quad_size(mesh, quads);
  options.curvature_spread = 0;
  return options;
}

bool is_corner(const Vec3& p) {
  return std::abs(std::abs(p[0]) - 0.5) < 1e-9 && std::abs(std::abs(p[1]) - 0.5) < 1e-9 && std::abs(std::abs(p[2]) - 0.5) < 1e-9;
}

}  // namespace

TEST_CASE("auto field: a cube gets 8 x +1/4 at its corners, aligned with its edges") {
  const TriMesh mesh = make_cube(6);
  const AutoFieldResult r = auto_field(mesh, AutoFieldOptions{});
  REQUIRE(r.singularities.size() == 8);
  for (const auto& s : r.singularities) {
    CHECK(s.singularity.numerator == 1);
    CHECK(s.origin == SingularityOrigin::automatic);
    CHECK(is_corner(mesh.point(mesh.vertex_handle(s.singularity.vertex))));
  }
  CHECK(r.stats.feature_edges == 12 * 6);
  CHECK(r.features.conflicts.empty());
  CHECK(r.stats.aligned_fraction == 1.0);
  require_exactly_reported(mesh, r);
}

TEST_CASE("auto field: a torus and a sphere") {
  SECTION("torus: no singularity") {
    const TriMesh mesh = make_torus(48, 24, 2, 0.7);
    const AutoFieldResult r = auto_field(mesh, AutoFieldOptions{});
    CHECK(r.stats.feature_edges == 0);
    CHECK(r.singularities.empty());
    require_exactly_reported(mesh, r);
  }
  SECTION("sphere: nothing to align to, the smoothest field's 8 x +1/4") {
    const TriMesh mesh = make_sphere(3);
    const AutoFieldResult r = auto_field(mesh, AutoFieldOptions{});
    CHECK(r.stats.smooth_eigenvector);
    REQUIRE(r.singularities.size() == 8);
    for (const auto& s : r.singularities) CHECK(s.singularity.numerator == 1);
    require_exactly_reported(mesh, r);
  }
}

TEST_CASE("auto field: CAD parts follow their feature edges") {
  for (const char* name : {"fandisk.obj", "cube_meshed.obj", "joint.obj"}) {
    INFO(name);
    const TriMesh mesh = load_mesh(std::string(QR_DATA_DIR) + "/" + name);
    const AutoFieldResult r = auto_field(mesh, AutoFieldOptions{});
    CHECK(r.stats.feature_edges > 0);
    // Every feature edge not released at a reported conflict is followed within 1 degree.
    CHECK(r.stats.aligned_fraction_unreleased == 1.0);
    CHECK(r.stats.max_feature_deviation_deg <= 1.0);
    CHECK(index_sum(r) == 4 * r.design.topology.components[0].euler);
    require_exactly_reported(mesh, r);
  }
}

TEST_CASE("auto field: feature corners that a cross field cannot follow are reported") {
  // A roof over [-1, 1]^2, z = |x - y| / 2: its ridge (dihedral angle 70.5 degrees) runs along the
  // diagonal and meets the border at (-1, -1) and (1, 1) about 51 degrees from each border edge.
  const int n = 8;
  std::vector<Vec3> points;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const double x = -1 + 2.0 * i / n, y = -1 + 2.0 * j / n;
      points.push_back({x, y, std::abs(x - y) / 2});
    }
  std::vector<std::array<int, 3>> triangles;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {  // split along the diagonal direction, so the ridge is made of edges
      const int a = j * (n + 1) + i, b = a + 1, c = a + n + 2, d = a + n + 1;
      triangles.push_back({a, b, c});
      triangles.push_back({a, c, d});
    }
  const TriMesh mesh = mesh_from_triangles(points, triangles);
  const Features features = detect_features(mesh, 4);
  std::set<int> corner_vertices;
  for (const auto& c : features.conflicts) {
    if (c.kind != FeatureConflict::corner) continue;
    corner_vertices.insert(c.vertex);
    CHECK(!mesh.is_boundary(mesh.edge_handle(c.released_edge)));  // the ridge gives way, not the border
  }
  CHECK(corner_vertices == std::set<int>{0, (n + 1) * (n + 1) - 1});
  const AutoFieldResult r = auto_field(mesh, AutoFieldOptions{});
  CHECK(r.stats.aligned_fraction < 1.0);
  CHECK(r.stats.aligned_fraction_unreleased == 1.0);
}

TEST_CASE("border corners: a constant field on a rectangle has +1/4 at its four corners") {
  const TriMesh mesh = make_grid(6, 4, 3, 2);
  DesignConstraints constraints;
  constraints.directions.push_back({0, Vec3(1, 0, 0)});
  const DesignResult d = design_field(mesh, constraints);
  std::set<int> at;
  for (const Singularity& c : border_corners(mesh, d.frames, d.field)) {
    CHECK(c.numerator == 1);
    const Vec3 p = mesh.point(mesh.vertex_handle(c.vertex));
    CHECK(((p[0] == 0 || p[0] == 3) && (p[1] == 0 || p[1] == 2)));
    at.insert(c.vertex);
  }
  CHECK(at.size() == 4);
}

TEST_CASE("auto field: a border that turns by 45 degrees is followed on both sides") {
  // A flat 45-degree wedge: its two straight border edges meet at 45 degrees at the apex. A border
  // vertex carries no index, so the field turns across its fan and follows both.
  std::vector<Vec3> points{{0, 0, 0}};
  std::vector<std::array<int, 3>> triangles;
  const int n = 6;
  for (int i = 0; i <= n; ++i) {
    const double a = std::numbers::pi / 4 * i / n;
    points.push_back({std::cos(a), std::sin(a), 0});
  }
  for (int i = 0; i < n; ++i) triangles.push_back({0, i + 1, i + 2});
  const TriMesh mesh = mesh_from_triangles(points, triangles);
  const Features features = detect_features(mesh, 4);
  CHECK(std::none_of(features.conflicts.begin(), features.conflicts.end(),
                     [](const FeatureConflict& c) { return c.kind == FeatureConflict::corner; }));
  // No edge is released at a corner (an end face of the arc holds a side and a chord, 94 degrees
  // apart, and follows one of them: a face conflict).
  CHECK(std::none_of(features.released.begin(), features.released.end(), [](char r) { return r != 0; }));
  const AutoFieldResult r = auto_field(mesh, AutoFieldOptions{});
  CHECK(r.stats.aligned_fraction_unreleased == 1.0);
  CHECK(r.stats.max_feature_deviation_deg <= 1.0);
}

TEST_CASE("auto field: principal curvature directions of a cylinder") {
  const TriMesh mesh = make_cylinder(32, 8, 1, 2);
  const Frames fr = compute_frames(mesh);
  const PrincipalCurvature pc = principal_curvature(mesh, fr, 2);
  for (auto f : mesh.faces()) {
    // One principal direction is the axis (z); the anisotropy is about 1 / radius.
    const Vec3 d = direction_in_face(fr, f.idx(), pc.angle_max[f.idx()]);
    CHECK(std::min(std::abs(d[2]), std::sqrt(1 - d[2] * d[2])) < 0.1);
    CHECK(std::abs(pc.k1[f.idx()] - pc.k2[f.idx()]) == Approx(1.0).epsilon(0.1));
  }
}

TEST_CASE("auto field: the global solve reproduces a parallel field on a flat grid") {
  const TriMesh mesh = make_grid(8, 8, 1, 1);
  const Frames fr = compute_frames(mesh);
  std::vector<double> angle(mesh.n_faces()), weight(mesh.n_faces(), 1.0);
  for (auto f : mesh.faces()) angle[f.idx()] = angle_in_face(fr, f.idx(), Vec3(1, 0.3, 0));
  const SmoothField s = smooth_field(mesh, fr, SmoothFieldInput{4, angle, weight, 1.0, {}, EdgeWeights::geometric});
  for (auto f : mesh.faces()) CHECK(std::abs(wrap_angle(4 * (s.theta[f.idx()] - angle[f.idx()]))) < 1e-9);
}

TEST_CASE("auto field: editing the automatic choice") {
  const TriMesh mesh = make_cube(6);
  const AutoFieldResult base = auto_field(mesh, AutoFieldOptions{});
  REQUIRE(base.singularities.size() == 8);
  const int corner = base.singularities[0].singularity.vertex;
  // An interior vertex of a side, far from the corners.
  int centre = -1;
  for (auto v : mesh.vertices())
    if (const Vec3 p = mesh.point(v); std::abs(p[2] - 0.5) < 1e-9 && std::abs(p[0]) < 1e-9 && std::abs(p[1]) < 1e-9) centre = v.idx();
  REQUIRE(centre >= 0);

  SECTION("add a +1/4, -1/4 pair on a side") {
    int N = 4;
    const int other = centre + 2;  // two vertices along the same side row
    const std::string json = R"({"auto": true, "add": [{"vertex": )" + std::to_string(centre) + R"(, "index": "1/4"},
                                 {"vertex": )" + std::to_string(other) + R"(, "index": -0.25}]})";
    const AutoEdits edits = parse_auto_edits(json, "edits.json", mesh, &N, false);
    const AutoFieldResult r = auto_field(mesh, AutoFieldOptions{}, &edits);
    REQUIRE(r.singularities.size() == 10);
    CHECK(reported(r).at(centre) == 1);
    CHECK(reported(r).at(other) == -1);
    int user = 0;
    for (const auto& s : r.singularities) user += s.origin == SingularityOrigin::user_added;
    CHECK(user == 2);
    require_exactly_reported(mesh, r);
  }
  SECTION("removing one singularity breaks the index sum: the field core's message") {
    int N = 4;
    const std::string json = R"({"auto": true, "remove": [{"vertex": )" + std::to_string(corner) + "}]}";
    const AutoEdits edits = parse_auto_edits(json, "edits.json", mesh, &N, false);
    try {
      auto_field(mesh, AutoFieldOptions{}, &edits);
      FAIL("no error");
    } catch (const InputError& e) {
      const std::string what = e.what();
      CHECK(what.find("after the edits") != std::string::npos);
      CHECK(what.find("sum to 7/4 but its Euler characteristic is 2") != std::string::npos);
    }
  }
  SECTION("bad edits are named") {
    int N = 4;
    CHECK_THROWS_WITH(parse_auto_edits(R"({"auto": true, "add": [{"vertex": 3}]})", "e.json", mesh, &N, false),
                      Catch::Contains("e.json: add[0]: missing \"index\""));
    CHECK_THROWS_WITH(parse_auto_edits(R"({"auto": true, "tweak": 1})", "e.json", mesh, &N, false),
                      Catch::Contains("unknown key \"tweak\""));
    CHECK_THROWS_WITH(parse_auto_edits(R"({"auto": true, "add": [{"vertex": 3, "index": "1/3"}]})", "e.json", mesh, &N, false),
                      Catch::Contains("not a multiple of 1/4"));
    const AutoEdits far = parse_auto_edits(R"({"auto": true, "remove": [{"vertex": )" + std::to_string(centre) + "}]}",
                                           "e.json", mesh, &N, false);
    CHECK_THROWS_WITH(auto_field(mesh, AutoFieldOptions{}, &far), Catch::Contains("e.json: remove[0]: no singularity within"));
    CHECK(is_auto_constraints(R"({"auto": true})"));
    CHECK_FALSE(is_auto_constraints(R"({"singularities": []})"));
  }
}

TEST_CASE("auto field: moving a singularity, by position") {
  // On a sphere (nothing to align to) a singularity can go anywhere; on the cube the corner
  // constraints would force it back (principal matching would then disagree, and say so).
  const TriMesh mesh = make_sphere(3);
  const AutoFieldResult base = auto_field(mesh, AutoFieldOptions{});
  REQUIRE(base.singularities.size() == 8);
  const int from = base.singularities[0].singularity.vertex;
  // A vertex two rings away from it and from every other singularity.
  int to = -1;
  for (auto v : mesh.vv_range(mesh.vertex_handle(from)))
    for (auto w : mesh.vv_range(v))
      if (to < 0 && !reported(base).count(w.idx()) && w.idx() != from &&
          (mesh.point(w) - mesh.point(mesh.vertex_handle(from))).norm() > 0.25)
        to = w.idx();
  REQUIRE(to >= 0);
  const Vec3 p = mesh.point(mesh.vertex_handle(from)) * 1.02, q = mesh.point(mesh.vertex_handle(to)) * 0.99;
  auto vec = [](const Vec3& x) { return "[" + std::to_string(x[0]) + "," + std::to_string(x[1]) + "," + std::to_string(x[2]) + "]"; };
  int N = 4;
  const AutoEdits edits = parse_auto_edits(R"({"auto": true, "move": [{"from": {"position": )" + vec(p) +
                                               R"(}, "to": {"position": )" + vec(q) + "}}]}",
                                           "edits.json", mesh, &N, false);
  const AutoFieldResult r = auto_field(mesh, AutoFieldOptions{}, &edits);
  REQUIRE(r.singularities.size() == 8);
  CHECK(reported(r).count(to) == 1);
  CHECK(reported(r).count(from) == 0);
  for (const auto& s : r.singularities) {
    CHECK(s.origin == (s.singularity.vertex == to ? SingularityOrigin::moved : SingularityOrigin::automatic));
    if (s.origin == SingularityOrigin::moved) CHECK(s.from_vertex == from);
  }
  require_exactly_reported(mesh, r);
}

TEST_CASE("auto field: closed and bordered real meshes keep Poincare-Hopf and the reported set") {
  for (const char* name : {"torus.obj", "bunny_closed_lowres.obj", "hand_lowres_open.obj", "eight.obj"}) {
    INFO(name);
    const TriMesh mesh = load_mesh(std::string(QR_DATA_DIR) + "/" + name);
    const AutoFieldResult r = auto_field(mesh, AutoFieldOptions{});
    const Component& c = r.design.topology.components[0];
    if (c.borders == 0) CHECK(index_sum(r) == 4 * c.euler);
    require_exactly_reported(mesh, r);
  }
}

TEST_CASE("auto field: where principal matching sees singularities the design has not, its set is taken") {
  // rocker_arm_1250: hard feature directions squeeze turns of more than pi/4 into single dual
  // edges, and principal matching of the output read 8 vertices differently (adjacent +-1/4
  // pairs away from every designed singularity) with no cancelled cluster near them to restore.
  // Its folds are features only without the smooth-tessellation judgement (features.h), which
  // finds none on it.
  // Measured with the mesh's own connection: with the curvature spread over h (the default) the
  // design's turns stay within pi/4 there and nothing needs adopting (checked last).
  const TriMesh mesh = load_mesh(std::string(QR_DATA_DIR) + "/rocker_arm_1250.obj");
  AutoFieldOptions folds_as_features;
  folds_as_features.features.fold_share = 0;
  AutoFieldOptions spread = folds_as_features;
  folds_as_features.curvature_spread = 0;
  const AutoFieldResult r = auto_field(mesh, folds_as_features);
  CHECK(r.stats.adopted > 0);
  CHECK(r.stats.free_rounds == 0);
  CHECK(index_sum(r) == 0);
  require_exactly_reported(mesh, r);
  CHECK(r.singularities.size() <= 24 + 8);
  const AutoFieldResult s = auto_field(mesh, spread);
  CHECK(s.stats.adopted == 0);
  CHECK(s.stats.free_rounds == 0);
  CHECK(index_sum(s) == 0);
  require_exactly_reported(mesh, s);
  CHECK(s.singularities.size() < r.singularities.size());
}

TEST_CASE("auto field: where taking principal matching's set does not settle, the design chooses there") {
  // lion_head (a disk): adopting principal matching's set, 4 rounds in all, still leaves 5
  // vertices where it reads other indices (a singularity seen one vertex over each time). Freed
  // with their neighbours (remainder vertices), the design picks their indices and the re-check
  // agrees; the final design is then given the whole set explicitly. With the folds of its
  // decimated surface as features (no smooth-tessellation judgement, features.h) and the mesh's
  // own connection, as measured.
  const TriMesh mesh = load_mesh(std::string(QR_DATA_DIR) + "/lion_head.obj");
  AutoFieldOptions folds_as_features;
  folds_as_features.features.fold_share = 0;
  folds_as_features.curvature_spread = 0;
  const AutoFieldResult r = auto_field(mesh, folds_as_features);
  CHECK(r.stats.free_rounds > 0);
  CHECK(r.stats.freed_vertices > 0);
  CHECK(r.constraints.remainder_vertices.empty());
  require_exactly_reported(mesh, r);
  int by_design = 0;
  for (const auto& s : r.singularities) by_design += s.origin == SingularityOrigin::design;
  CHECK(by_design > 0);
  // Without the free rounds no design settles; the final field then takes principal matching's
  // period jumps at those vertices (the angles unchanged), reports them as read, and the re-check
  // agrees.
  AutoFieldOptions adopt_only = folds_as_features;
  adopt_only.free_rounds = 0;
  const AutoFieldResult a = auto_field(mesh, adopt_only);
  CHECK_FALSE(a.stats.read_by_principal.empty());
  require_exactly_reported(mesh, a);
  int read = 0;
  for (const auto& s : a.singularities) read += s.origin == SingularityOrigin::principal;
  CHECK(read > 0);
  CHECK(read <= static_cast<int>(a.stats.read_by_principal.size()));
  CHECK(a.singularities.size() > a.stats.read_by_principal.size());
}

TEST_CASE("auto field: on a real mesh where nothing settles, principal matching's reading is reported and still sums to chi") {
  // anchor (genus 4, 1050 faces) at a clean-up scale of 8 mean edges: adoption and the free rounds
  // leave 2 vertices where principal matching reads other indices; the final field takes its
  // period jumps there.
  const TriMesh mesh = load_mesh(std::string(QR_DATA_DIR) + "/anchor.obj");
  AutoFieldOptions coarse;
  coarse.target_edge_length = 8 * mean_edge_length(mesh);
  const AutoFieldResult r = auto_field(mesh, coarse);
  CHECK_FALSE(r.stats.read_by_principal.empty());
  require_exactly_reported(mesh, r);
  CHECK(index_sum(r) == 4 * -6);
  CHECK(r.stats.aligned_fraction_unreleased == 1.0);
}

TEST_CASE("auto field: the smoothest field (no alignment) is the connection Laplacian's lowest mode") {
  SECTION("flat grid: a parallel field, zero energy") {
    const TriMesh mesh = make_grid(8, 8, 1, 1);
    const Frames fr = compute_frames(mesh);
    const SmoothField s = smooth_field(mesh, fr, SmoothFieldInput{4, {}, {}, 0.0, {}, EdgeWeights::geometric});
    REQUIRE(s.eigenvector);
    CHECK(std::abs(s.eigenvalue) < 1e-6);
    const Vec3 d0 = direction_in_face(fr, 0, s.theta[0]);
    for (auto f : mesh.faces())
      CHECK(std::abs(wrap_angle(4 * (angle_in_face(fr, f.idx(), d0) - s.theta[f.idx()]))) < 1e-6);
  }
  SECTION("sphere: index sum 2 with at most 2 close pairs (the clean-up leaves 8 x +1/4); torus: index sum 0") {
    // Knöppel's lowest mode lets |u| vary: on a thin torus it has opposite pairs across the tube
    // (the automatic field cancels them: "a torus and a sphere" above).
    for (const TriMesh& mesh : {make_sphere(3), make_torus(48, 24, 2, 0.7)}) {
      const Frames fr = compute_frames(mesh);
      const SmoothField s = smooth_field(mesh, fr, SmoothFieldInput{4, {}, {}, 0.0, {}, EdgeWeights::geometric});
      CHECK(s.eigen_iterations < 200);
      const DirectionField field{4, s.theta, principal_period_jumps(mesh, fr, s.theta, 4)};
      const auto found = singularities(mesh, fr, field);
      const bool sphere = compute_topology(mesh).components[0].euler == 2;
      int sum = 0;
      for (const auto& x : found) sum += x.numerator;
      CHECK(sum == (sphere ? 8 : 0));
      if (sphere) CHECK(found.size() <= 12u);
    }
  }
}

TEST_CASE("auto field: a remeshed torus gets no singularity") {
  // Conditioning remeshes data/torus.obj (4.6k faces) to ~24k faces for 2000 quads; the smoothest
  // field there has 4 opposite pairs across the tube (Knöppel's energy lets |u| vary), which only the
  // energy-tested wider clean-up removes.
  const TriMesh input = load_mesh(std::string(QR_DATA_DIR) + "/torus.obj");
  ConditioningOptions conditioning;
  conditioning.quad_edge_length = quad_size(input, 2000);
  const TriMesh mesh = load_and_condition(std::string(QR_DATA_DIR) + "/torus.obj", conditioning).mesh;
  REQUIRE(mesh.n_faces() > 2 * input.n_faces());
  AutoFieldOptions options;
  options.target_edge_length = conditioning.quad_edge_length;
  const AutoFieldResult r = auto_field(mesh, options);
  CHECK(r.stats.found > 0);
  CHECK(r.singularities.empty());
  CHECK(r.design.energy < r.stats.energy_close);
  require_exactly_reported(mesh, r);
  // No singularity, so a seamless integer-grid map needs trivial Z4 holonomy along every loop: the
  // period jumps along each generator sum to 0 mod 4 (whole turns).
  const HomologyBasis basis = homology_basis(mesh, compute_topology(mesh));
  REQUIRE(r.stats.loops.size() == 2);
  for (size_t i = 0; i < basis.generators.size(); ++i) {
    const LoopChoice& loop = r.stats.loops[i];
    CHECK(loop.constrained);
    CHECK(loop.met);
    CHECK(loop.final % 4 == 0);
    int period_sum = 0;
    for (auto h : basis.generators[i].halfedges) period_sum += period_jump(mesh, r.design.field, h);
    CHECK(period_sum % 4 == 0);
  }
  // With the loops left free and the mesh's own connection, the design takes a quarter turn along
  // a generator here.
  options.seamless_loops = false;
  options.curvature_spread = 0;
  const AutoFieldResult free_loops = auto_field(mesh, options);
  int quarter_turns = 0;
  for (const auto& g : basis.generators) quarter_turns += turning_number(mesh, free_loops.design.frames, free_loops.design.field, g) % 4 != 0;
  CHECK(quarter_turns > 0);
}

TEST_CASE("auto field: loops stay free where singularities make the holonomy") {
  // Genus 2 needs singularities (sum -2): the generators are not constrained, so the clean-up
  // cancels as without loops (8 x -1/4 left of the smooth field's 24).
  const TriMesh mesh = load_mesh(std::string(QR_DATA_DIR) + "/eight.obj");
  const AutoFieldResult r = auto_field(mesh, AutoFieldOptions{});
  REQUIRE(r.stats.loops.size() == 4);
  for (const auto& loop : r.stats.loops) CHECK_FALSE(loop.constrained);
  CHECK(r.singularities.size() <= 8);
  require_exactly_reported(mesh, r);
}

TEST_CASE("auto field: an organic mesh at the quads' scale, at two resolutions") {
  const TriMesh coarse = load_mesh(std::string(QR_DATA_DIR) + "/spot_lowres.obj");
  AutoFieldOptions options;
  options.target_edge_length = quad_size(coarse, 2000);
  const AutoFieldResult r = auto_field(coarse, options);
  // 22 of the smooth field's 38 (with the mesh's own connection 33 of 55; QuadriFlow leaves 78
  // irregular vertices on spot at 10k quads).
  CHECK(r.singularities.size() <= 30);
  CHECK(r.design.energy <= 1.5 * r.stats.energy_close * (1 + 1e-12));
  CHECK(index_sum(r) == 8);
  require_exactly_reported(coarse, r);
}

TEST_CASE("auto field: one shape at two resolutions gets the same singularities at one scale") {
  // spot (5856 faces) and spot_lowres (1654 faces, whose horn and ear tips hold 90-138 degrees
  // of angle defect at single vertices), at spot_lowres' mean edge length: with the curvature
  // spread over that length (the default) both get the fewest a sphere allows, 8 x +1/4; with
  // the meshes' own connections 7 and 28 (the coarse tips' cones and what restores for them).
  const TriMesh fine = load_mesh(std::string(QR_DATA_DIR) + "/spot.obj");
  const TriMesh coarse = load_mesh(std::string(QR_DATA_DIR) + "/spot_lowres.obj");
  AutoFieldOptions options;
  options.target_edge_length = mean_edge_length(coarse);
  const AutoFieldResult a = auto_field(fine, options), b = auto_field(coarse, options);
  for (const AutoFieldResult* r : {&a, &b}) {
    CHECK(index_sum(*r) == 8);
    CHECK(r->singularities.size() <= 10);
    CHECK(r->stats.spread.length == options.target_edge_length);
  }
  require_exactly_reported(fine, a);
  require_exactly_reported(coarse, b);
  CHECK(std::abs(int(a.singularities.size()) - int(b.singularities.size())) <= 2);
  AutoFieldOptions own = options;
  own.curvature_spread = 0;
  const AutoFieldResult c = auto_field(fine, own), d = auto_field(coarse, own);
  CHECK(c.stats.spread.length == 0);
  CHECK(d.singularities.size() >= 2 * c.singularities.size());
  require_exactly_reported(coarse, d);
}

TEST_CASE("auto field: the cancelled clusters around a protrusion come back as a group") {
  // spot at about 5000 quads: the wider clean-up flows the field over the horns (4 x +1/4 at each
  // tip against 4 x -1/4 at its base), and the integer-grid map then cut the horns off.
  // (Measured with the mesh's own connection: the scenario is the tips' cones of the tessellation.)
  const TriMesh mesh = subdivide(load_mesh(std::string(QR_DATA_DIR) + "/spot_lowres.obj"));
  AutoFieldOptions options;
  options.features.feature_angle_deg = 180;
  options.curvature_spread = 0;
  const double h = quad_size(mesh, 5000);
  options.target_edge_length = h;
  AutoFieldOptions unchecked = options;
  unchecked.protrusion_budget = 0;
  const AutoFieldResult off = auto_field(mesh, unchecked);
  const AutoFieldResult on = auto_field(mesh, options);
  CHECK(off.stats.restored_protrusions == 0);
  REQUIRE(on.stats.restored_protrusions > 0);
  CHECK(on.stats.cancelled_clusters < off.stats.cancelled_clusters);
  CHECK(index_sum(on) == 8);
  require_exactly_reported(mesh, on);
  // The budget: at most twice the singularities the unchecked clean-up kept were added.
  CHECK(on.stats.protrusion_singularities <= 2 * static_cast<int>(off.singularities.size()));
  // Each horn tip (the highest point on each side of the symmetry plane x = 0) has a +
  // singularity within 2 h; without the groups one of them had none (the horn was flowed over).
  auto point = [&](int v) { return mesh.point(mesh.vertex_handle(v)); };
  auto positive_near = [&](const AutoFieldResult& r, const Vec3& p) {
    return std::any_of(r.singularities.begin(), r.singularities.end(), [&](const AutoSingularity& s) {
      return s.singularity.numerator > 0 && (point(s.singularity.vertex) - p).norm() < 2 * h;
    });
  };
  int capped_off = 0;
  for (const double side : {-1.0, 1.0}) {
    int tip = -1;
    for (int v = 0; v < static_cast<int>(mesh.n_vertices()); ++v)
      if (point(v)[0] * side > 0 && (tip < 0 || point(v)[1] > point(tip)[1])) tip = v;
    capped_off += positive_near(off, point(tip));
    CHECK(positive_near(on, point(tip)));
  }
  CHECK(capped_off < 2);
}

TEST_CASE("auto field: a group as wide as half the shape is no protrusion") {
  // skull_lowres at 2000 quads (no features: its folds are no features, features.h): the wider
  // clean-up cancels a group of 19 clusters (38 singularities) 19 h wide, 0.43 x sqrt(area), whose
  // cap matches its cones (4.3 against 4.75 turns), as the same group on skull (100k faces) does
  // (6.9 against 7). Without the extent bound it came back on skull_lowres only (the budget is
  // twice what was kept, 26 there, 8 on skull): 64 singularities against skull's 8. (With restores
  // within restore_distance the group does not form on skull_lowres: measured as it was, with
  // restores within each cluster's radius.)
  // (With the mesh's own connection, as measured.)
  const TriMesh mesh = load_mesh(std::string(QR_DATA_DIR) + "/skull_lowres.obj");
  AutoFieldOptions options = at_quads(mesh, 2000);
  options.restore_distance = 1e9;
  AutoFieldOptions unbounded = options;
  unbounded.protrusion_max_extent = 1e9;
  const AutoFieldResult wide = auto_field(mesh, unbounded);
  REQUIRE(wide.stats.restored_protrusions > 0);
  CHECK(wide.stats.protrusion_singularities >= 30);
  const AutoFieldResult r = auto_field(mesh, options);
  CHECK(r.stats.feature_edges == 0);
  CHECK(r.stats.restored_protrusions == 0);
  CHECK(r.singularities.size() + 30 <= wide.singularities.size());
  CHECK(index_sum(r) == -8);
  require_exactly_reported(mesh, r);
}

TEST_CASE("auto field: a disagreement of principal matching restores a cluster within the restore distance only") {
  // skull_lowres at 2000 quads (mean edge 0.67 h, not refined): principal matching of the design
  // reads other indices beside the teeth, single vertices of angle defect 135-155 degrees. Each
  // such vertex restored the cancelled cluster with a member nearest to it within that cluster's
  // own radius (up to 5-9 h away for the wider stages' clusters), and the same vertices disagreed
  // again after each restore: 30 restores, 26 singularities, against the fine skull's 8. Within
  // restore_distance (2 h) of such cones of the tessellation (skull_lowres is judged a smooth
  // tessellation, features.h): 18.
  // (With the mesh's own connection, as measured.)
  const TriMesh mesh = load_mesh(std::string(QR_DATA_DIR) + "/skull_lowres.obj");
  const AutoFieldOptions options = at_quads(mesh, 2000);
  const AutoFieldResult r = auto_field(mesh, options);
  CHECK(r.singularities.size() <= 20);
  CHECK(index_sum(r) == -8);
  require_exactly_reported(mesh, r);
  AutoFieldOptions far = options;
  far.restore_distance = 1e9;
  const AutoFieldResult before = auto_field(mesh, far);
  CHECK(before.stats.restored_clusters > r.stats.restored_clusters);
  CHECK(before.singularities.size() >= r.singularities.size() + 6);
  require_exactly_reported(mesh, before);
  // A CAD part is no smooth tessellation: its corners are the shape's, and the restores stay as
  // they were (fandisk at 5000 quads restores clusters either way).
  const TriMesh cad = load_mesh(std::string(QR_DATA_DIR) + "/fandisk.obj");
  AutoFieldOptions cad_options;
  cad_options.target_edge_length = quad_size(cad, 5000);
  const AutoFieldResult near = auto_field(cad, cad_options);
  cad_options.restore_distance = 1e9;
  const AutoFieldResult anywhere = auto_field(cad, cad_options);
  CHECK(near.stats.restored_clusters > 0);
  CHECK(reported(near) == reported(anywhere));
  CHECK(near.design.field.theta == anywhere.design.field.theta);
}

TEST_CASE("auto field: with match_principal off, the design's own set stands") {
  // skull_lowres at 2000 quads: principal matching of the designs reads other indices beside its
  // teeth, and the clean-up restores clusters for it. Off, nothing is restored, adopted, freed or
  // read: the reported set is the design's period jumps' exactly, fewer singularities, still
  // summing to chi; the disagreement is reported instead.
  const TriMesh mesh = load_mesh(std::string(QR_DATA_DIR) + "/skull_lowres.obj");
  AutoFieldOptions options = at_quads(mesh, 2000);
  const AutoFieldResult matched = auto_field(mesh, options);
  REQUIRE(matched.stats.restored_clusters > 0);
  options.match_principal = false;
  const AutoFieldResult own = auto_field(mesh, options);
  CHECK(own.stats.restored_clusters == 0);
  CHECK(own.stats.adopted == 0);
  CHECK(own.stats.free_rounds == 0);
  CHECK(own.stats.read_by_principal.empty());
  CHECK(as_map(singularities(mesh, own.design.frames, own.design.field)) == reported(own));
  CHECK(index_sum(own) == -8);  // 4 chi, chi = -2
  CHECK(own.singularities.size() < matched.singularities.size());
  const DirectionField& field = own.design.field;
  const DirectionField principal{field.N, field.theta, principal_period_jumps(mesh, own.design.frames, field.theta, field.N)};
  const bool agrees = as_map(singularities(mesh, own.design.frames, principal)) == reported(own);
  CHECK(own.stats.principal_matches == agrees);
  CHECK(own.stats.principal_extra.empty() == agrees);
}
