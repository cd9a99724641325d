// A border vertex lying exactly on a grid point (an integer-grid map puts hole borders on iso-lines):
// the outward push of border vertices puts the grid point a few 1e-6 grid units inside, and the
// output used to have both the border chain's vertex there and the grid point, one point of the
// surface with a border fan and a closed fan (non-manifold, or chi changed). The patch is a real
// map's (elephant_with_holes at 2000 quads), cut around the vertex that failed validation.
#include "remesh/extract.h"
#include "remesh/metrics.h"
#include "remesh/subdivision.h"
#include "tests/remesh/synthetic.h"
#include "tests/shapes.h"

#include <catch2/catch.hpp>

#include <fstream>
#include <set>
#include <sstream>

using namespace qr;

namespace {

// An OBJ of triangles with a (u, v) per face corner ("f v/vt ..."), the singular faces listed in a
// "# singular i j ..." line and the spacing in "# h x": the mesh and its parameterization.
test::Shape read_param_obj(const std::string& path) {
  std::ifstream in(path);
  REQUIRE(in);
  std::vector<Vec3> points;
  std::vector<UV> texcoords;
  std::vector<std::array<int, 3>> triangles, corners;
  std::set<int> singular;
  double h = 1;
  for (std::string line; std::getline(in, line);) {
    std::istringstream s(line);
    std::string key, word;
    s >> key;
    if (key == "v") {
      double x, y, z;
      s >> x >> y >> z;
      points.push_back({x, y, z});
    } else if (key == "vt") {
      double u, v;
      s >> u >> v;
      texcoords.push_back({u, v});
    } else if (key == "f") {
      std::array<int, 3> t, c;
      for (int i = 0; i < 3; ++i) {
        s >> word;
        t[i] = std::stoi(word) - 1;
        c[i] = std::stoi(word.substr(word.find('/') + 1)) - 1;
      }
      triangles.push_back(t);
      corners.push_back(c);
    } else if (key == "#" && s >> word && word == "singular") {
      for (int f; s >> f;) singular.insert(f);
    } else if (word == "h") {
      s >> h;
    }
  }
  test::Shape shape;
  shape.mesh = mesh_from_triangles(points, triangles);
  REQUIRE(shape.mesh.n_faces() == triangles.size());
  shape.param = test::make_param(
      shape.mesh,
      [&](int f, int v) {
        for (int i = 0; i < 3; ++i)
          if (triangles[f][i] == v) return texcoords[corners[f][i]];
        throw std::logic_error("vertex not in face");
      },
      [&](int f) { return singular.count(f) > 0; }, h);
  return shape;
}

}  // namespace

TEST_CASE("a border vertex on a grid point is one output vertex: manifold, the input's chi", "[extract][border]") {
  const test::Shape s = read_param_obj(std::string(QR_DATA_DIR) + "/elephant_border_pinch.obj");
  const TriMesh& mesh = s.mesh;
  ExtractStats stats;
  const QuadMesh q = extract_quads(mesh, s.param, &stats);
  INFO(stats.failure);
  CHECK(stats.valid);
  CHECK(stats.grid_point_chain_vertices > 0);
  const QuadMetrics m = quad_metrics(q, &mesh);
  CHECK(m.euler == int(mesh.n_vertices()) - int(mesh.n_edges()) + int(mesh.n_faces()));
  CHECK(m.nonmanifold_edges == 0);
  CHECK(m.components == 1);
  CHECK(check_subdivision_topology(q).valid);
}
