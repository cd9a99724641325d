// Borders and topology through extraction: every border loop of the input stays a border loop of
// the output with its vertices on the input border, singular regions touching the border are
// closed up to it, holes smaller than a cell stay holes; the Euler characteristic, border loops,
// components and genus are the input's (disk with holes, a closed genus-4 polycube). With the
// automatic field and the integer-grid map, borders that turn by 45 degrees are held exactly and
// the output's border vertices of valence 2 and 4 are the field's border corners; a border kink the
// map runs straight through is no output vertex.
#include "field/auto_field.h"
#include "field/report.h"
#include "param/integer_grid_map.h"
#include "remesh/extract.h"
#include "remesh/metrics.h"
#include "remesh/subdivision.h"
#include "tests/remesh/synthetic.h"
#include "tests/shapes.h"

#include <catch2/catch.hpp>

#include <cmath>
#include <functional>
#include <numbers>
#include <set>

using namespace qr;

namespace {

// Planar parameterization uv = xy / h + shift; `singular(centroid)` flags faces.
Parameterization planar(const TriMesh& mesh, double h, const std::function<bool(const Vec3&)>& singular,
                        UV shift = {0.13, 0.37}) {
  return test::make_param(
      mesh, [&](int, int v) { const Vec3 p = mesh.point(TriMesh::VertexHandle(v)); return UV{p[0] / h + shift.u, p[1] / h + shift.v}; },
      [&](int f) { return singular(mesh.calc_face_centroid(TriMesh::FaceHandle(f))); }, h);
}

double segment_distance(const Vec3& p, const Vec3& a, const Vec3& b) {
  const double t = std::clamp(OpenMesh::dot(p - a, b - a) / (b - a).sqrnorm(), 0.0, 1.0);
  return (a + (b - a) * t - p).norm();
}

// Largest distance of an output border vertex (on an edge of one face only) to the input border.
double border_vertex_distance(const QuadMesh& q, const TriMesh& mesh) {
  std::set<std::pair<int, int>> directed;
  for (const auto& f : q.faces)
    for (size_t i = 0; i < f.size(); ++i) directed.insert({f[i], f[(i + 1) % f.size()]});
  double worst = 0;
  for (const auto& [a, b] : directed) {
    if (directed.count({b, a})) continue;
    for (int v : {a, b}) {
      double d = 1e300;
      for (auto e : mesh.edges())
        if (mesh.is_boundary(e)) d = std::min(d, segment_distance(q.points[v], mesh.point(e.v0()), mesh.point(e.v1())));
      worst = std::max(worst, d);
    }
  }
  return worst;
}

struct Expected {
  int euler, borders, components, genus;
};

Expected expected_topology(const TriMesh& mesh, int components, int genus) {
  int borders = 0;
  std::set<int> seen;
  for (auto h : mesh.halfedges()) {
    if (!mesh.is_boundary(h) || seen.count(h.idx())) continue;
    ++borders;
    for (auto c = h; !seen.count(c.idx()); c = mesh.next_halfedge_handle(c)) seen.insert(c.idx());
  }
  return {int(mesh.n_vertices()) - int(mesh.n_edges()) + int(mesh.n_faces()), borders, components, genus};
}

void check_topology(const QuadMesh& q, const TriMesh& mesh, const ExtractStats& stats, const Expected& in) {
  const QuadMetrics m = quad_metrics(q, &mesh);
  CHECK(stats.valid);
  CHECK(stats.lost_borders == 0);
  CHECK(m.euler == in.euler);
  CHECK(m.borders == in.borders);
  CHECK(m.components == in.components);
  CHECK(m.genus == in.genus);
  CHECK(m.nonmanifold_edges == 0);
  CHECK(m.flipped_faces == 0);
  CHECK(check_subdivision_topology(q).valid);
}

// The flat region between two regular octagons of circumradius `inner` x `step` and `outer` x
// `step` (inner 0: the whole octagon), triangulated ring by ring: ring k has 8 k vertices, k per
// side. Every border vertex where two sides meet turns by 45 degrees, which a cross field can
// neither follow nor cross at a multiple of 90 degrees.
TriMesh octagon_ring(int inner, int outer, double step) {
  std::vector<Vec3> points;
  std::vector<int> first;  // per ring, its first vertex
  for (int k = inner; k <= outer; ++k) {
    first.push_back(static_cast<int>(points.size()));
    if (k == 0) points.push_back({0, 0, 0});
    for (int s = 0; s < 8 && k > 0; ++s) {
      const double a = std::numbers::pi / 4 * s, b = std::numbers::pi / 4 * (s + 1);
      const Vec3 c0(std::cos(a), std::sin(a), 0), c1(std::cos(b), std::sin(b), 0);
      for (int i = 0; i < k; ++i) points.push_back((c0 + (c1 - c0) * (double(i) / k)) * (k * step));
    }
  }
  auto at = [&](int k, int j) { return first[k - inner] + (k == 0 ? 0 : j % (8 * k)); };
  std::vector<std::array<int, 3>> triangles;
  for (int k = std::max(inner, 0) + 1; k <= outer; ++k)
    for (int s = 0; s < 8; ++s)
      for (int i = 0; i < k; ++i) {
        triangles.push_back({at(k - 1, s * (k - 1) + i), at(k, s * k + i), at(k, s * k + i + 1)});
        if (i + 1 < k) triangles.push_back({at(k - 1, s * (k - 1) + i), at(k, s * k + i + 1), at(k - 1, s * (k - 1) + i + 1)});
      }
  return mesh_from_triangles(points, triangles);
}

}  // namespace

