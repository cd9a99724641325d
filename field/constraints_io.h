// The constraints JSON file:
//   {"N": 4,
//    "singularities": [{"vertex": 17, "index": "1/4"}, {"position": [x, y, z], "index": "-1/4"}],
//    "directions": [{"face": 3, "direction": [1, 0, 0]}, {"position": [x, y, z], "direction": [dx, dy, dz]}],
//    "remainder_vertex": 12}            (optional; or a list "remainder_vertices": [...])
// Vertex and face numbers are 0-based in input-file order. A singularity `position` snaps to the
// nearest vertex, a direction `position` to the face under the closest surface point (CGAL AABB tree).
// `index` is a fraction string ("1/4", "-1/2", "1") or a number; it must be k/N.
#pragma once
#include "field/design.h"
#include <string>
#include <vector>

namespace qr {

// Parses and resolves a constraints file against the mesh. `N_default` is used when the file has
// no "N" (a file's N wins unless `N_forced`). Throws InputError naming the file and the entry.
DesignConstraints read_constraints(const std::string& path, const TriMesh& mesh, int N_default,
                                   bool N_forced = false);

// Same, from JSON text (`source` names it in messages).
DesignConstraints parse_constraints(const std::string& json_text, const std::string& source,
                                    const TriMesh& mesh, int N_default, bool N_forced = false);

// The closest surface vertex to each point, as a singularity `position` snaps (one AABB tree for
// all the points). Used by other readers of positions (auto_field.h's edits).
std::vector<int> closest_surface_vertices(const TriMesh& mesh, const std::vector<Vec3>& points);

// Parses "k/N", "k", or a number into the numerator k over N; throws InputError unless exactly k/N.
int parse_index(const std::string& text, int N, const std::string& where);

}  // namespace qr
