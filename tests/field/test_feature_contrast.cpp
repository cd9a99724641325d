// Coarse inputs: the folds of a coarse tessellation of a smooth shape must not become feature lines
// once conditioning has refined it, while the creases of a coarse CAD shape stay features
// (features.h coarse_creases, conditioning.h crease_line_length, docs/conditioning.md).
#include "field/conditioning.h"
#include "field/features.h"
#include "tests/shapes.h"
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <string>

namespace {

qr::PolygonSoup soup_of(const qr::TriMesh& mesh) {
  qr::PolygonSoup soup;
  for (auto v : mesh.vertices()) soup.points.push_back(mesh.point(v));
  for (auto f : mesh.faces()) {
    for (auto v : mesh.fv_range(f)) soup.indices.push_back(v.idx());
    soup.end_face();
  }
  return soup;
}

// The mesh conditioned for `quads` quads, and its interior feature edges as auto_field finds them
// at that size (min_line_length 3 h, weak_line_length 8 h, as quadremesh passes them).
struct Conditioned {
  qr::TriMesh mesh;
  qr::ConditioningReport report;
  int interior_features = 0;
};

Conditioned condition(const qr::PolygonSoup& soup, int quads, double crease_line_length = 8) {
  qr::ConditioningOptions options;
  options.target_quads = quads;
  options.crease_line_length = crease_line_length;
  qr::ConditionedMesh c = qr::condition_soup("test", soup, options);
  double area = 0;
  for (auto f : c.mesh.faces()) area += c.mesh.calc_face_area(f);
  const double h = std::sqrt(area / quads);
  qr::FeatureOptions features;
  features.min_line_length = 3 * h;
  features.weak_line_length = 8 * h;
  const qr::Features found = qr::detect_features(c.mesh, 4, features);
  Conditioned out{std::move(c.mesh), c.report, 0};
  for (int e : found.edges) out.interior_features += !out.mesh.is_boundary(out.mesh.edge_handle(e));
  return out;
}

}  // namespace

TEST_CASE("a coarse torus is refined smooth: its 72-degree folds are no features", "[features][conditioning]") {
  // 16 x 5 segments: the tube's folds are 72 degrees and each is a line of one edge (the ring turns
  // 22.5 degrees per segment, more than the 20 that continue a line), about 6 h long at 2000 quads.
  const qr::PolygonSoup torus = soup_of(qr::make_torus(16, 5, 2, 1));
  const Conditioned before = condition(torus, 2000, 0);  // every sharp edge kept, as before
  CHECK(before.interior_features > 100);
  const Conditioned after = condition(torus, 2000);
  CHECK(after.report.count("components_remeshed") == 1);
  CHECK(after.report.count("folds_smoothed") == 80);  // the tube's 16 x 5 lengthwise edges
  CHECK(after.interior_features == 0);
  // The refined surface stays near the facets: within the sagitta of a 72-degree arc of the tube.
  double farthest = 0;
  for (auto v : after.mesh.vertices()) {
    const qr::Vec3 p = after.mesh.point(v);
    const double ring = std::sqrt(p[0] * p[0] + p[1] * p[1]);
    farthest = std::max(farthest, std::abs(std::hypot(ring - 2, p[2]) - 1));  // off the smooth torus
  }
  CHECK(farthest < 1 - std::cos(std::numbers::pi / 5));  // closer to the smooth torus than the facets
}

TEST_CASE("coarse creases of a CAD shape are kept: a 12-triangle cube keeps its 12 edges", "[features][conditioning]") {
  const Conditioned cube = condition(soup_of(qr::make_cube(1)), 2000);
  CHECK(cube.report.count("components_remeshed") == 1);
  CHECK(cube.report.count("folds_smoothed") == 0);
  // Every refined edge on a cube edge (both ends on two faces of the cube) is a feature, and no other.
  int on_cube_edges = 0;
  const qr::Features features = [&] {
    double area = 0;
    for (auto f : cube.mesh.faces()) area += cube.mesh.calc_face_area(f);
    qr::FeatureOptions options;
    options.min_line_length = 3 * std::sqrt(area / 2000);
    options.weak_line_length = 8 * std::sqrt(area / 2000);
    return qr::detect_features(cube.mesh, 4, options);
  }();
  for (auto e : cube.mesh.edges()) {
    auto on_two_faces = [&](qr::Vec3 p) {
      int faces = 0;
      for (int k = 0; k < 3; ++k) faces += std::abs(std::abs(p[k]) - 0.5) < 1e-9;
      return faces >= 2;
    };
    const auto h = cube.mesh.halfedge_handle(e, 0);
    const bool on_edge = on_two_faces(cube.mesh.point(cube.mesh.from_vertex_handle(h))) &&
                         on_two_faces(cube.mesh.point(cube.mesh.to_vertex_handle(h))) &&
                         qr::dihedral_angle(cube.mesh, e) > 1;
    on_cube_edges += on_edge;
    CHECK(static_cast<bool>(features.is_feature[e.idx()]) == on_edge);
  }
  CHECK(on_cube_edges >= 12);
}

