#include "remesh/extract.h"
#include "remesh/metrics.h"
#include "remesh/project.h"
#include "remesh/quad_io.h"
#include "remesh/subdivision.h"
#include "tests/remesh/synthetic.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

using namespace qr;

namespace {
QuadMesh grid_quads(int n) {  // n x n quads on the unit square
  QuadMesh q;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) q.points.push_back(Vec3(double(i) / n, double(j) / n, 0));
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i;
      q.faces.push_back({a, a + 1, a + n + 2, a + n + 1});
    }
  return q;
}
std::string temp_dir() {
  const auto d = std::filesystem::temp_directory_path() / ("qr_remesh_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(d);
  return d.string();
}
}  // namespace

TEST_CASE("OpenSubdiv accepts extracted quads and rejects a non-manifold mesh", "[subdivision]") {
  const auto shape = test::torus(24, 12, 12, 6, true);
  const QuadMesh q = extract_quads(shape.mesh, shape.param, nullptr);
  CHECK(check_subdivision_topology(q).valid);

  QuadMesh broken = grid_quads(2);
  broken.points.push_back(Vec3(0.5, 0.5, 1));  // a third face on the edge between vertices 1 and 4
  broken.points.push_back(Vec3(0, 0.5, 1));
  broken.faces.push_back({1, 4, 9, 10});
  const SubdivisionCheck check = check_subdivision_topology(broken);
  CHECK_FALSE(check.valid);
  CHECK(!check.message.empty());

  QuadMesh flipped = grid_quads(2);  // one face turned against its neighbours
  std::reverse(flipped.faces[0].begin(), flipped.faces[0].end());
  CHECK_FALSE(check_subdivision_topology(flipped).valid);

  QuadMesh bowtie = grid_quads(2);  // two quads meeting at a vertex only: two fans there
  bowtie.faces = {bowtie.faces[0], bowtie.faces[3]};
  const SubdivisionCheck pinched = check_subdivision_topology(bowtie);
  CHECK_FALSE(pinched.valid);
  CHECK(pinched.nonmanifold_vertices > 0);
}

TEST_CASE("uniform refinement and limit surface of the cube's quads stay close to the cube", "[subdivision]") {
  const auto shape = test::cube(8, 4);
  const QuadMesh q = extract_quads(shape.mesh, shape.param, nullptr);
  const Subdivision s = subdivide(q, 2);
  REQUIRE(s.check.valid);
  CHECK(s.refined.faces.size() == 16 * q.faces.size());
  CHECK(s.limit_points.size() == s.refined.points.size());
  const double d = max_distance_percent(s.limit_points, shape.mesh);
  CHECK(d > 0);   // Catmull–Clark rounds the corners...
  CHECK(d < 10);  // ...by less than a grid cell
}

TEST_CASE("projection and smoothing keep vertices on the surface", "[project]") {
  const auto shape = test::torus(40, 20, 12, 6, false);
  QuadMesh q = extract_quads(shape.mesh, shape.param, nullptr);
  const SurfaceTree tree(shape.mesh);
  for (auto& p : q.points) p += Vec3(0.01, -0.02, 0.015);
  project_onto(q, tree);
  for (const auto& p : q.points) CHECK(tree.distance(p) < 1e-9);
  smooth_on_surface(q, tree, 3);
  for (const auto& p : q.points) CHECK(tree.distance(p) < 1e-9);
  const QuadMetrics m = quad_metrics(q, &shape.mesh);
  CHECK(m.flipped_faces == 0);
  CHECK(m.angle_p01 > 60);
}

TEST_CASE("writing quads: OBJ with 4-index faces, OFF, PLY; the input is never overwritten", "[quad_io]") {
  const std::string dir = temp_dir();
  const QuadMesh q = grid_quads(3);
  for (const std::string ext : {".obj", ".off", ".ply"}) {
    const std::string path = dir + "/quads" + ext;
    CHECK(write_quad_mesh(path, q) == 0);
    const QuadMesh back = read_quad_mesh(path);
    CHECK(back.points.size() == q.points.size());
    REQUIRE(back.faces.size() == q.faces.size());
    for (const auto& f : back.faces) CHECK(f.size() == 4);
  }
  std::ifstream obj(dir + "/quads.obj");
  int quads = 0;
  for (std::string line; std::getline(obj, line);) {
    std::istringstream s(line);
    std::string tag;
    s >> tag;
    if (tag != "f") continue;
    int n = 0;
    for (std::string x; s >> x;) ++n;
    quads += n == 4;
  }
  CHECK(quads == 9);

  const std::string input = dir + "/input.obj";
  std::ofstream(input) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  CHECK_THROWS_AS(check_output_path(input, input), InputError);
  CHECK_THROWS_AS(check_output_path(input, dir + "/./input.obj"), InputError);
  CHECK_THROWS_AS(check_output_path(input, dir + "/out.stl"), InputError);
  CHECK_NOTHROW(check_output_path(input, dir + "/out.obj"));
  CHECK_THROWS_AS(write_quad_mesh(dir + "/missing/dir/out.obj", q), InputError);
  std::filesystem::remove_all(dir);
}
