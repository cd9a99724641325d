// A picture of a parameterization anyone can open: the mesh as OBJ with (u, v) per face corner.
#pragma once
#include "param/parameterization.h"
#include <string>

namespace qr {

// Writes `mesh` (vertices and faces in input order) with one `vt u v` per face corner, in units
// of the grid (integer iso-lines are the future quad edges: any grid or checker texture shows
// them). Faces flagged singular are in group "singular", the others in group "regular" (groups
// switch in face order, so face i of the file is face i of the mesh). Written atomically; throws
// InputError when the path cannot be written.
void write_param_obj(const std::string& path, const TriMesh& mesh, const Parameterization& param);

}  // namespace qr
