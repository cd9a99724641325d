// Conditioning: dirty meshes come out as meshes load_mesh accepts (checked by writing them and
// loading them again), with counts of what was repaired; unrepairable faults and --strict refuse
// with the loader's own message; clean meshes come out untouched.
#include "field/conditioning.h"
#include "tests/distance.h"

#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <unistd.h>

namespace {

std::string bad_input(const std::string& name) { return std::string(QR_TESTS_DIR) + "/bad_inputs/" + name; }
std::string data(const std::string& name) { return std::string(QR_DATA_DIR) + "/" + name; }

std::string load_refusal(const std::string& path) {
  try {
    qr::load_mesh(path);
  } catch (const qr::InputError& e) {
    return e.what();
  }
  return "loaded";
}

std::string conditioning_refusal(const std::string& path, const qr::ConditioningOptions& options = {}) {
  try {
    qr::load_and_condition(path, options);
  } catch (const qr::InputError& e) {
    return e.what();
  }
  return "conditioned";
}

// Writes `mesh` as OBJ and loads it back with the strict loader (which throws if it is not valid).
// The file name carries the process id: ctest runs the test cases of this file in parallel.
qr::TriMesh reloaded(const qr::TriMesh& mesh) {
  const std::string path =
      std::string(QR_BUILD_DIR) + "/tests/conditioned_tmp_" + std::to_string(getpid()) + ".obj";
  {
    std::ofstream out(path);
    out.precision(17);
    for (auto v : mesh.vertices()) out << "v " << mesh.point(v)[0] << " " << mesh.point(v)[1] << " " << mesh.point(v)[2] << "\n";
    for (auto f : mesh.faces()) {
      out << "f";
      for (auto v : mesh.fv_range(f)) out << " " << v.idx() + 1;
      out << "\n";
    }
  }
  qr::TriMesh again = qr::load_mesh(path);
  std::remove(path.c_str());
  return again;
}

// Conditions `path` (which the loader refuses) and checks the result loads.
qr::ConditioningReport repaired(const std::string& path, const qr::ConditioningOptions& options = {}) {
  REQUIRE(load_refusal(path) != "loaded");
  const qr::ConditionedMesh c = qr::load_and_condition(path, options);
  CHECK(c.report.changed());
  CHECK(c.report.renumbered);
  const qr::TriMesh again = reloaded(c.mesh);
  CHECK(again.n_faces() == c.mesh.n_faces());
  CHECK(c.report.output_faces == static_cast<int>(c.mesh.n_faces()));
  CHECK(c.report.output_vertices == static_cast<int>(c.mesh.n_vertices()));
  return c.report;
}

double volume(const qr::TriMesh& mesh) {
  double v = 0;
  for (auto f : mesh.faces()) {
    auto it = mesh.cfv_iter(f);
    const qr::Vec3 a = mesh.point(*it++), b = mesh.point(*it++), c = mesh.point(*it);
    v += dot(a, cross(b, c)) / 6;
  }
  return v;
}

using qr::test::max_vertex_distance;

}  // namespace

TEST_CASE("the deliberately bad meshes of data/ are repaired", "[conditioning]") {
  SECTION("suzanne: non-manifold edge") {
    const auto r = repaired(data("suzanne.obj"));
    CHECK(r.count("non_manifold_edges_cut") >= 1);
  }
  SECTION("oblong: misoriented faces") {
    const auto r = repaired(data("oblong_misoriented.obj"));
    CHECK(r.count("faces_reoriented") >= 1);
    CHECK(r.input_faces == r.output_faces);
  }
  SECTION("degenerate triangles") {
    const auto r = repaired(data("degenerate_tris.obj"));
    CHECK(r.count("collinear_faces_removed") >= 1);
  }
}