TEST_CASE("disk with holes: every border kept, border vertices on the input border, chi kept", "[extract][border]") {
  const int holes = 4;
  const TriMesh mesh = make_disk_with_holes(8, holes);  // holes of side 1, one apart
  const Expected in = expected_topology(mesh, 1, 0);
  REQUIRE(in.euler == 1 - holes);
  REQUIRE(in.borders == holes + 1);
  // h = 0.15, 0.4: iso-lines cross every hole; h = 2 with iso-lines at x, y = 2k + 1/2: each hole
  // lies inside one cell, whose quad becomes four quads around it.
  for (const double h : {0.15, 0.4, 2.0}) {
    ExtractStats stats;
    const UV shift = h > 1 ? UV{0.75, 0.75} : UV{0.13, 0.37};
    const QuadMesh q = extract_quads(mesh, planar(mesh, h, [](const Vec3&) { return false; }, shift), &stats);
    INFO("h = " << h);
    check_topology(q, mesh, stats, in);
    CHECK(border_vertex_distance(q, mesh) < 1e-9);
    CHECK(stats.small_holes == (h > 1 ? holes : 0));
    const QuadMetrics m = quad_metrics(q, &mesh);
    CHECK(m.degenerate_faces == 0);
    // The iso-lines are h / 4 from the outer border: its cuts merge into the grid points, leaving one
    // row of cells, each around a hole, which becomes four quads.
    if (h > 1) CHECK(m.faces_by_size == std::map<int, int>{{4, 4 * holes}});
  }
}

