#include "field/fine_relief.h"
#include "field/features.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numbers>
#include <utility>

namespace qr {

std::vector<char> fine_relief_edges(const TriMesh& mesh, double h, double feature_angle_deg, double spacing,
                                    double line_length, double share) {
  const int ne = static_cast<int>(mesh.n_edges());
  std::vector<char> relief(ne, 0);
  const double radius = spacing * h;
  if (!(radius > 0)) return relief;
  const std::vector<char> sharp = sharp_edges(mesh, feature_angle_deg);
  if (std::find(sharp.begin(), sharp.end(), 1) == sharp.end()) return relief;

  // Per sharp edge: midpoint, unit direction, and the unit vector across it within the surface
  // (the mean face normal crossed with the direction), which tells its two sides apart.
  std::vector<Vec3> mid(ne), dir(ne), across(ne);
  std::vector<char> convex(ne, 0);
  // Sharp edges by grid cell of side `radius`: a neighbour's midpoint is in one of the 27 cells
  // around the edge's own.
  using Cell = std::array<long long, 3>;
  std::map<Cell, std::vector<int>> cells;
  auto cell_of = [&](const Vec3& p) {
    return Cell{static_cast<long long>(std::floor(p[0] / radius)), static_cast<long long>(std::floor(p[1] / radius)),
                static_cast<long long>(std::floor(p[2] / radius))};
  };
  for (auto e : mesh.edges()) {
    if (!sharp[e.idx()]) continue;
    const auto he = mesh.halfedge_handle(e, 0);
    const Vec3 a = mesh.point(mesh.from_vertex_handle(he)), b = mesh.point(mesh.to_vertex_handle(he));
    const Vec3 normal = mesh.calc_face_normal(mesh.face_handle(he)) +
                        mesh.calc_face_normal(mesh.face_handle(mesh.opposite_halfedge_handle(he)));
    // Convex when the far corner of the second face lies behind the first face's plane.
    const Vec3 far = mesh.point(mesh.to_vertex_handle(mesh.next_halfedge_handle(mesh.opposite_halfedge_handle(he))));
    convex[e.idx()] = OpenMesh::dot(mesh.calc_face_normal(mesh.face_handle(he)), far - a) < 0;
    mid[e.idx()] = (a + b) / 2;
    dir[e.idx()] = (b - a).normalized();
    const Vec3 side = OpenMesh::cross(normal, dir[e.idx()]);
    across[e.idx()] = side.norm() > 0 ? side / side.norm() : side;
    cells[cell_of(mid[e.idx()])].push_back(e.idx());
  }

  const double parallel = std::cos(20 * std::numbers::pi / 180);
  const std::vector<int> line = sharp_lines(mesh, sharp, FeatureOptions().line_turn_deg);
  // The parallel neighbours of each sharp edge, with the side they lie on.
  std::vector<std::vector<std::pair<int, bool>>> neighbours(ne);
  for (int e = 0; e < ne; ++e) {
    if (!sharp[e]) continue;
    const Cell c = cell_of(mid[e]);
    for (long long dx = -1; dx <= 1; ++dx)
      for (long long dy = -1; dy <= 1; ++dy)
        for (long long dz = -1; dz <= 1; ++dz) {
          const auto it = cells.find({c[0] + dx, c[1] + dy, c[2] + dz});
          if (it == cells.end()) continue;
          for (int g : it->second) {
            const Vec3 d = mid[g] - mid[e];
            if (d.sqrnorm() > radius * radius || std::abs(OpenMesh::dot(dir[g], dir[e])) < parallel) continue;
            // Off the edge's line: by a quarter of the radius for edges of the same line (those
            // further along it, turning less than 20 degrees within the radius, stay below 0.18 of
            // it: their sagitta), by a sixteenth for another line (a thread's flat crest, 0.1 r
            // wide on m3x10_screw at 5000 quads, is two lines).
            const Vec3 off = d - dir[e] * OpenMesh::dot(d, dir[e]);
            if (off.norm() < radius / (line[g] == line[e] ? 4 : 16)) continue;
            neighbours[e].emplace_back(g, OpenMesh::dot(off, across[e]) > 0);
          }
        }
  }
  // Edges with a neighbour on both sides (among `among`, per edge) and a neighbour that bends the
  // other way: relief alternates ridges and valleys, while the facet edges of a coarse cylinder or
  // hole, parallel and as close, all bend one way (couplingdown's small holes at 5000 quads: 298
  // edges that, released, took its Hausdorff distance from 1.6 to 3.5 %).
  auto flanked = [&](const std::vector<char>& among) {
    std::vector<char> out(ne, 0);
    for (int e = 0; e < ne; ++e) {
      bool side[2] = {false, false}, other_way = false;
      for (const auto& [g, s] : neighbours[e]) {
        side[s] = side[s] || among[g];
        other_way = other_way || convex[g] != convex[e];
      }
      out[e] = side[0] && side[1] && other_way;
    }
    return out;
  };
  // Twice: the flanked edges flanked by flanked edges, so that a corrugation takes at least five
  // lines side by side. Once would take a short rib or a narrow groove (three or four lines within
  // the spacing of each other): couplingdown at 5000 quads had 507 such edges, and released they
  // took its Hausdorff distance from 1.6 to 9.7 %.
  const std::vector<char> inner = flanked(flanked(sharp));
  std::vector<double> length(ne, 0.0);
  std::map<int, std::array<double, 2>> length_of_line;  // relief length, total length
  for (int e = 0; e < ne; ++e) {
    if (!sharp[e]) continue;
    length[e] = mesh.calc_edge_length(OpenMesh::EdgeHandle(e));
    auto& sums = length_of_line[line[e]];
    sums[1] += length[e];
    if (inner[e]) sums[0] += length[e];
  }
  double relief_length = 0, sharp_length = 0;
  for (int e = 0; e < ne; ++e)
    if (sharp[e]) {
      const auto& sums = length_of_line[line[e]];
      relief[e] = sums[0] > 0 && sums[0] >= 0.5 * sums[1] && sums[1] >= line_length * h;
      sharp_length += length[e];
      if (relief[e]) relief_length += length[e];
    }
  if (relief_length < share * sharp_length) std::fill(relief.begin(), relief.end(), 0);
  return relief;
}

}  // namespace qr