TEST_CASE("the bad inputs' repairable faults are repaired and counted", "[conditioning]") {
  CHECK(repaired(bad_input("duplicate_face.obj")).count("duplicate_faces_removed") == 1);
  CHECK(repaired(bad_input("bowtie.obj")).count("non_manifold_vertices_split") == 1);
  CHECK(repaired(bad_input("pinched.obj")).count("non_manifold_vertices_split") == 1);
  CHECK(repaired(bad_input("nonmanifold_edge.obj")).count("non_manifold_edges_cut") == 1);
  CHECK(repaired(bad_input("nonmanifold.ply")).changed());
  CHECK(repaired(bad_input("inconsistent_orientation.obj")).count("faces_reoriented") == 1);
  CHECK(repaired(bad_input("zero_area.obj")).count("collinear_faces_removed") == 1);
  CHECK(repaired(bad_input("repeated_index.obj")).changed());
  CHECK(repaired(bad_input("repeated_index_binary.ply")).changed());
  CHECK(repaired(bad_input("two_vertex_face.obj")).count("degenerate_faces_removed") == 1);
  CHECK(repaired(bad_input("degenerate_binary.stl")).changed());
  // A folded non-planar pentagon (CGAL's constrained Delaunay triangulation crashed on it).
  CHECK(repaired(bad_input("nonplanar_polygon.obj")).count("polygons_triangulated") == 5);
  // One that hole filling cannot triangulate either is removed (it was left a polygon).
  CHECK(repaired(bad_input("untriangulable_polygon.obj")).count("untriangulable_polygons_removed") == 2);
  const auto tiny = repaired(bad_input("tiny_face.obj"));
  CHECK(tiny.count("degenerate_components_dropped") == 1);
  CHECK(tiny.components == 1);
}

TEST_CASE("components are kept unless they are degenerate or too small for a quad", "[conditioning]") {
  // specks.obj: a unit square, a tetrahedron of area 0.095 and a zero-area triangle.
  auto conditioned = [](double h, double min_quads = qr::ConditioningOptions().min_component_quads) {
    qr::ConditioningOptions options;
    options.quad_edge_length = h;
    options.min_component_quads = min_quads;
    const qr::ConditionedMesh c = qr::load_and_condition(bad_input("specks.obj"), options);
    CHECK(c.report.count("degenerate_components_dropped") == 1);  // always
    CHECK(reloaded(c.mesh).n_faces() == c.mesh.n_faces());
    return c.report;
  };
  SECTION("h unknown: only the zero-area speck goes") {
    const auto r = conditioned(0);
    CHECK(r.count("small_components_dropped") == 0);
    CHECK(r.components == 2);
    CHECK(r.output_faces == 6);
  }
  SECTION("quads of side 0.1 fit on the tetrahedron (9.5 h^2, default bar 6 h^2): kept") {
    const auto r = conditioned(0.1);
    CHECK(r.count("small_components_dropped") == 0);
    CHECK(r.components == 2);
  }
  SECTION("quads of side 0.5 do not (0.38 h^2): dropped") {
    const auto r = conditioned(0.5);
    CHECK(r.count("small_components_dropped") == 1);
    CHECK(r.components == 1);
  }
  SECTION("min_component_quads sets the bar; 0 keeps every component with area") {
    CHECK(conditioned(0.1, 10).count("small_components_dropped") == 1);
    CHECK(conditioned(0.5, 0).components == 2);
  }
  SECTION("the largest component stays, however coarse the quads") {
    const auto r = conditioned(5);
    CHECK(r.count("small_components_dropped") == 1);
    CHECK(r.components == 1);
    CHECK(r.output_faces > 0);
  }
}

TEST_CASE("unrepairable faults and strict mode refuse with the loader's message", "[conditioning]") {
  for (const char* name : {"nan.obj", "inf.obj", "nan.off", "nan_binary.stl", "nan.ply", "nan_binary.ply",
                           "empty.obj", "only_vertices.obj", "garbage.obj", "truncated.off", "mesh.xyz"})
    CHECK(conditioning_refusal(bad_input(name)) == load_refusal(bad_input(name)));
  CHECK_THAT(conditioning_refusal(bad_input("out_of_range.obj")),
             Catch::Matchers::Contains("face 1 refers to vertex 8, but vertices are 0..2"));
  qr::ConditioningOptions strict;
  strict.strict = true;
  for (const char* name : {"duplicate_face.obj", "bowtie.obj", "nonmanifold_edge.obj", "zero_area.obj",
                           "inconsistent_orientation.obj", "tiny_face.obj"})
    CHECK(conditioning_refusal(bad_input(name), strict) == load_refusal(bad_input(name)));
  CHECK(conditioning_refusal(data("suzanne.obj"), strict) == load_refusal(data("suzanne.obj")));
  CHECK(!qr::load_and_condition(data("torus.obj"), strict).report.changed());
}

