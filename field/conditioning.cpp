// Input conditioning with CGAL's Polygon Mesh Processing. The steps, each counted in the report:
//   soup:  merge duplicate points, simplify polygons with repeated vertices, split pinched
//          polygons, remove polygons of < 3 vertices and duplicate polygons, remove isolated
//          points, orient (cutting non-manifold edges and vertices apart);
//   mesh:  triangulate polygons, split remaining non-manifold vertices, remove exactly degenerate
//          faces, drop junk components (all faces of zero area, or too small for a quad of the
//          target size), remesh coarse or badly shaped components isotropically.
// The soup steps only run when load_mesh's checks refuse the input: a clean file keeps its vertex
// numbers (constraint files refer to them) unless components are dropped or remeshed.
// The result is always passed through load_mesh's own checks (mesh_from_soup), so "conditioned"
// means exactly "accepted by the loader".
#include "field/conditioning.h"
#include "field/features.h"
#include "field/fine_relief.h"
#include "field/union_find.h"

#include <CGAL/AABB_face_graph_triangle_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/compute_normal.h>
#include <CGAL/Polygon_mesh_processing/connected_components.h>
#include <CGAL/Polygon_mesh_processing/detect_features.h>
#include <CGAL/Polygon_mesh_processing/manifoldness.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/remesh.h>
#include <CGAL/Polygon_mesh_processing/repair_degeneracies.h>
#include <CGAL/Polygon_mesh_processing/repair_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/triangulate_faces.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <utility>

