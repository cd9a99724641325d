#include "field/features.h"

#include "field/union_find.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace qr {

double dihedral_angle(const TriMesh& mesh, OpenMesh::EdgeHandle e) {
  if (mesh.is_boundary(e)) return std::numbers::pi;
  const Vec3 a = mesh.calc_face_normal(mesh.face_handle(mesh.halfedge_handle(e, 0)));
  const Vec3 b = mesh.calc_face_normal(mesh.face_handle(mesh.halfedge_handle(e, 1)));
  return std::atan2(OpenMesh::cross(a, b).norm(), OpenMesh::dot(a, b));
}

std::vector<int> sharp_lines(const TriMesh& mesh, const std::vector<char>& sharp, double line_turn_deg) {
  const int ne = static_cast<int>(mesh.n_edges());
  std::vector<int> parent(ne);
  for (int e = 0; e < ne; ++e) parent[e] = e;
  auto root = [&](int e) {
    while (parent[e] != e) e = parent[e] = parent[parent[e]];
    return e;
  };
  const double straight = std::cos(line_turn_deg * std::numbers::pi / 180);
  for (auto v : mesh.vertices()) {
    std::vector<std::pair<int, Vec3>> incident;  // sharp edges at v, unit vectors away from v
    for (auto h : mesh.voh_range(v))
      if (sharp[mesh.edge_handle(h).idx()]) {
        const Vec3 d = mesh.point(mesh.to_vertex_handle(h)) - mesh.point(v);
        incident.push_back({mesh.edge_handle(h).idx(), d / d.norm()});
      }
    for (size_t i = 0; i < incident.size(); ++i)
      for (size_t j = i + 1; j < incident.size(); ++j)
        if (-OpenMesh::dot(incident[i].second, incident[j].second) >= straight)
          parent[root(incident[i].first)] = root(incident[j].first);
  }
  for (int e = 0; e < ne; ++e) parent[e] = sharp[e] ? root(e) : -1;
  return parent;
}

namespace {

// coarse_creases on a given set of sharp edges.
std::vector<char> creases_of(const TriMesh& mesh, const std::vector<char>& sharp, double line_turn_deg, double min_length) {
  const int ne = static_cast<int>(mesh.n_edges());
  const std::vector<int> line = sharp_lines(mesh, sharp, line_turn_deg);
  // Per line: its length, and how many of its edges end at each vertex (a closed line ends nowhere:
  // every vertex of it holds two of its edges, or more where it crosses itself).
  std::vector<double> length(ne, 0.0);
  std::vector<std::vector<int>> ends(ne);  // per line root: the vertices holding exactly one of its edges
  for (auto v : mesh.vertices()) {
    std::vector<int> roots;
    for (auto e : mesh.ve_range(v))
      if (sharp[e.idx()]) roots.push_back(line[e.idx()]);
    std::sort(roots.begin(), roots.end());
    for (size_t i = 0; i < roots.size(); ++i)
      if ((i == 0 || roots[i - 1] != roots[i]) && (i + 1 == roots.size() || roots[i + 1] != roots[i]))
        ends[roots[i]].push_back(v.idx());
  }
  for (auto e : mesh.edges())
    if (sharp[e.idx()]) length[line[e.idx()]] += mesh.calc_edge_length(e);
  std::vector<char> crease(ne, 0);
  for (int e = 0; e < ne; ++e)
    if (sharp[e]) crease[e] = ends[line[e]].empty() || length[line[e]] >= min_length;
  return crease;
}

}  // namespace

std::vector<char> sharp_edges(const TriMesh& mesh, double feature_angle_deg) {
  const double threshold = feature_angle_deg * std::numbers::pi / 180;
  std::vector<char> sharp(mesh.n_edges(), 0);
  for (auto e : mesh.edges()) sharp[e.idx()] = !mesh.is_boundary(e) && dihedral_angle(mesh, e) > threshold;
  return sharp;
}

std::vector<char> coarse_creases(const TriMesh& mesh, double feature_angle_deg, double line_turn_deg,
                                 double min_length) {
  return creases_of(mesh, sharp_edges(mesh, feature_angle_deg), line_turn_deg, min_length);
}