TEST_CASE("clean meshes come out exactly as load_mesh reads them", "[conditioning]") {
  for (const std::string& path : {data("torus.obj"), data("fandisk.obj"), bad_input("isolated_vertices.obj"),
                                 bad_input("components.obj"), bad_input("polygons.obj")}) {
    const qr::TriMesh loaded = qr::load_mesh(path);
    const qr::ConditionedMesh c = qr::load_and_condition(path);
    CHECK(!c.report.changed());
    CHECK(!c.report.renumbered);
    REQUIRE(c.mesh.n_vertices() == loaded.n_vertices());
    REQUIRE(c.mesh.n_faces() == loaded.n_faces());
    for (auto v : loaded.vertices()) CHECK(c.mesh.point(v) == loaded.point(v));
  }
}

TEST_CASE("unused vertices go once the numbering is lost anyway", "[conditioning]") {
  // isolated_vertices.obj: a tetrahedron and two unused vertices at (9, 9, 9) and (-9, -9, -9).
  qr::ConditioningOptions options;
  options.quad_edge_length = 0.1;  // the tetrahedron (edge 1) is remeshed
  const qr::ConditionedMesh c = qr::load_and_condition(bad_input("isolated_vertices.obj"), options);
  CHECK(c.report.count("components_remeshed") == 1);
  CHECK(c.report.count("isolated_vertices_removed") == 2);
  for (auto v : c.mesh.vertices()) {
    CHECK(!c.mesh.is_isolated(v));
    CHECK(c.mesh.point(v).norm() < 2);
  }
}

TEST_CASE("coarse components are remeshed to the quad size, keeping sharp edges and borders", "[conditioning]") {
  // Edges of 1 and 1.41 at h = 0.1: lines of 10 h and more, creases (at 0.2 they are shorter than
  // crease_line_length = 8 h, and the tetrahedron is taken for a coarse smooth shape and rounded).
  qr::ConditioningOptions options;
  options.quad_edge_length = 0.1;
  const qr::ConditionedMesh c = qr::load_and_condition(bad_input("tetrahedron.off"), options);
  CHECK(c.report.count("components_remeshed") == 1);
  CHECK(c.report.count("folds_smoothed") == 0);
  CHECK(c.report.remesh_edge_length == Approx(0.05));
  CHECK(c.mesh.n_faces() > 100);
  reloaded(c.mesh);
  // Sharp edges kept: the volume is the tetrahedron's, and its corners are still vertices.
  const qr::TriMesh tet = qr::load_mesh(bad_input("tetrahedron.off"));
  CHECK(std::abs(volume(c.mesh)) == Approx(std::abs(volume(tet))).epsilon(1e-9));
  for (auto corner : tet.vertices()) {
    bool found = false;
    for (auto v : c.mesh.vertices()) found = found || (c.mesh.point(v) - tet.point(corner)).norm() < 1e-12;
    CHECK(found);
  }
  // A border stays where it was: the open hand keeps its border length.
  const qr::TriMesh hand = qr::load_mesh(data("hand_lowres_open.obj"));
  auto border_length = [](const qr::TriMesh& m) {
    double l = 0;
    for (auto e : m.edges())
      if (m.is_boundary(e)) l += m.calc_edge_length(e);
    return l;
  };
  qr::ConditioningOptions coarse;
  coarse.target_quads = 20000;
  const qr::ConditionedMesh h = qr::load_and_condition(data("hand_lowres_open.obj"), coarse);
  CHECK(h.report.count("components_remeshed") == 1);
  CHECK(border_length(h.mesh) == Approx(border_length(hand)).epsilon(1e-9));
  // Deterministic.
  const qr::ConditionedMesh again = qr::load_and_condition(data("hand_lowres_open.obj"), coarse);
  CHECK(again.mesh.n_faces() == h.mesh.n_faces());
  CHECK(to_json(again.report) == to_json(h.report));
}

