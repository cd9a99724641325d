// The triangle mesh every stage works on, and how it is read from disk.
#pragma once
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <array>
#include <stdexcept>
#include <string>
#include <vector>

namespace qr {

struct MeshTraits : OpenMesh::DefaultTraits {
  using Point = OpenMesh::Vec3d;
  using Normal = OpenMesh::Vec3d;
};
using TriMesh = OpenMesh::TriMesh_ArrayKernelT<MeshTraits>;
using Vec3 = OpenMesh::Vec3d;

// Bad user input (mesh, constraints, options). what() is one line naming the file and the problem.
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Faces as read: face f is indices[face_start[f], face_start[f + 1]), 0-based vertex numbers that
// may still be out of range or repeated (checked later, so that the message can say so).
struct PolygonSoup {
  std::vector<Vec3> points;
  std::vector<std::size_t> face_start{0};
  std::vector<long long> indices;

  int n_faces() const { return static_cast<int>(face_start.size()) - 1; }
  int face_size(int f) const { return static_cast<int>(face_start[f + 1] - face_start[f]); }
  long long corner(int f, int k) const { return indices[face_start[f] + k]; }
  void end_face() { face_start.push_back(indices.size()); }
};

struct LoadOptions {
  bool allow_zero_area = false;  // keep faces of zero area instead of refusing them
  // Larger inputs are refused with a message rather than risking an out-of-memory kill later
  // (the pipeline needs about 1 KB per face).
  std::size_t max_faces = 20'000'000;
};

// Reads OBJ, OFF, PLY or STL (by extension); polygons are fan-triangulated. Vertex and face order
// follow the file (face i of the file is face i of the mesh, after triangulation of earlier
// polygons). Isolated (unreferenced) vertices are kept, so vertex numbers stay those of the file;
// STL corners with identical coordinates are welded. Throws InputError for: missing/unreadable
// file, unknown extension, empty mesh, NaN/inf coordinates (naming the vertex), faces with fewer
// than 3, repeated or out-of-range vertices, zero-area faces (area <= 1e-12 bounding-box
// diagonal^2, unless allowed), non-manifold or inconsistently oriented edges and non-manifold
// vertices (naming the file face, 0-based, and its vertices). See docs/mesh-input.md.
TriMesh load_mesh(const std::string& path, const LoadOptions& options = {});

// The file as read, unchecked (load_mesh's first half): points and polygons in file order, indices
// 0-based, possibly out of range or repeated; coordinates possibly non-finite. Throws InputError
// only for what cannot be read at all (missing file, unknown extension, unparsable text, ...).
PolygonSoup read_polygon_soup(const std::string& path);

// load_mesh's second half: checks `soup` and builds the mesh, refusing with the same messages
// (prefixed by `path`, which only names the source).
TriMesh mesh_from_soup(const std::string& path, const PolygonSoup& soup, const LoadOptions& options = {});

// Mean length of the edges of `mesh` (0 without edges).
double mean_edge_length(const TriMesh& mesh);

// The three halfedges of triangle f, from its own halfedge on (h[i + 1] = next(h[i]); corner i is
// to_vertex(h[i])).
inline std::array<OpenMesh::HalfedgeHandle, 3> face_halfedges(const TriMesh& mesh, OpenMesh::FaceHandle f) {
  const OpenMesh::HalfedgeHandle h0 = mesh.halfedge_handle(f), h1 = mesh.next_halfedge_handle(h0);
  return {h0, h1, mesh.next_halfedge_handle(h1)};
}

// Halfedge h as a vector, from its from-vertex to its to-vertex.
inline Vec3 edge_vector(const TriMesh& mesh, OpenMesh::HalfedgeHandle h) {
  return mesh.point(mesh.to_vertex_handle(h)) - mesh.point(mesh.from_vertex_handle(h));
}

}  // namespace qr