std::vector<char> continuing_bends(const TriMesh& mesh, const std::vector<char>& crease, double line_turn_deg,
                                   double radius, double share) {
  const std::vector<int> line = sharp_lines(mesh, crease, line_turn_deg);
  const double cross = 0.5;  // cos 60 degrees: a face counts when its centroid lies near the cross direction
  std::vector<int> face_mark(mesh.n_faces(), -1);
  int walk = 0;
  // How far the surface beyond side `side` of e turns on past e's own angle, relative to it.
  auto goes_on = [&](OpenMesh::EdgeHandle e, int side) {
    const double angle = dihedral_angle(mesh, e);
    const Vec3 middle = mesh.calc_edge_midpoint(e);
    const auto h = mesh.halfedge_handle(e, 0);
    Vec3 along = mesh.point(mesh.to_vertex_handle(h)) - mesh.point(mesh.from_vertex_handle(h));
    along /= along.norm();
    const Vec3 before = mesh.calc_face_normal(mesh.face_handle(mesh.halfedge_handle(e, 1 - side)));
    const auto start = mesh.face_handle(mesh.halfedge_handle(e, side));
    std::vector<OpenMesh::FaceHandle> region{start};
    face_mark[start.idx()] = ++walk;
    double further = 0;
    for (size_t i = 0; i < region.size(); ++i)  // breadth first: the region grows while it is read
      for (auto fh : mesh.fh_range(region[i])) {
        const auto o = mesh.edge_handle(fh);
        if (mesh.is_boundary(o) || (crease[o.idx()] && line[o.idx()] == line[e.idx()])) continue;
        const auto g = mesh.opposite_face_handle(fh);
        const Vec3 offset = mesh.calc_face_centroid(g) - middle;
        if (face_mark[g.idx()] == walk || offset.norm() > radius) continue;
        face_mark[g.idx()] = walk;
        region.push_back(g);
        if (std::abs(OpenMesh::dot(offset, along)) > cross * offset.norm()) continue;
        const double turn = std::acos(std::clamp(OpenMesh::dot(before, mesh.calc_face_normal(g)), -1.0, 1.0));
        further = std::max(further, turn - angle);
      }
    return further / angle;
  };
  const int ne = static_cast<int>(mesh.n_edges());
  std::vector<std::vector<double>> ratios(ne);  // per line root
  for (auto e : mesh.edges())
    if (crease[e.idx()]) ratios[line[e.idx()]].push_back(std::max(goes_on(e, 0), goes_on(e, 1)));
  std::vector<char> line_bends(ne, 0);  // per line root: its median ratio is at least the share
  for (std::vector<double>& r : ratios)
    if (!r.empty()) {
      std::nth_element(r.begin(), r.begin() + r.size() / 2, r.end());
      line_bends[&r - ratios.data()] = r[r.size() / 2] >= share;
    }
  std::vector<char> bends(ne, 0);
  for (int e = 0; e < ne; ++e) bends[e] = crease[e] && line_bends[line[e]];
  return bends;
}

std::vector<char> smooth_tessellations(const TriMesh& mesh, const std::vector<char>& sharp, const FeatureOptions& options) {
  const int nf = static_cast<int>(mesh.n_faces());
  std::vector<char> smooth(nf, 0);
  if (options.fold_share <= 0) return smooth;
  // Border edges take no part: they would join fold lines into long ones.
  std::vector<char> interior = sharp;
  for (auto e : mesh.edges()) interior[e.idx()] &= !mesh.is_boundary(e);
  UnionFind components(nf);
  for (auto e : mesh.edges())
    if (!mesh.is_boundary(e))
      components.unite(mesh.face_handle(mesh.halfedge_handle(e, 0)).idx(), mesh.face_handle(mesh.halfedge_handle(e, 1)).idx());
  const std::vector<char> crease = creases_of(mesh, interior, options.line_turn_deg, options.weak_line_length);
  const double band = (options.feature_angle_deg + options.band_deg) * std::numbers::pi / 180;
  // Per component (its representative face): sharp, fold and in-band length, area.
  std::vector<double> sharp_length(nf, 0.0), fold_length(nf, 0.0), band_length(nf, 0.0), area(nf, 0.0);
  for (auto f : mesh.faces()) area[components.find(f.idx())] += mesh.calc_face_area(f);
  for (auto e : mesh.edges()) {
    if (!interior[e.idx()]) continue;
    const int c = components.find(mesh.face_handle(mesh.halfedge_handle(e, 0)).idx());
    const double length = mesh.calc_edge_length(e);
    sharp_length[c] += length;
    if (!crease[e.idx()]) fold_length[c] += length;
    if (dihedral_angle(mesh, e) < band) band_length[c] += length;
  }
  for (int f = 0; f < nf; ++f) {
    const int c = components.find(f);
    smooth[f] = sharp_length[c] > 0 && fold_length[c] >= options.fold_share * sharp_length[c] &&
                fold_length[c] >= options.fold_length * std::sqrt(area[c]) &&
                band_length[c] >= options.band_share * sharp_length[c];
  }
  return smooth;
}

