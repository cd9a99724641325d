#include "field/coarsen.h"

#include "field/topology.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Bounded_normal_change_filter.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Constrained_placement.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Count_stop_predicate.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/LindstromTurk_cost.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/LindstromTurk_placement.h>
#include <CGAL/Surface_mesh_simplification/edge_collapse.h>

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

namespace qr {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Surface = CGAL::Surface_mesh<Kernel::Point_3>;
namespace SMS = CGAL::Surface_mesh_simplification;

double area(const TriMesh& mesh) {
  double sum = 0;
  for (const auto f : mesh.faces()) sum += mesh.calc_face_area(f);
  return sum;
}

// (chi, borders) of every component, sorted: equal for two meshes of the same topology.
std::vector<std::pair<int, int>> component_signature(const TriMesh& mesh) {
  std::vector<std::pair<int, int>> signature;
  for (const Component& c : compute_topology(mesh).components) signature.emplace_back(c.euler, c.borders);
  std::sort(signature.begin(), signature.end());
  return signature;
}

}  // namespace

CoarseningResult coarsen(const TriMesh& mesh, const CoarseningOptions& options) {
  const double h = options.quad_edge_length;
  if (!(h > 0) || !std::isfinite(h)) throw InputError("coarsening: the quad edge length must be positive");
  CoarseningResult result;
  result.faces_before = static_cast<int>(mesh.n_faces());
  const double quads = area(mesh) / (h * h);
  if (double(mesh.n_faces()) <= options.trigger_triangles_per_quad * quads) {
    result.skipped = "fine enough: " + std::to_string(std::lround(mesh.n_faces() / std::max(quads, 1e-300))) +
                     " triangles per quad";
    result.faces_after = result.faces_before;
    return result;
  }

  // The copy keeps OpenMesh's vertex and face order, so the collapse sequence depends on the input only.
  Surface surface;
  surface.reserve(mesh.n_vertices(), mesh.n_edges(), mesh.n_faces());
  std::vector<Surface::Vertex_index> vertex(mesh.n_vertices());
  for (const auto v : mesh.vertices()) {
    const Vec3& p = mesh.point(v);
    vertex[v.idx()] = surface.add_vertex(Kernel::Point_3(p[0], p[1], p[2]));
  }
  for (const auto f : mesh.faces()) {
    std::vector<Surface::Vertex_index> corners;
    for (const auto v : mesh.fv_range(f)) corners.push_back(vertex[v.idx()]);
    if (surface.add_face(corners) == Surface::null_face())
      throw InputError("coarsening: face " + std::to_string(f.idx()) + " cannot be added (non-manifold input)");
  }

  // Kept edges: borders and features. Constrained_placement leaves a kept edge's vertices where they
  // are, so the collapse of an edge touching one puts the merged vertex on it.
  const Features features = detect_features(mesh, 4, options.features);
  auto kept = surface.add_property_map<Surface::Edge_index, bool>("e:kept", false).first;
  for (const auto e : mesh.edges()) {
    if (!mesh.is_boundary(e) && !features.is_feature[e.idx()]) continue;
    const auto a = vertex[e.v0().idx()], b = vertex[e.v1().idx()];
    kept[surface.edge(surface.halfedge(a, b))] = true;
    ++result.kept_edges;
  }

  const double target_faces = options.target_triangles_per_quad * quads;
  // A closed triangle mesh has 3/2 edges per face; the stop predicate counts edges.
  const SMS::Count_stop_predicate<Surface> stop(static_cast<std::size_t>(1.5 * target_faces));
  const SMS::Constrained_placement<SMS::LindstromTurk_placement<Surface>, decltype(kept)> placement(kept);
  const SMS::Bounded_normal_change_filter<> filter;
  SMS::edge_collapse(surface, stop,
                     CGAL::parameters::edge_is_constrained_map(kept)
                         .get_cost(SMS::LindstromTurk_cost<Surface>())
                         .get_placement(placement)
                         .filter(filter));

  TriMesh coarse;
  std::vector<OpenMesh::VertexHandle> handle(surface.number_of_vertices() + surface.number_of_removed_vertices());
  for (const auto v : surface.vertices()) {
    const auto& p = surface.point(v);
    handle[v] = coarse.add_vertex(Vec3(p.x(), p.y(), p.z()));
  }
  for (const auto f : surface.faces()) {
    std::vector<OpenMesh::VertexHandle> corners;
    for (const auto v : CGAL::vertices_around_face(surface.halfedge(f), surface)) corners.push_back(handle[v]);
    if (!coarse.add_face(corners).is_valid())
      throw InputError("coarsening: the collapsed mesh is not manifold (face " + std::to_string(std::size_t(f)) + ")");
  }
  // Vertices left without faces (none are expected: collapses remove whole edges) would count as
  // components of their own in no topology; drop them so the mesh is what load_mesh would give.
  coarse.request_vertex_status();
  coarse.request_edge_status();
  coarse.request_face_status();
  for (const auto v : coarse.vertices())
    if (coarse.is_isolated(v)) coarse.delete_vertex(v);
  coarse.garbage_collection();
  coarse.release_vertex_status();
  coarse.release_edge_status();
  coarse.release_face_status();

  if (component_signature(coarse) != component_signature(mesh)) {
    result.skipped = "the collapsed mesh's topology (chi, borders, components) differs from the input's";
    result.faces_after = result.faces_before;
    return result;
  }
  result.coarsened = true;
  result.faces_after = static_cast<int>(coarse.n_faces());
  result.mesh = std::move(coarse);
  return result;
}

}  // namespace qr