TEST_CASE("singular regions touching the border are closed up to it; holes inside them stay holes", "[extract][border]") {
  const int holes = 3;
  const TriMesh mesh = make_disk_with_holes(8, holes);
  const Expected in = expected_topology(mesh, 1, 0);
  // Holes are the unit squares centred at (2k + 1.5, 1.5) in [0, 7] x [0, 3].
  auto near_square = [](const Vec3& p, double cx, double cy, double r) {
    return std::max(std::abs(p[0] - cx), std::abs(p[1] - cy)) < 0.5 + r;
  };
  const std::vector<std::pair<const char*, std::function<bool(const Vec3&)>>> cases = {
      {"a region on the outer border", [](const Vec3& p) { return (p - Vec3(3.6, 0, 0)).norm() < 0.55; }},
      {"a strip joining two holes", [](const Vec3& p) { return p[0] > 1.8 && p[0] < 3.2 && std::abs(p[1] - 1.5) < 0.3; }},
      {"a strip joining a hole to the outer border", [](const Vec3& p) { return std::abs(p[0] - 1.5) < 0.25 && p[1] < 1.2; }},
      {"a region around a whole hole", [&](const Vec3& p) { return near_square(p, 5.5, 1.5, 0.35); }},
      {"all three", [&](const Vec3& p) {
         return (p - Vec3(3.6, 0, 0)).norm() < 0.55 || (p[0] > 1.8 && p[0] < 3.2 && std::abs(p[1] - 1.5) < 0.3) ||
                near_square(p, 5.5, 1.5, 0.35);
       }}};
  for (const double h : {0.2, 0.45})
    for (const auto& [name, singular] : cases) {
      ExtractStats stats;
      const QuadMesh q = extract_quads(mesh, planar(mesh, h, singular), &stats);
      INFO(name << ", h = " << h);
      check_topology(q, mesh, stats, in);
      CHECK(border_vertex_distance(q, mesh) < 1e-9);
      CHECK(stats.open_regions >= 1);
      // Closed, not left open: every input point is less than a cell from the output's faces.
      const QuadMetrics m = quad_metrics(q, &mesh);
      CHECK(m.input_to_quads * m.diagonal / 100 < h);
    }
}

TEST_CASE("a closed genus-4 polycube keeps its genus", "[extract][topology]") {
  // A 9 x 3 x 1 slab of unit voxels with four voxel holes: genus 4, chi = -6.
  const int resolution = 4, N = 2;  // N grid units per voxel side; the corners' rings stay apart
  const TriMesh mesh = shape_detail::polycube_surface(9, 3, 1, resolution, 1.0,
                                                      [](int x, int y, int) { return !(y == 1 && x % 2 == 1); });
  const Expected in = expected_topology(mesh, 1, 4);
  REQUIRE(in.euler == -6);
  // Per face the chart of its axis-aligned plane, oriented with the outward normal; faces around
  // the polycube's corners (cone angle != 2 pi) are singular.
  auto chart = [&](int f, int v) {
    const Vec3 n = mesh.calc_face_normal(TriMesh::FaceHandle(f)), p = mesh.point(TriMesh::VertexHandle(v)) * N;
    const int axis = std::abs(n[0]) > 0.5 ? 0 : std::abs(n[1]) > 0.5 ? 1 : 2;
    const double a = p[(axis + 1) % 3], b = p[(axis + 2) % 3];
    return n[axis] > 0 ? UV{a, b} : UV{b, a};
  };
  std::vector<bool> cone(mesh.n_vertices(), false);
  for (auto v : mesh.vertices()) {
    double angle = 0;
    for (auto h : mesh.vih_range(v)) angle += mesh.calc_sector_angle(h);
    cone[v.idx()] = std::abs(angle - 2 * M_PI) > 1e-6;
  }
  auto singular = [&](int f) {
    for (auto v : mesh.fv_range(TriMesh::FaceHandle(f)))
      if (cone[v.idx()]) return true;
    return false;
  };
  ExtractStats stats;
  const QuadMesh q = extract_quads(mesh, test::make_param(mesh, chart, singular, 1.0 / N), &stats);
  check_topology(q, mesh, stats, in);
  const QuadMetrics m = quad_metrics(q, &mesh);
  CHECK(m.faces_by_size.size() == 1);  // all quads
  CHECK(m.input_to_quads < 1e-3);
}

