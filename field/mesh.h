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
// polygons). Throws InputError for: missing/unreadable file, empty mesh, NaN/inf coordinates,
// non-manifold edges or vertices (naming the face that could not be added), zero-area faces.
TriMesh load_mesh(const std::string& path, const LoadOptions& options = {});

}  // namespace qr