namespace qr {
namespace {

namespace PMP = CGAL::Polygon_mesh_processing;
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Surface = CGAL::Surface_mesh<Point>;
using Polygon = std::vector<std::size_t>;

void note(ConditioningReport& report, const std::string& key, long long count, const std::string& detail) {
  if (count > 0) report.changes.push_back({key, count, detail});
}

// Faults no repair can honestly undo: the loader's message for them stands.
void refuse_unrepairable(const std::string& path, const PolygonSoup& soup) {
  bool finite = true;
  for (const Vec3& p : soup.points) finite = finite && std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
  if (soup.n_faces() == 0 || !finite) mesh_from_soup(path, soup);  // throws: those are its first checks
  const long long n = static_cast<long long>(soup.points.size());
  for (int f = 0; f < soup.n_faces(); ++f)
    for (int k = 0; k < soup.face_size(f); ++k)
      if (const long long v = soup.corner(f, k); v < 0 || v >= n)
        throw InputError(path + ": face " + std::to_string(f) + " refers to vertex " + std::to_string(v) +
                         (n ? ", but vertices are 0.." + std::to_string(n - 1) : ", but there are no vertices") +
                         " (not repaired: the file is corrupt)");
}

// Counts what orient_polygon_soup does (it copies its visitor, hence the pointer).
struct OrientationCounts {
  std::set<std::pair<std::size_t, std::size_t>> non_manifold_edges;
  long long non_manifold_vertices = 0, duplicated_vertices = 0, reversed = 0;
};
struct OrientationVisitor : PMP::Default_orientation_visitor {
  OrientationCounts* counts;
  explicit OrientationVisitor(OrientationCounts* c) : counts(c) {}
  void non_manifold_edge(std::size_t a, std::size_t b, std::size_t) {
    counts->non_manifold_edges.insert(std::minmax(a, b));
  }
  void non_manifold_vertex(std::size_t, std::size_t) { ++counts->non_manifold_vertices; }
  void duplicated_vertex(std::size_t, std::size_t) { ++counts->duplicated_vertices; }
  void polygon_orientation_reversed(std::size_t) { ++counts->reversed; }
};

// The soup repairs, then the mesh. The per-step functions simplify_polygons_, split_pinched_ and
// remove_invalid_polygons_in_polygon_soup are the steps of repair_polygon_soup (CGAL 5.5, namespace
// internal), called one by one so that each can be counted.
Surface repair_soup(const PolygonSoup& soup, ConditioningReport& report) {
  std::vector<Point> points;
  points.reserve(soup.points.size());
  for (const Vec3& p : soup.points) points.emplace_back(p[0], p[1], p[2]);
  std::vector<Polygon> polygons(soup.n_faces());
  for (int f = 0; f < soup.n_faces(); ++f)
    for (int k = 0; k < soup.face_size(f); ++k) polygons[f].push_back(static_cast<std::size_t>(soup.corner(f, k)));

  const Kernel traits;
  const std::size_t isolated_before = [&] {
    std::vector<bool> used(points.size(), false);
    for (const Polygon& polygon : polygons)
      for (std::size_t v : polygon) used[v] = true;
    return static_cast<std::size_t>(std::count(used.begin(), used.end(), false));
  }();
  note(report, "duplicate_vertices_merged", PMP::merge_duplicate_points_in_polygon_soup(points, polygons),
       "vertices at the same position as an earlier one, merged into it");
  note(report, "faces_with_repeated_vertices_simplified",
       PMP::internal::simplify_polygons_in_polygon_soup(points, polygons, traits),
       "faces using a vertex twice in a row, the repetition removed");
  note(report, "pinched_faces_split", PMP::internal::split_pinched_polygons_in_polygon_soup(points, polygons, traits),
       "faces passing twice through a vertex, split there");
  note(report, "degenerate_faces_removed", PMP::internal::remove_invalid_polygons_in_polygon_soup(points, polygons),
       "faces with fewer than 3 distinct vertices, removed");
  note(report, "duplicate_faces_removed", PMP::merge_duplicate_polygons_in_polygon_soup(points, polygons),
       "faces with the same vertices as another (either orientation), removed");
  const std::size_t isolated = PMP::remove_isolated_points_in_polygon_soup(points, polygons);
  note(report, "isolated_vertices_removed", static_cast<long long>(isolated),
       "vertices used by no face (" + std::to_string(isolated_before) + " in the file, the rest left by merging)");

  OrientationCounts counts;
  PMP::orient_polygon_soup(points, polygons, CGAL::parameters::visitor(OrientationVisitor(&counts)));
  note(report, "faces_reoriented", counts.reversed, "faces reversed to agree with their neighbours");
  note(report, "non_manifold_edges_cut", static_cast<long long>(counts.non_manifold_edges.size()),
       "edges with more than 2 faces (or 2 faces in the same direction), cut apart");
  note(report, "non_manifold_vertices_split", counts.non_manifold_vertices,
       "vertices whose faces form several fans, split into one vertex per fan (" +
           std::to_string(counts.duplicated_vertices) + " vertices added)");

  Surface surface;
  PMP::polygon_soup_to_polygon_mesh(points, polygons, surface);
  long long polygons_left = 0;
  for (auto f : surface.faces()) polygons_left += surface.degree(f) > 3;
  // By hole filling (triangulate_hole_polyline), not by constrained Delaunay triangulation in the
  // polygon's mean plane: on a non-planar polygon whose projection folds onto itself, CGAL 5.5's CDT
  // dereferences a null pointer (found by fuzzing: tests/bad_inputs/nonplanar_polygon.obj).
  PMP::triangulate_faces(surface, CGAL::parameters::use_delaunay_triangulation(false));
  note(report, "polygons_triangulated", polygons_left, "faces of more than 3 vertices, triangulated (hole filling)");
  // A polygon hole filling cannot triangulate either (a zero normal, or a polyline folding onto
  // itself) stays a polygon, which the mesh repairs must not see: they assume triangles (found by
  // the fuzz replay, as a CGAL assertion in remove_degenerate_faces).
  std::vector<Surface::Face_index> untriangulated;
  for (auto f : surface.faces())
    if (surface.degree(f) > 3) untriangulated.push_back(f);
  for (auto f : untriangulated) CGAL::Euler::remove_face(surface.halfedge(f), surface);
  note(report, "untriangulable_polygons_removed", static_cast<long long>(untriangulated.size()),
       "faces of more than 3 vertices that could not be triangulated, removed");
  return surface;
}

// Exactly degenerate triangles (collinear corners) are collapsed or flipped away; that can pinch a
// vertex, hence the second split.
void repair_mesh(Surface& surface, ConditioningReport& report) {
  long long split = static_cast<long long>(PMP::duplicate_non_manifold_vertices(surface));
  const long long before = surface.number_of_faces();
  PMP::remove_degenerate_faces(surface);
  surface.collect_garbage();
  note(report, "collinear_faces_removed", before - static_cast<long long>(surface.number_of_faces()),
       "faces with collinear corners, collapsed (faces removed)");
  split += static_cast<long long>(PMP::duplicate_non_manifold_vertices(surface));
  note(report, "pinched_vertices_split", split, "non-manifold vertices of the mesh, split");
}

Surface surface_of(const TriMesh& mesh) {
  Surface surface;
  std::vector<Surface::Vertex_index> v;
  v.reserve(mesh.n_vertices());
  for (auto vh : mesh.vertices()) {
    const Vec3& p = mesh.point(vh);
    v.push_back(surface.add_vertex(Point(p[0], p[1], p[2])));
  }
  for (auto fh : mesh.faces()) {
    auto it = mesh.cfv_iter(fh);
    const int a = (it++)->idx(), b = (it++)->idx(), c = it->idx();
    surface.add_face(v[a], v[b], v[c]);
  }
  return surface;
}

PolygonSoup soup_of(const Surface& surface) {
  PolygonSoup soup;
  for (auto v : surface.vertices()) {
    const Point& p = surface.point(v);
    soup.points.emplace_back(p.x(), p.y(), p.z());
  }
  for (auto f : surface.faces()) {
    for (auto v : CGAL::vertices_around_face(surface.halfedge(f), surface)) soup.indices.push_back(v.idx());
    soup.end_face();
  }
  return soup;
}

// The quad edge length h: given, or sqrt(area / target_quads) as param's edge_length_for_quads; 0
// when unknown.
double quad_edge_length(const Surface& surface, const ConditioningOptions& options) {
  const double h = options.quad_edge_length > 0 ? options.quad_edge_length
                   : options.target_quads > 0 && surface.number_of_faces() > 0
                       ? std::sqrt(PMP::area(surface) / options.target_quads)
                       : 0;
  return std::isfinite(h) ? h : 0;
}

// Twice the area at or below which the loader calls a face of zero area (1e-12 x the squared
// diagonal of the bounding box of the vertices used by faces).
double zero_area_tolerance(const Surface& surface) {
  CGAL::Bbox_3 box;
  for (auto v : surface.vertices())
    if (!surface.is_isolated(v)) box += surface.point(v).bbox();
  return 2e-12 * (CGAL::square(box.xmax() - box.xmin()) + CGAL::square(box.ymax() - box.ymin()) +
                  CGAL::square(box.zmax() - box.zmin()));
}

double twice_area(const Surface& surface, Surface::Face_index f) {
  const auto hh = surface.halfedge(f);
  const Point& a = surface.point(surface.source(hh));
  const Point& b = surface.point(surface.target(hh));
  const Point& c = surface.point(surface.target(surface.next(hh)));
  return 2 * std::sqrt(CGAL::squared_area(a, b, c));
}

// Drops the junk components: those whose faces all have zero area, and (h known) those of area
// below options.min_component_quads * h^2. The largest component is always kept (if it is junk,
// the loader's checks say why). Returns the component of every kept face.
Surface::Property_map<Surface::Face_index, std::size_t> drop_junk_components(
    Surface& surface, double h, double zero_area, const ConditioningOptions& options, ConditioningReport& report) {
  auto component = surface.add_property_map<Surface::Face_index, std::size_t>("f:component", 0).first;
  const std::size_t n = PMP::connected_components(surface, component);
  std::vector<double> area(n, 0);
  std::vector<long long> faces(n, 0);
  std::vector<bool> has_area(n, false);
  for (auto f : surface.faces()) {
    const double a2 = twice_area(surface, f);
    area[component[f]] += a2 / 2;
    ++faces[component[f]];
    if (a2 > zero_area) has_area[component[f]] = true;
  }
  const double min_area = options.min_component_quads * h * h;
  const std::size_t largest = static_cast<std::size_t>(std::max_element(area.begin(), area.end()) - area.begin());
  std::vector<std::size_t> dropped;
  long long degenerate = 0, degenerate_faces = 0, small = 0, small_faces = 0;
  for (std::size_t c = 0; c < n; ++c) {
    if (c == largest || (has_area[c] && area[c] >= min_area)) continue;
    dropped.push_back(c);
    if (has_area[c]) {
      ++small, small_faces += faces[c];
    } else {
      ++degenerate, degenerate_faces += faces[c];
    }
  }
  note(report, "degenerate_components_dropped", degenerate,
       std::to_string(degenerate_faces) + " faces in components whose every face has zero area");
  note(report, "small_components_dropped", small,
       std::to_string(small_faces) + " faces in components of area below " +
           std::to_string(options.min_component_quads) + " h^2 (h = " + std::to_string(h) +
           "): too small for a quad");
  if (!dropped.empty()) {
    PMP::remove_connected_components(surface, dropped, component);
    surface.collect_garbage();
    PMP::connected_components(surface, component);
  }
  report.components = static_cast<int>(n - dropped.size());
  return component;
}

double angle_deg(const Point& a, const Point& b, const Point& c) {  // at a
  const Kernel::Vector_3 u = b - a, v = c - a;
  const double d = std::sqrt(u.squared_length() * v.squared_length());
  return d > 0 ? std::acos(std::clamp(u * v / d, -1.0, 1.0)) * 180 / M_PI : 0;
}

// Why component c should be remeshed ("" if it should not). Coarse means a mean edge above
// coarse_factor * h, or, where the component bends, above curved_coarse_factor * h: "bending" is
// the share of its edge length (each interior edge seen from both faces) on edges whose face
// normals turn by bent_angle_deg or more but less than the feature angle (features are kept as
// polylines, not smoothed). Triangles as big as the quads are harmless on flat faces, not where
// each mesh edge folds the quad that crosses it (measured: docs/conditioning.md).
std::string remesh_reason(const Surface& surface, const std::vector<Surface::Face_index>& faces, double h,
                          double zero_area, const ConditioningOptions& options) {
  double edge_sum = 0, bent_sum = 0;
  long long edges = 0, bad = 0, tiny = 0;
  const double cos_bent = std::cos(options.bent_angle_deg * M_PI / 180);
  const double cos_feature = std::cos(options.feature_angle_deg * M_PI / 180);
  for (auto f : faces) {
    std::array<Point, 3> p;
    int k = 0;
    for (auto v : CGAL::vertices_around_face(surface.halfedge(f), surface)) p[k++] = surface.point(v);
    const Kernel::Vector_3 normal = PMP::compute_face_normal(f, surface);
    for (auto hh : CGAL::halfedges_around_face(surface.halfedge(f), surface)) {
      const double length =
          std::sqrt(CGAL::squared_distance(surface.point(surface.source(hh)), surface.point(surface.target(hh))));
      edge_sum += length, ++edges;
      if (const auto other = surface.face(surface.opposite(hh)); other != Surface::null_face()) {
        const double turn = normal * PMP::compute_face_normal(other, surface);  // cosine of the turn
        if (turn <= cos_bent && turn > cos_feature) bent_sum += length;
      }
    }
    const double smallest = std::min({angle_deg(p[0], p[1], p[2]), angle_deg(p[1], p[2], p[0]), angle_deg(p[2], p[0], p[1])});
    bad += smallest < options.bad_angle_deg;
    tiny += twice_area(surface, f) <= zero_area;
  }
  const double mean_edge = edge_sum / std::max(edges, 1LL);
  const double bent = bent_sum / std::max(edge_sum, 1e-300);
  if (tiny > 0) return std::to_string(tiny) + " faces of zero area";
  if (mean_edge > options.coarse_factor * h)
    return "mean edge " + std::to_string(mean_edge) + " > " + std::to_string(options.coarse_factor) + " h";
  if (mean_edge > options.curved_coarse_factor * h && bent > options.bent_fraction)
    return "mean edge " + std::to_string(mean_edge) + " > " + std::to_string(options.curved_coarse_factor) + " h, " +
           std::to_string(static_cast<int>(std::lround(100 * bent))) + " % of the edge length bent by " +
           std::to_string(static_cast<int>(options.bent_angle_deg)) + "-" +
           std::to_string(static_cast<int>(options.feature_angle_deg)) + " deg";
  if (bad > options.bad_shape_fraction * static_cast<double>(faces.size()))
    return std::to_string(bad) + " of " + std::to_string(faces.size()) + " faces with an angle below " +
           std::to_string(options.bad_angle_deg) + " deg";
  return {};
}

// The surface as an OpenMesh mesh for features.h, same vertex and face numbers (garbage collected),
// without the loader's checks (a component may still hold zero-area faces here).
TriMesh trimesh_of(const Surface& surface) {
  TriMesh mesh;
  for (auto v : surface.vertices()) {
    const Point& p = surface.point(v);
    mesh.add_vertex(Vec3(p.x(), p.y(), p.z()));
  }
  for (auto f : surface.faces()) {
    std::vector<TriMesh::VertexHandle> corners;
    for (auto v : CGAL::vertices_around_face(surface.halfedge(f), surface))
      corners.push_back(mesh.vertex_handle(static_cast<unsigned>(v.idx())));
    mesh.add_face(corners);
  }
  return mesh;
}

// Phong tessellation (Boubekeur and Alexa 2008) of the facets of the components to smooth: the
// point of barycentric coordinates (l_i) on facet (p_i) is p - alpha sum_i l_i ((p - p_i) . n_i) n_i,
// p = sum_i l_i p_i, with n_i the normal at corner i. alpha = 1/2 puts the points of a chord of a
// circle, with the circle's normals at its ends, on the circle to first order (height and end
// tangents); the paper's 3/4 overshoots. Corner normals are angle-weighted means of the face
// normals around the vertex within its sector between kept edges (creases and borders), so that a
// crease stays sharp and the surface is continuous across every other edge.
//
// The lift is limited to `max_lift` (phong_lift_limit * h). The Phong surface spreads the turn of
// the normals at a facet's corners over the whole facet, so its height grows with the facet's size:
// helmet (1000 faces) has a flat bottom of 12 coplanar facets up to 36 h long whose rim bends by
// 18-25 degrees (below the feature angle, so no crease), and its corner normals, tilted by the rim,
// lifted the bottom's middle 2.9 h (4.3 % of the diagonal) off the file's facets, which the quads
// then followed (Hausdorff 0.81 -> 4.29 % at 5000 quads). Where a facet's largest lift (sampled on a
// barycentric grid) exceeds the limit, its corners' lift scales drop to limit / largest, or to 0 on
// a flat part (at least planar_facets facets joined across edges where their normals agree within
// planar_angle_deg: its lift comes from its rim only); a vertex takes the smallest scale of its
// facets and the scale is interpolated barycentrically inside a facet, so the surface stays
// continuous across edges (on an edge both lift and scale depend on its two corners only) and no
// facet lifts by more than the limit (to the grid's precision).
struct PhongSurface {
  Surface facets;                            // a copy of the surface before remeshing
  std::vector<Kernel::Vector_3> normal;      // per halfedge of `facets`: the normal at its target in its face
  std::vector<char> smoothed;                // per face of `facets`: on a component to smooth
  std::vector<double> scale;                 // per vertex of `facets`: the factor on its lift (1: unlimited)
  std::vector<double> lift;                  // per face of `facets`: its largest lift before limiting (0: not smoothed)
  long long limited = 0;                     // facets whose largest lift exceeded the limit
  double largest = 0;                        // the largest lift of a facet before limiting
  long long flat = 0;                        // facets of flat parts, not lifted
};

// A facet's corners as the halfedges whose target they are, the indexing of PhongSurface::normal.
std::array<Surface::Halfedge_index, 3> corners_of(const Surface& facets, Surface::Face_index f) {
  const auto h0 = facets.halfedge(f);
  return {h0, facets.next(h0), facets.prev(h0)};
}

// The unlimited Phong lift at the point p of barycentric coordinates l (summing to 1) of the facet
// with corners `corner`: -alpha sum_i l_i ((p - p_i) . n_i) n_i, alpha = 1/2.
Kernel::Vector_3 phong_lift(const PhongSurface& phong, const std::array<Surface::Halfedge_index, 3>& corner,
                            const Point& p, const std::array<double, 3>& l) {
  Kernel::Vector_3 offset = CGAL::NULL_VECTOR;
  for (int i = 0; i < 3; ++i) {
    const Kernel::Vector_3& n = phong.normal[corner[i].idx()];
    offset = offset - l[i] * ((p - phong.facets.point(phong.facets.target(corner[i]))) * n) * n;
  }
  return 0.5 * offset;
}

PhongSurface phong_surface(const Surface& surface, const Surface::Property_map<Surface::Edge_index, bool>& kept,
                           const Surface::Property_map<Surface::Face_index, std::size_t>& component,
                           const std::vector<char>& smoothed_component, double max_lift, double planar_angle_deg,
                           int planar_facets) {
  PhongSurface out{surface, std::vector<Kernel::Vector_3>(surface.number_of_halfedges(), CGAL::NULL_VECTOR),
                   std::vector<char>(surface.number_of_faces(), 0), std::vector<double>(surface.number_of_vertices(), 1.0),
                   std::vector<double>(surface.number_of_faces(), 0.0)};
  bool any = false;
  for (auto f : surface.faces()) any |= (out.smoothed[f.idx()] = smoothed_component[component[f]]);
  if (!any) return out;
  auto weighted = [&](Surface::Halfedge_index hh) {  // the face normal of hh's face times its angle at target(hh)
    const Point& at = surface.point(surface.target(hh));
    const double angle = angle_deg(at, surface.point(surface.source(hh)), surface.point(surface.target(surface.next(hh))));
    return angle * PMP::compute_face_normal(surface.face(hh), surface);
  };
  for (auto start : surface.halfedges()) {
    if (surface.is_border(start) || !out.smoothed[surface.face(start).idx()]) continue;
    Kernel::Vector_3 sum = weighted(start);
    // Turn around target(start) both ways from its face, up to a kept edge (or all the way round).
    bool bounded = false;
    for (auto hh = start;;) {
      if ((bounded = kept[surface.edge(surface.next(hh))])) break;
      if ((hh = surface.opposite(surface.next(hh))) == start) break;
      sum = sum + weighted(hh);
    }
    for (auto hh = start; bounded && !kept[surface.edge(hh)];) {
      hh = surface.prev(surface.opposite(hh));
      sum = sum + weighted(hh);
    }
    if (const double length = std::sqrt(sum.squared_length()); length > 0) out.normal[start.idx()] = sum / length;
  }
  // Flat parts: smoothed facets joined across edges along which they are coplanar (union-find).
  UnionFind parts(surface.number_of_faces());
  const double coplanar = std::cos(planar_angle_deg * M_PI / 180);
  for (auto e : surface.edges()) {
    if (surface.is_border(e)) continue;
    const auto f = surface.face(surface.halfedge(e)), g = surface.face(surface.opposite(surface.halfedge(e)));
    if (out.smoothed[f.idx()] && out.smoothed[g.idx()] &&
        PMP::compute_face_normal(f, surface) * PMP::compute_face_normal(g, surface) >= coplanar)
      parts.unite(static_cast<int>(f.idx()), static_cast<int>(g.idx()));
  }
  std::vector<int> size(parts.parent.size(), 0);
  for (std::size_t i = 0; i < size.size(); ++i) ++size[parts.find(static_cast<int>(i))];
  constexpr int steps = 8;  // the barycentric sampling grid: 45 points per facet, corners included
  for (auto f : surface.faces()) {
    if (!out.smoothed[f.idx()]) continue;
    const auto corner = corners_of(surface, f);
    double largest = 0;
    for (int a = 0; a <= steps; ++a)
      for (int b = 0; a + b <= steps; ++b) {
        const std::array<double, 3> l{double(a) / steps, double(b) / steps, double(steps - a - b) / steps};
        const Point p = CGAL::barycenter(surface.point(surface.target(corner[0])), l[0],
                                         surface.point(surface.target(corner[1])), l[1],
                                         surface.point(surface.target(corner[2])), l[2]);
        largest = std::max(largest, std::sqrt(phong_lift(out, corner, p, l).squared_length()));
      }
    out.largest = std::max(out.largest, largest);
    out.lift[f.idx()] = largest;
    if (!(largest > max_lift)) continue;
    const bool flat = size[parts.find(static_cast<int>(f.idx()))] >= planar_facets;
    ++(flat ? out.flat : out.limited);
    for (auto hh : corner) {
      double& scale = out.scale[surface.target(hh).idx()];
      scale = std::min(scale, flat ? 0.0 : max_lift / largest);
    }
  }
  return out;
}

// Moves every vertex of the smoothed components that is not on a kept edge from its place on the
// facets to the Phong surface above it, its lift scaled by the limit (PhongSurface). Returns how
// many moved.
long long place_on_phong_surface(Surface& surface, const Surface::Property_map<Surface::Edge_index, bool>& kept,
                                 const PhongSurface& phong) {
  if (std::find(phong.smoothed.begin(), phong.smoothed.end(), 1) == phong.smoothed.end()) return 0;
  using Primitive = CGAL::AABB_face_graph_triangle_primitive<Surface>;
  using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;
  std::vector<Surface::Face_index> smoothed_faces;
  for (auto f : phong.facets.faces())
    if (phong.smoothed[f.idx()]) smoothed_faces.push_back(f);
  const Tree tree(smoothed_faces.begin(), smoothed_faces.end(), phong.facets);
  std::vector<std::pair<Surface::Vertex_index, Point>> moves;
  for (auto v : surface.vertices()) {
    bool on_kept = surface.is_isolated(v);
    for (auto hh : CGAL::halfedges_around_target(v, surface)) on_kept = on_kept || kept[surface.edge(hh)];
    if (on_kept) continue;
    const Point& p = surface.point(v);
    const auto [q, f] = tree.closest_point_and_primitive(p);
    // Only vertices lying on a smoothed facet (the others belong to components left as they are).
    if (CGAL::squared_distance(p, q) > 1e-20 * (1 + p.x() * p.x() + p.y() * p.y() + p.z() * p.z())) continue;
    const auto corner = corners_of(phong.facets, f);
    std::array<Point, 3> c;
    for (int i = 0; i < 3; ++i) c[i] = phong.facets.point(phong.facets.target(corner[i]));
    // Barycentric coordinates of q: sub-triangle areas against the facet normal.
    const Kernel::Vector_3 normal = CGAL::cross_product(c[1] - c[0], c[2] - c[0]);
    std::array<double, 3> l;
    for (int i = 0; i < 3; ++i) l[i] = CGAL::cross_product(c[(i + 1) % 3] - q, c[(i + 2) % 3] - q) * normal;
    const double total = l[0] + l[1] + l[2];
    if (!(std::abs(total) > 0)) continue;
    // The scale is exactly 1 where no corner is limited, so that unlimited facets place their
    // vertices bit for bit as before the limit existed.
    double scale = 0;
    bool limited = false;
    for (int i = 0; i < 3; ++i) {
      const double s = phong.scale[phong.facets.target(corner[i]).idx()];
      scale += (l[i] /= total) * s;
      limited = limited || s < 1;
    }
    moves.push_back({v, q + (limited ? scale : 1.0) * phong_lift(phong, corner, q, l)});
  }
  auto on_phong = surface.add_property_map<Surface::Vertex_index, bool>(kOnPhongSurface, false).first;
  for (const auto& [v, p] : moves) surface.point(v) = p, on_phong[v] = true;
  return static_cast<long long>(moves.size());
}

// Of the creases released because the surface bends on beyond them (`bent`, constrained now
// false), keeps again those lines whose rounding would move the surface far from the file's
// facets: a line (bent edges joined at vertices with exactly two of them) is kept when one of its
// facets lifts by more than bend_lift_limit * h on the Phong surface drawn with every bent line
// released (the lift before limiting, phong_surface). The distance to the facets is what the output
// is measured by: at 5000 quads suzanne's bent lines lift 0.2-1.5 h and decimated_knight's 0.25-1.0 h,
// rocker_arm_1250's 0.13-0.65 h, whose rounding is the gain (14 -> 6 singularities).
// Returns the number of edges kept again.
long long keep_far_bends(const Surface& surface, Surface::Property_map<Surface::Edge_index, bool> constrained,
                         Surface::Property_map<Surface::Face_index, std::size_t> component,
                         const std::vector<char>& smoothed, const std::vector<Surface::Edge_index>& bent, double h,
                         const ConditioningOptions& options) {
  if (bent.empty() || !(options.bend_lift_limit > 0)) return 0;
  const PhongSurface trial = phong_surface(surface, constrained, component, smoothed, options.phong_lift_limit * h,
                                           options.planar_angle_deg, options.planar_facets);
  std::vector<int> bent_at(surface.number_of_vertices(), 0);
  for (auto e : bent) ++bent_at[surface.source(surface.halfedge(e)).idx()], ++bent_at[surface.target(surface.halfedge(e)).idx()];
  // Lines: bent edges meeting at a vertex with exactly two of them, found through their vertices.
  UnionFind line(surface.number_of_vertices());
  for (auto e : bent) {
    const auto a = surface.source(surface.halfedge(e)), b = surface.target(surface.halfedge(e));
    if (bent_at[a.idx()] == 2 && bent_at[b.idx()] == 2) line.unite(static_cast<int>(a.idx()), static_cast<int>(b.idx()));
  }
  // An edge's line is that of its end on two bent edges (either, when both are).
  auto line_of = [&](Surface::Edge_index e) {
    const auto a = surface.source(surface.halfedge(e)), b = surface.target(surface.halfedge(e));
    return line.find(static_cast<int>((bent_at[a.idx()] == 2 ? a : b).idx()));
  };
  std::vector<double> lift(surface.number_of_vertices(), 0);
  for (auto e : bent) {
    const auto hh = surface.halfedge(e);
    double& l = lift[line_of(e)];
    l = std::max({l, trial.lift[surface.face(hh).idx()], trial.lift[surface.face(surface.opposite(hh)).idx()]});
  }
  long long kept = 0;
  for (auto e : bent)
    if (lift[line_of(e)] > options.bend_lift_limit * h) constrained[e] = true, ++kept;
  return kept;
}

// Isotropic remeshing of every component that needs it, keeping border and sharp edges as
// polylines (split, never moved off) and their corners (vertices on != 2 kept edges) fixed.
// `reference` receives the surface before remeshing when vertices were placed off its facets.
void remesh_components(Surface& surface, Surface::Property_map<Surface::Face_index, std::size_t> component,
                       double h, double zero_area, const ConditioningOptions& options, ConditioningReport& report,
                       TriMesh& reference) {
  if (!(h > 0) || surface.number_of_faces() == 0) return;

  std::size_t n = 0;
  for (auto f : surface.faces()) n = std::max(n, component[f] + 1);
  std::vector<std::vector<Surface::Face_index>> faces(n);
  for (auto f : surface.faces()) faces[component[f]].push_back(f);
  std::vector<std::size_t> chosen;
  std::string reasons;
  for (std::size_t c = 0; c < n; ++c)
    if (const std::string why = remesh_reason(surface, faces[c], h, zero_area, options); !why.empty()) {
      chosen.push_back(c);
      if (chosen.size() <= 3) reasons += (reasons.empty() ? "" : "; ") + why;
    }
  if (chosen.empty()) return;

  // Kept: borders and sharp edges, except the folds of components refined smoothly. Folds: the sharp
  // edges that are not creases (coarse_creases, features.h). A chosen component is refined onto a
  // smooth interpolation of its facets (place_on_phong_surface), its folds not kept, when folds make
  // up at least fold_share of its sharp edges' length and are at least fold_length times the square
  // root of its area long in all: then it is a coarse tessellation of a smooth surface, and feature
  // detection would otherwise find the folds again on the refined mesh. A CAD part's short open
  // lines (chamfers, stubs at corners) stay sharp: few, or a small share of its creases.
  auto constrained = surface.add_property_map<Surface::Edge_index, bool>("e:constrained", false).first;
  PMP::detect_sharp_edges(surface, options.feature_angle_deg, constrained);
  const TriMesh coarse_mesh = trimesh_of(surface);
  const std::vector<char> crease = coarse_creases(coarse_mesh, options.feature_angle_deg, options.crease_line_turn_deg,
                                                  options.crease_line_length * h);
  auto coarse_edge = [&](Surface::Edge_index e) {
    const auto hh = surface.halfedge(e);
    const auto a = coarse_mesh.vertex_handle(static_cast<unsigned>(surface.source(hh).idx()));
    const auto b = coarse_mesh.vertex_handle(static_cast<unsigned>(surface.target(hh).idx()));
    return coarse_mesh.edge_handle(coarse_mesh.find_halfedge(a, b)).idx();
  };
  auto is_fold = [&](Surface::Edge_index e) { return constrained[e] && !crease[coarse_edge(e)]; };
  std::vector<double> sharp_length(n, 0), fold_length(n, 0), area(n, 0);
  for (auto f : surface.faces()) area[component[f]] += PMP::face_area(f, surface);
  for (auto e : surface.edges()) {
    if (surface.is_border(e) || !constrained[e]) continue;
    const std::size_t c = component[surface.face(surface.halfedge(e))];
    const double length = PMP::edge_length(e, surface);
    sharp_length[c] += length;
    if (is_fold(e)) fold_length[c] += length;
  }
  std::vector<char> smoothed(n, 0);
  for (std::size_t c : chosen)
    smoothed[c] = options.crease_line_length > 0 && fold_length[c] >= options.fold_share * sharp_length[c] &&
                  fold_length[c] >= options.fold_length * std::sqrt(area[c]);
  // In the smoothed components the creases beyond which the surface bends on are folds too; asked
  // only there, after the decision, so that a CAD part's thin walls neither count as folds nor lose
  // their creases (features.h continuing_bends).
  std::vector<char> smoothed_crease(crease.size(), 0);
  for (auto e : surface.edges())
    if (!surface.is_border(e) && smoothed[component[surface.face(surface.halfedge(e))]]) {
      const int c = coarse_edge(e);
      smoothed_crease[c] = crease[c];
    }
  const std::vector<char> bends =
      options.bend_radius > 0 ? continuing_bends(coarse_mesh, smoothed_crease, options.crease_line_turn_deg,
                                                 options.bend_radius * h, options.bend_share)
                              : std::vector<char>(crease.size(), 0);
  long long folds = 0, bent = 0;
  std::vector<Surface::Edge_index> bent_edges;
  for (auto e : surface.edges()) {
    if (surface.is_border(e)) {
      constrained[e] = true;
    } else if (smoothed[component[surface.face(surface.halfedge(e))]] && constrained[e]) {
      const int c = coarse_edge(e);  // a fold, or a crease the surface bends on beyond
      if (crease[c] && !bends[c]) continue;
      constrained[e] = false;
      ++folds;
      if (crease[c]) ++bent, bent_edges.push_back(e);
    }
  }
  const long long kept_bends = keep_far_bends(surface, constrained, component, smoothed, bent_edges, h, options);
  folds -= kept_bends, bent -= kept_bends;
  auto corner = surface.add_property_map<Surface::Vertex_index, bool>("v:corner", false).first;
  for (auto v : surface.vertices()) {
    int kept = 0;
    for (auto hh : CGAL::halfedges_around_target(v, surface)) kept += constrained[surface.edge(hh)];
    corner[v] = kept != 0 && kept != 2;
  }
  const double length = options.remesh_edge_ratio * h;
  std::vector<Surface::Face_index> patch;
  for (std::size_t c : chosen) patch.insert(patch.end(), faces[c].begin(), faces[c].end());
  const long long before = static_cast<long long>(patch.size());
  const PhongSurface phong = phong_surface(surface, constrained, component, smoothed, options.phong_lift_limit * h,
                                           options.planar_angle_deg, options.planar_facets);
  PMP::isotropic_remeshing(patch, length, surface,
                           CGAL::parameters::number_of_iterations(options.remesh_iterations)
                               .edge_is_constrained_map(constrained)
                               .vertex_is_constrained_map(corner)
                               .protect_constraints(false));
  const long long moved = place_on_phong_surface(surface, constrained, phong);
  if (moved > 0) reference = coarse_mesh;
  surface.remove_property_map(constrained);
  surface.remove_property_map(corner);
  surface.collect_garbage();
  report.remesh_edge_length = length;
  note(report, "components_remeshed", static_cast<long long>(chosen.size()),
       std::to_string(before) + " faces remeshed isotropically to edge length " + std::to_string(length) +
           " (h = " + std::to_string(h) + "): " + reasons + (chosen.size() > 3 ? "; ..." : ""));
  note(report, "folds_smoothed", folds,
       "sharp edges on open lines shorter than " + std::to_string(options.crease_line_length) + " h in " +
           std::to_string(std::count(smoothed.begin(), smoothed.end(), 1)) +
           " remeshed components that are coarse smooth surfaces, not kept: " + std::to_string(moved) +
           " refined vertices placed on the Phong surface of the facets, its lift limited to " +
           std::to_string(options.phong_lift_limit) + " h on " + std::to_string(phong.limited) +
           " facets (the largest " + std::to_string(phong.largest / h) + " h), " + std::to_string(phong.flat) +
           " facets of flat parts not lifted; " + std::to_string(bent) + " of them on longer lines the surface bends on beyond (within " +
           std::to_string(options.bend_radius) + " h)");
  note(report, "bent_creases_kept", kept_bends,
       "sharp edges of longer lines the surface bends on beyond kept as creases: rounding them would lift "
       "their facets by more than " + std::to_string(options.bend_lift_limit) + " h");
}

// Marks the vertices of the sharp edges on relief finer than the quads (fine_relief.h) as
// kOnPhongSurface, so that detect_features (features.h) takes no edge at them for a feature: the
// quads smooth over the relief. The surface is not moved. Returns the number of such edges.
long long release_fine_relief(TriMesh& mesh, double h, const ConditioningOptions& options) {
  if (!(h > 0) || !(options.relief_spacing > 0)) return 0;
  const std::vector<char> relief = fine_relief_edges(mesh, h, options.feature_angle_deg, options.relief_spacing,
                                                     options.crease_line_length, options.relief_share);
  const long long count = std::count(relief.begin(), relief.end(), 1);
  if (count == 0) return 0;
  OpenMesh::VPropHandleT<char> mark;
  if (!mesh.get_property_handle(mark, kOnPhongSurface)) {
    mesh.add_property(mark, kOnPhongSurface);
    for (auto v : mesh.vertices()) mesh.property(mark, v) = 0;
  }
  for (auto e : mesh.edges())
    if (relief[e.idx()]) {
      const auto he = mesh.halfedge_handle(e, 0);
      mesh.property(mark, mesh.from_vertex_handle(he)) = mesh.property(mark, mesh.to_vertex_handle(he)) = 1;
    }
  return count;
}

}  // namespace

long long ConditioningReport::count(const std::string& key) const {
  for (const Change& c : changes)
    if (c.key == key) return c.count;
  return 0;
}

nlohmann::json to_json(const ConditioningReport& report) {
  nlohmann::json changes = nlohmann::json::array();
  for (const auto& c : report.changes) changes.push_back({{"key", c.key}, {"count", c.count}, {"detail", c.detail}});
  return {{"changed", report.changed()},
          {"input", {{"vertices", report.input_vertices}, {"faces", report.input_faces}}},
          {"output", {{"vertices", report.output_vertices}, {"faces", report.output_faces}}},
          {"components", report.components},
          {"renumbered", report.renumbered},
          {"remesh_edge_length", report.remesh_edge_length},
          {"changes", changes}};
}

// Faces the remeshing left with (near) zero area, which the loader refuses: each loses its shortest
// edge by a collapse (where the link condition allows it) until none is left or none can go. Rare
// slivers of the projection onto the Phong surface (bones.off of CGAL's data at 5000 quads: one
// face of 0 area among 95k). Returns the number of collapses.
long long collapse_zero_area_faces(Surface& surface, double zero_area) {
  long long collapsed = 0;
  for (bool progress = true; progress;) {
    progress = false;
    for (auto f : surface.faces()) {
      if (surface.is_removed(f) || twice_area(surface, f) > zero_area) continue;
      Surface::Halfedge_index shortest;
      double shortest_length = std::numeric_limits<double>::infinity();
      for (auto h : CGAL::halfedges_around_face(surface.halfedge(f), surface))
        if (const double l = PMP::edge_length(h, surface); l < shortest_length) shortest = h, shortest_length = l;
      if (!CGAL::Euler::does_satisfy_link_condition(surface.edge(shortest), surface)) continue;
      CGAL::Euler::collapse_edge(surface.edge(shortest), surface);
      ++collapsed;
      progress = true;
    }
  }
  return collapsed;  // the removed elements go with the garbage collection below
}

ConditionedMesh condition_soup(const std::string& path, const PolygonSoup& soup, const ConditioningOptions& options) {
  // OpenMesh meshes have no move constructor (std::move copies them: 0.2 s at 1M faces), so the
  // mesh is made where it is kept and copied into the result once.
  ConditioningReport report;
  TriMesh reference;
  report.input_vertices = static_cast<int>(soup.points.size());
  report.input_faces = soup.n_faces();
  double h = 0;  // the quad edge length, once known (not with options.strict)
  auto finish = [&](const TriMesh& mesh) {
    report.output_vertices = static_cast<int>(mesh.n_vertices());
    report.output_faces = static_cast<int>(mesh.n_faces());
    ConditionedMesh out{mesh, {}, std::move(reference)};
    note(report, "fine_relief_released", release_fine_relief(out.mesh, h, options),
         "sharp edges on relief finer than the quads (sharp lines within " + std::to_string(options.relief_spacing) +
             " h on both sides, e.g. a thread): no features, the quads smooth over them");
    out.report = std::move(report);
    return out;
  };
  if (options.strict) {
    report.components = -1;  // not computed
    return finish(mesh_from_soup(path, soup));
  }
  refuse_unrepairable(path, soup);

  bool loads = true;
  const TriMesh as_loaded = [&] {
    try {
      return mesh_from_soup(path, soup);
    } catch (const InputError&) {
      loads = false;
      return TriMesh();
    }
  }();
  Surface surface;
  if (loads) {
    surface = surface_of(as_loaded);
  } else {
    surface = repair_soup(soup, report);
    repair_mesh(surface, report);
  }
  // h and the zero-area tolerance of the repaired mesh as a whole, before anything is dropped.
  h = quad_edge_length(surface, options);
  const double zero_area = zero_area_tolerance(surface);
  auto component = drop_junk_components(surface, h, zero_area, options, report);
  remesh_components(surface, component, h, zero_area, options, report, reference);
  note(report, "zero_area_faces_collapsed", collapse_zero_area_faces(surface, zero_area),
       "faces of zero area left by the remeshing, their shortest edge collapsed");
  if (loads && !report.changed()) return finish(as_loaded);
  // The file's numbering is lost now, and with it the only reason to keep unused vertices: they
  // would stretch the bounding box and count as surface samples in the distances.
  long long isolated = 0;
  for (auto v : surface.vertices())
    if (surface.is_isolated(v)) surface.remove_vertex(v), ++isolated;
  surface.collect_garbage();
  note(report, "isolated_vertices_removed", isolated, "vertices used by no face, dropped with the file's numbering");
  report.renumbered = true;
  TriMesh mesh = mesh_from_soup(path + " (after conditioning)", soup_of(surface));
  // The vertices placed on the Phong surface, for feature detection (features.h kOnPhongSurface):
  // the mesh keeps the surface's vertex numbers (garbage collected, soup order).
  if (const auto [on_phong, found] = surface.property_map<Surface::Vertex_index, bool>(kOnPhongSurface); found) {
    OpenMesh::VPropHandleT<char> mark;
    mesh.add_property(mark, kOnPhongSurface);
    for (auto v : surface.vertices()) mesh.property(mark, mesh.vertex_handle(static_cast<unsigned>(v.idx()))) = on_phong[v];
  }
  return finish(mesh);
}

ConditionedMesh load_and_condition(const std::string& path, const ConditioningOptions& options) {
  return condition_soup(path, read_polygon_soup(path), options);
}

}  // namespace qr