TEST_CASE("a border kink the map runs straight through on an iso-line is no output vertex", "[extract][border]") {
  // A flat square of 20 x 20 cells whose bottom border has a notch: its middle vertex pulled down
  // by 1.2 cells, so the border turns by 100 degrees there and by 50 beside it. The map is the
  // square's own grid (uv from the undisplaced points): the bottom border lies on the iso-line
  // v = 0, straight through the three kinks, which sit at non-integer u. Kept as output vertices
  // they split three quads' border sides into pentagons.
  TriMesh mesh = test::flat_square(20, 0.25);
  std::vector<Vec3> grid(mesh.n_vertices());
  for (auto v : mesh.vertices()) grid[v.idx()] = mesh.point(v);
  const auto notch = TriMesh::VertexHandle(10);  // bottom row, x = 2.5
  REQUIRE(mesh.point(notch)[1] == 0.0);
  mesh.set_point(notch, mesh.point(notch) + Vec3(0, -0.3, 0));
  const double h = 0.5;
  const Parameterization param = test::make_param(
      mesh, [&](int, int v) { return UV{grid[v][0] / h + 0.13, grid[v][1] / h}; }, [](int) { return false; }, h);
  ExtractStats stats;
  const QuadMesh q = extract_quads(mesh, param, &stats);
  check_topology(q, mesh, stats, expected_topology(mesh, 1, 0));
  CHECK(stats.straight_border_corners == 3);
  CHECK(border_vertex_distance(q, mesh) < 1e-9);
  const QuadMetrics m = quad_metrics(q, &mesh);
  CHECK(m.faces_by_size == std::map<int, int>{{4, 100}});
  CHECK(m.irregular_interior == 0);
  CHECK(m.border_valence == std::map<int, int>{{2, 4}, {3, 36}});
  for (const Vec3& p : q.points) CHECK((p - mesh.point(notch)).norm() > 1e-6);
}

TEST_CASE("octagonal borders are held and their quad corners are the field's border corners", "[extract][border][auto]") {
  // Before border edges were always followed, each 45-degree turn released one border edge (16
  // corner conflicts on the annulus, 8 on the disk): the field left the border there and the
  // integer-grid map cut it in staircase steps.
  for (const int inner : {0, 4}) {
    const TriMesh mesh = octagon_ring(inner, 12, 0.25);
    const double h = 0.35;
    INFO("inner ring " << inner);
    AutoFieldOptions options;
    options.target_edge_length = h;
    const AutoFieldResult r = auto_field(mesh, options);
    CHECK(r.features.conflicts.empty());
    CHECK(r.stats.feature_edges == r.stats.border_edges);
    CHECK(r.stats.aligned_fraction == 1.0);
    IgmOptions igm;
    igm.edge_length = h;
    igm.feature_edge.assign(r.features.is_feature.begin(), r.features.is_feature.end());
    IgmStats igm_stats;
    const Parameterization param = integer_grid_map(mesh, r.design.frames, r.design.field, igm, &igm_stats);
    ExtractOptions extract;
    extract.singularities = singularities(mesh, r.design.frames, r.design.field);
    ExtractStats stats;
    const QuadMesh q = extract_quads(mesh, param, extract, &stats);
    check_topology(q, mesh, stats, expected_topology(mesh, 1, 0));
    CHECK(border_vertex_distance(q, mesh) < 1e-9);
    const QuadMetrics m = quad_metrics(q, &mesh);
    const std::vector<Singularity> corners = border_corners(mesh, r.design.frames, r.design.field);
    const nlohmann::json check = border_corner_check(m, corners);
    INFO(check.dump() << ", " << extract.singularities.size() << " singularities, " << m.faces << " faces");
    // The field turns by a whole number of quarter turns along each border loop: net +4 corners on
    // the outer octagon, -4 on the hole, with as many singularities inside as the rest needs.
    int net = 0;
    for (const Singularity& c : corners) net += c.numerator;
    int inside = 0;
    for (const Singularity& s : extract.singularities) inside += s.numerator;
    CHECK(net + inside == 4 * (inner == 0 ? 1 : 0));
    CHECK(check["missing"] == 0);
    // The disk's field turns with the border at every 45-degree vertex (4 singularities inside)
    // and its quads have no border vertex off valence 3. Around the hole (circumradius 1, under 3
    // quads) each stretch between two corners bends by 45 degrees: 3 border vertices of valence 2
    // or 4 beyond the 4 concave corners (10 while the octagon's vertices that the map runs
    // straight through were kept as output vertices).
    CHECK(check["excess"] <= (inner == 0 ? 0 : 4));
  }
}