TEST_CASE("coarse_creases: lines at least the length are creases, shorter open ones folds", "[features]") {
  // A cube of 12 triangles: every edge line is one edge of length 1, meeting the others at corners.
  const qr::TriMesh cube = qr::make_cube(1);
  const std::vector<char> long_enough = qr::coarse_creases(cube, 35, 20, 1);
  const std::vector<char> too_short = qr::coarse_creases(cube, 35, 20, 1.5);
  int sharp = 0, kept = 0, dropped = 0;
  for (auto e : cube.edges()) {
    sharp += qr::dihedral_angle(cube, e) > 1;
    kept += long_enough[e.idx()];
    dropped += !too_short[e.idx()] && qr::dihedral_angle(cube, e) > 1;
  }
  CHECK(sharp == 12);
  CHECK(kept == 12);
  CHECK(dropped == 12);
}

TEST_CASE("continuing_bends: a coarse tube's closed folds bend on, a cube's edges do not", "[features]") {
  // A torus with a 5-segment tube (72-degree folds, 0.59 wide facets) and 24 ring segments (15
  // degrees: each lengthwise fold is one closed line, so coarse_creases keeps all 120 edges).
  const qr::TriMesh torus = qr::make_torus(24, 5, 2, 0.5);
  const std::vector<char> tube = qr::coarse_creases(torus, 35, 20, 100);
  // The unit cube, 4 x 4 quads a side: 12 lines of 4 edges, sides flat for 1 unit.
  const qr::TriMesh cube = qr::make_cube(4);
  const std::vector<char> edges = qr::coarse_creases(cube, 35, 20, 1);
  auto count = [](const std::vector<char>& marks) { return std::count(marks.begin(), marks.end(), 1); };
  REQUIRE(count(tube) == 120);
  REQUIRE(count(edges) == 48);
  // Within 0.9: across one facet of the tube to the next fold (the surface turns on by 72 degrees),
  // and not across a cube face.
  CHECK(count(qr::continuing_bends(torus, tube, 20, 0.9, 0.5)) == 120);
  CHECK(count(qr::continuing_bends(cube, edges, 20, 0.9, 0.5)) == 0);
  // Too short a radius sees the tube's facets flat; one longer than the cube reaches its opposite
  // edges, and the cube is a thin wall that bends on (why conditioning asks this only of smoothed
  // components, conditioning.h bend_radius).
  CHECK(count(qr::continuing_bends(torus, tube, 20, 0.5, 0.5)) == 0);
  CHECK(count(qr::continuing_bends(cube, edges, 20, 1.5, 0.5)) == 48);
}

TEST_CASE("a coarse torus refined smooth at the quads' scale: its Phong kinks are no features", "[features][conditioning]") {
  // An 8 x 4 torus (90-degree tube folds, each a line of one edge: the ring turns 45 degrees) for 500
  // quads: conditioning smooths it, and the Phong surface keeps kinks along its sharpest folds.
  const Conditioned torus = condition(soup_of(qr::make_torus(8, 4, 2, 1)), 500);
  REQUIRE(torus.report.count("folds_smoothed") == 32);
  CHECK(torus.interior_features == 0);
  // Without the mark of the vertices placed on the Phong surface the kinks are features (as before
  // the mark existed), unless the surface is judged a smooth tessellation (features.h
  // smooth_tessellations): its kinks are folds of it too.
  qr::TriMesh mesh = torus.mesh;
  OpenMesh::VPropHandleT<char> on_phong;
  REQUIRE(mesh.get_property_handle(on_phong, qr::kOnPhongSurface));
  mesh.remove_property(on_phong);
  double area = 0;
  for (auto f : mesh.faces()) area += mesh.calc_face_area(f);
  qr::FeatureOptions options;
  options.min_line_length = 3 * std::sqrt(area / 500);
  options.weak_line_length = 8 * std::sqrt(area / 500);
  CHECK(qr::detect_features(mesh, 4, options).edges.empty());
  options.fold_share = 0;
  CHECK(qr::detect_features(mesh, 4, options).edges.size() >= 32);
}

TEST_CASE("a bent crease whose rounding would leave the facets far stays a crease", "[features][conditioning][slow]") {
  // Looked for within 10 h (conditioning.h bend_radius; about 3 facets of these meshes at 5000
  // quads, as tried in session 14) suzanne's longer fold lines bend on beyond, but rounding the
  // longest of them would lift their facets by up to 1.5 h off the file's facets (its Hausdorff
  // distance 0.80 -> 0.99 % when all were rounded): kept. rocker_arm_1250's lift 0.65 h at most:
  // all rounded.
  qr::ConditioningOptions options;
  options.target_quads = 5000;
  options.bend_radius = 10;
  const qr::ConditionedMesh suzanne = qr::load_and_condition(std::string(QR_DATA_DIR) + "/suzanne.obj", options);
  CHECK(suzanne.report.count("bent_creases_kept") > 0);
  const qr::ConditionedMesh rocker = qr::load_and_condition(std::string(QR_DATA_DIR) + "/rocker_arm_1250.obj", options);
  CHECK(rocker.report.count("folds_smoothed") > 0);
  CHECK(rocker.report.count("bent_creases_kept") == 0);
  // Without the limit every such line is rounded: suzanne rounds more folds.
  options.bend_lift_limit = 0;
  const qr::ConditionedMesh rounded = qr::load_and_condition(std::string(QR_DATA_DIR) + "/suzanne.obj", options);
  CHECK(rounded.report.count("bent_creases_kept") == 0);
  CHECK(rounded.report.count("folds_smoothed") ==
        suzanne.report.count("folds_smoothed") + suzanne.report.count("bent_creases_kept"));
}