TEST_CASE("curved components nearly as coarse as the quads are remeshed, flat ones are not", "[conditioning]") {
  // The quad edge length of `quads` quads on `mesh`, as the conditioning computes it.
  auto h_for = [](const qr::TriMesh& mesh, int quads) {
    double area = 0;
    for (auto f : mesh.faces()) area += mesh.calc_face_area(f);
    return std::sqrt(area / quads);
  };
  auto conditioned = [](const std::string& path, int quads, double curved_coarse_factor = 0.75) {
    qr::ConditioningOptions options;
    options.target_quads = quads;
    options.curved_coarse_factor = curved_coarse_factor;
    return qr::load_and_condition(path, options);
  };
  // bunny_closed_lowres at 1000 quads: mean edge 0.82 h (below coarse_factor 1), a third of its
  // edge length bent by 10-35 deg: remeshed to h / 2. Without the curved rule it is not.
  const qr::TriMesh bunny = qr::load_mesh(data("bunny_closed_lowres.obj"));
  const double h = h_for(bunny, 1000);
  REQUIRE(qr::mean_edge_length(bunny) < h);
  REQUIRE(qr::mean_edge_length(bunny) > 0.75 * h);
  const qr::ConditionedMesh refined = conditioned(data("bunny_closed_lowres.obj"), 1000);
  CHECK(refined.report.count("components_remeshed") == 1);
  CHECK(refined.report.remesh_edge_length == Approx(0.5 * h).epsilon(1e-6));
  CHECK(qr::mean_edge_length(refined.mesh) < 0.6 * h);
  CHECK(refined.mesh.n_faces() > 2 * bunny.n_faces());
  reloaded(refined.mesh);
  CHECK(!conditioned(data("bunny_closed_lowres.obj"), 1000, 1.0).report.changed());
  // The same bunny at 500 quads (mean edge 0.58 h) is fine as it is.
  CHECK(!conditioned(data("bunny_closed_lowres.obj"), 500).report.changed());
  // fandisk at 5000 quads: mean edge 0.98 h, but flat faces between sharp edges (1 % of the edge
  // length bent): not remeshed.
  const qr::TriMesh fandisk = qr::load_mesh(data("fandisk.obj"));
  REQUIRE(qr::mean_edge_length(fandisk) > 0.9 * h_for(fandisk, 5000));
  CHECK(!conditioned(data("fandisk.obj"), 5000).report.changed());
}

TEST_CASE("the report converts to JSON", "[conditioning]") {
  const nlohmann::json j = to_json(qr::load_and_condition(data("suzanne.obj")).report);
  CHECK(j["changed"] == true);
  CHECK(j["renumbered"] == true);
  CHECK(j["changes"].is_array());
  CHECK(j["changes"][0].contains("key"));
  CHECK(j["output"]["faces"].get<int>() > 0);
}

TEST_CASE("a rounded coarse mesh stays within the lift limit of its facets", "[conditioning]") {
  // helmet (1000 faces) is rounded as a coarse smooth surface; its flat bottom, 12 coplanar facets
  // up to 0.75 long, has corner normals tilted by its rim (18-25 degrees, no crease), and the
  // unlimited Phong surface rose above the bottom's middle by 1.8 h at 2000 quads (2.9 h at 5000).
  qr::ConditioningOptions options;
  options.target_quads = 2000;
  const qr::ConditionedMesh c = qr::load_and_condition(data("helmet.obj"), options);
  REQUIRE(c.report.count("folds_smoothed") > 0);
  REQUIRE(c.reference.n_faces() == 1000);
  const double h = c.report.remesh_edge_length / options.remesh_edge_ratio;
  const double farthest = max_vertex_distance(c.mesh, c.reference);
  CHECK(farthest <= 1.01 * options.phong_lift_limit * h);  // the 45-point grid's precision
  CHECK(farthest > 0.25 * h);                               // still rounded
  // The limit is what holds it: unlimited, the bottom rises by more than 1.5 quads.
  options.phong_lift_limit = 1e9;
  const qr::ConditionedMesh unlimited = qr::load_and_condition(data("helmet.obj"), options);
  CHECK(max_vertex_distance(unlimited.mesh, unlimited.reference) > 1.5 * h);
}
