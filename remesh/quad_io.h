// Writing (and reading back) quad meshes with OpenMesh: OBJ (quads as `f` with 4 indices), OFF, PLY.
#pragma once
#include "remesh/quad_mesh.h"
#include <string>

namespace qr {

// Throws InputError when `output` names the same file as `input` (the input is never overwritten),
// or when its extension is not .obj, .off or .ply.
void check_output_path(const std::string& input, const std::string& output);

// Writes the polygons by the extension of `path`, atomically (temporary + rename). A face OpenMesh
// cannot attach manifoldly is written on its own copies of its vertices, so no face is dropped.
// Returns the number of such faces. Throws InputError when the path cannot be written.
int write_quad_mesh(const std::string& path, const QuadMesh& mesh);

// Reads a polygon mesh (any format OpenMesh reads). Throws InputError if it cannot.
QuadMesh read_quad_mesh(const std::string& path);

}  // namespace qr