Features detect_features(const TriMesh& mesh, int N, const FeatureOptions& options) {
  Features out;
  const int ne = static_cast<int>(mesh.n_edges());
  const double threshold = options.feature_angle_deg * std::numbers::pi / 180;
  // Strength orders the lines at a corner: borders first, then sharper edges (ties by number).
  std::vector<double> strength(ne, 0.0);
  std::vector<char> sharp(ne, 0);
  OpenMesh::VPropHandleT<char> on_phong;
  const bool smoothed = mesh.get_property_handle(on_phong, kOnPhongSurface);
  auto on_smoothed_surface = [&](OpenMesh::EdgeHandle e) {
    const auto h = mesh.halfedge_handle(e, 0);
    return smoothed && (mesh.property(on_phong, mesh.from_vertex_handle(h)) || mesh.property(on_phong, mesh.to_vertex_handle(h)));
  };
  for (auto e : mesh.edges()) {
    const bool border = mesh.is_boundary(e);
    if (border && !options.borders) continue;
    const double angle = dihedral_angle(mesh, e);
    if (!border && (!(angle > threshold) || on_smoothed_surface(e))) continue;
    sharp[e.idx()] = 1;
    strength[e.idx()] = border ? 2 * std::numbers::pi : angle;
  }
  const std::vector<int> line = sharp_lines(mesh, sharp, options.line_turn_deg);
  auto root = [&](int e) { return line[e]; };
  // On a smooth tessellation only the creases the surface does not bend on beyond are candidates.
  // Lines of interior edges only, as conditioning's: a fold reaching a border is no longer line.
  std::vector<char> fold(ne, 0);
  {
    std::vector<char> interior = sharp;
    for (auto e : mesh.edges()) interior[e.idx()] &= !mesh.is_boundary(e);
    out.smooth_tessellation = smooth_tessellations(mesh, interior, options);
    const std::vector<char>& smooth = out.smooth_tessellation;
    std::vector<char> smooth_crease = creases_of(mesh, interior, options.line_turn_deg, options.weak_line_length);
    for (auto e : mesh.edges()) {
      if (!interior[e.idx()] || !smooth[mesh.face_handle(mesh.halfedge_handle(e, 0)).idx()]) {
        smooth_crease[e.idx()] = 0;
        continue;
      }
      fold[e.idx()] = !smooth_crease[e.idx()];
    }
    const double bend_radius = options.bend_radius > 0 ? options.bend_radius : options.min_line_length;
    if (bend_radius > 0) {
      const std::vector<char> bends =
          continuing_bends(mesh, smooth_crease, options.line_turn_deg, bend_radius, options.bend_share);
      for (int e = 0; e < ne; ++e) fold[e] |= bends[e];
    }
  }
  std::vector<int> line_size(ne, 0);
  std::vector<double> line_length(ne, 0.0), line_strength(ne, 0.0);
  for (auto e : mesh.edges())
    if (sharp[e.idx()]) {
      const int r = root(e.idx());
      ++line_size[r], line_length[r] += mesh.calc_edge_length(e);
      line_strength[r] = std::max(line_strength[r], strength[e.idx()]);
    }
  const double strong = options.strong_angle_deg * std::numbers::pi / 180;
  // Surroundings of an interior edge: the other edges of its two faces, off its line.
  auto surroundings = [&](OpenMesh::EdgeHandle e) {
    double sum = 0;
    int count = 0;
    for (int side = 0; side < 2; ++side)
      for (auto o : mesh.fe_range(mesh.face_handle(mesh.halfedge_handle(e, side))))
        if (o != e && !(sharp[o.idx()] && root(o.idx()) == root(e.idx())))
          sum += mesh.is_boundary(o) ? 0.0 : dihedral_angle(mesh, o), ++count;
    return count > 0 ? sum / count : 0.0;
  };
  // A short line (below weak_line_length, admitted by being strong) is a crease at the scale of the
  // output only if it separates the surface near it: walking from the face on one side of an edge
  // to the face on the other, without crossing the line, a long line, or an edge nearly as sharp
  // as this one (another crease at a CAD corner), takes a detour farther than `radius` from the
  // edge's midpoint (faces whose centroid is farther are not entered). A fold at a smooth shape's
  // tip is walked around: a coarse organic mesh refined by conditioning keeps its sharper facet
  // edges in place, each split into a few edges at the quads' scale h, so at a horn's tip a
  // 75-degree facet edge is a line of 4 edges, 1.7 h long, with 20- to 30-degree neighbours; the
  // length and one-ring contrast tests pass it (spot_lowres at 2000 quads: 201 feature edges).
  // Radius: 2/3 of min_line_length (auto_field: 2 h); no test without a line length.
  const double radius = 2.0 / 3.0 * options.min_line_length, nearly = 0.95;
  std::vector<int> face_mark(mesh.n_faces(), -1);
  auto separates = [&](OpenMesh::EdgeHandle e) {
    const int r = root(e.idx());
    const Vec3 middle = mesh.calc_edge_midpoint(e);
    const auto start = mesh.face_handle(mesh.halfedge_handle(e, 0)), goal = mesh.face_handle(mesh.halfedge_handle(e, 1));
    std::vector<OpenMesh::FaceHandle> region{start};
    face_mark[start.idx()] = e.idx();
    for (size_t i = 0; i < region.size(); ++i)  // breadth first: the region grows while it is read
      for (auto h : mesh.fh_range(region[i])) {
        const auto o = mesh.edge_handle(h);
        if (mesh.is_boundary(o)) continue;
        if (sharp[o.idx()] && (root(o.idx()) == r || line_length[root(o.idx())] >= options.weak_line_length)) continue;
        if (dihedral_angle(mesh, o) >= nearly * strength[e.idx()]) continue;
        const auto g = mesh.opposite_face_handle(h);
        if (g == goal) return false;
        if (face_mark[g.idx()] == e.idx() || (mesh.calc_face_centroid(g) - middle).norm() > radius) continue;
        face_mark[g.idx()] = e.idx();
        region.push_back(g);
      }
    return true;
  };
  out.is_feature.assign(ne, 0);
  for (auto e : mesh.edges()) {
    const int i = e.idx();
    if (!sharp[i]) continue;
    if (fold[i]) {
      ++out.smooth_folds;
      continue;
    }
    if (!mesh.is_boundary(e)) {
      // Strong edges need half the line (a fold of a scan is one or two edges long).
      const double part = strength[i] > strong ? 0.5 : 1.0;
      const int r = root(i);
      if (line_size[r] < part * options.min_line_edges || line_length[r] < part * options.min_line_length) continue;
      if (line_strength[r] <= strong && line_length[r] < options.weak_line_length) continue;
      if (strength[i] < options.contrast * surroundings(e)) continue;
      if (radius > 0 && line_length[r] < options.weak_line_length && !separates(e)) continue;
    }
    out.is_feature[i] = 1;
    out.edges.push_back(i);
  }
  auto stronger = [&](int a, int b) { return strength[a] != strength[b] ? strength[a] > strength[b] : a < b; };

  // Corners: at each vertex, keep the incident feature edges strongest first, releasing any whose
  // angle to a kept one is not near a multiple of 2pi/N. The angle is taken between the 3D edge
  // vectors, which at a corner of a flat-sided part equals the angle on the surface. Two border
  // edges never clash: a border vertex carries no index in the design (design.h), so the field can
  // follow both, turning with the border or keeping its direction and making a quad corner there;
  // releasing one let the field leave the border wherever it turned 20-70 degrees and the grid
  // lines cut it in staircase steps (plane_holes at 5000 quads: 327 releases for 341 border edges).
  const double period = 2 * std::numbers::pi / N, tolerance = options.corner_tolerance_deg * std::numbers::pi / 180;
  std::vector<char>& released = out.released;
  released.assign(ne, 0);
  for (auto v : mesh.vertices()) {
    std::vector<int> incident;
    for (auto e : mesh.ve_range(v))
      if (out.is_feature[e.idx()]) incident.push_back(e.idx());
    if (incident.size() < 2) continue;
    std::sort(incident.begin(), incident.end(), stronger);
    auto away = [&](int e) {
      const auto h = mesh.halfedge_handle(mesh.edge_handle(e), 0);
      const auto from = mesh.from_vertex_handle(h), to = mesh.to_vertex_handle(h);
      const Vec3 d = from == v ? mesh.point(to) - mesh.point(v) : mesh.point(from) - mesh.point(v);
      return d / d.norm();
    };
    std::vector<int> kept;
    for (int e : incident) {
      int clash = -1;
      double clash_angle = 0;
      for (int k : kept) {
        if (mesh.is_boundary(mesh.edge_handle(e)) && mesh.is_boundary(mesh.edge_handle(k))) continue;
        const double angle = std::acos(std::clamp(OpenMesh::dot(away(e), away(k)), -1.0, 1.0));
        if (std::abs(angle - period * std::round(angle / period)) > tolerance) {
          clash = k, clash_angle = angle;
          break;
        }
      }
      if (clash < 0) {
        kept.push_back(e);
        continue;
      }
      released[e] = 1;
      out.conflicts.push_back({FeatureConflict::corner, v.idx(), clash, e, -1, clash_angle * 180 / std::numbers::pi});
    }
  }

  // Each face beside a feature edge follows its strongest edge that is not released; another
  // feature edge of the face more than 1 degree off a multiple of 2pi/N is a face conflict.
  constexpr double exact = std::numbers::pi / 180;
  auto vector_of = [&](int e) {
    const auto h = mesh.halfedge_handle(mesh.edge_handle(e), 0);
    return mesh.point(mesh.to_vertex_handle(h)) - mesh.point(mesh.from_vertex_handle(h));
  };
  out.constraining_edge.assign(mesh.n_faces(), -1);
  for (auto f : mesh.faces()) {
    int best = -1;
    for (auto e : mesh.fe_range(f))
      if (out.is_feature[e.idx()] && !released[e.idx()] && (best < 0 || stronger(e.idx(), best))) best = e.idx();
    if (best < 0) continue;
    out.constraining_edge[f.idx()] = best;
    const Vec3 d = vector_of(best);
    out.directions.push_back({f.idx(), d});
    for (auto e : mesh.fe_range(f)) {
      if (!out.is_feature[e.idx()] || released[e.idx()] || e.idx() == best) continue;
      const Vec3 o = vector_of(e.idx());
      const double angle = std::acos(std::clamp(OpenMesh::dot(d, o) / (d.norm() * o.norm()), -1.0, 1.0));
      if (std::abs(angle - period * std::round(angle / period)) <= exact) continue;
      // The shared vertex of the two edges.
      const OpenMesh::HalfedgeHandle hb = mesh.halfedge_handle(mesh.edge_handle(best), 0), he = mesh.halfedge_handle(e, 0);
      int shared = mesh.from_vertex_handle(hb).idx();
      if (shared != mesh.from_vertex_handle(he).idx() && shared != mesh.to_vertex_handle(he).idx())
        shared = mesh.to_vertex_handle(hb).idx();
      double inner = angle * 180 / std::numbers::pi;
      inner = std::min(inner, 180 - inner);
      out.conflicts.push_back({FeatureConflict::face, shared, best, e.idx(), f.idx(), inner});
    }
  }
  return out;
}

}  // namespace qr
