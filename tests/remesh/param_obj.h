// Reads a mesh with its parameterization from an OBJ (a patch cut out of a real map, see data/):
// the test meshes of the extraction's border cases.
#pragma once
#include "tests/remesh/synthetic.h"
#include "tests/shapes.h"

#include <catch2/catch.hpp>

#include <fstream>
#include <set>
#include <sstream>
#include <string>

namespace qr::test {

// An OBJ of triangles with a (u, v) per face corner ("f v/vt ..."), the singular faces listed in a
// "# singular i j ..." line and the spacing in "# h x": the mesh and its parameterization.
inline Shape read_param_obj(const std::string& path) {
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
  Shape shape;
  shape.mesh = mesh_from_triangles(points, triangles);
  REQUIRE(shape.mesh.n_faces() == triangles.size());
  shape.param = make_param(
      shape.mesh,
      [&](int f, int v) {
        for (int i = 0; i < 3; ++i)
          if (triangles[f][i] == v) return texcoords[corners[f][i]];
        throw std::logic_error("vertex not in face");
      },
      [&](int f) { return singular.count(f) > 0; }, h);
  return shape;
}

}  // namespace qr::test
