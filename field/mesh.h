// The triangle mesh every stage works on, and how it is read from disk.
#pragma once
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <stdexcept>
#include <string>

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

struct LoadOptions {
  bool allow_zero_area = false;  // keep faces of zero area instead of refusing them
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

}  // namespace qr
