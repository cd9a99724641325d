// The JSON report of a designed field: mesh counts and topology, the singularities the field has,
// the border corners (where the field does not turn with the border), the indices the remainder
// vertices and holes took, turning numbers of the homology basis (Thm 2.2),
// energy (16), stage times and Zipping's edge classes. Format: docs/formats.md.
#pragma once
#include "field/design.h"
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace qr {

// Border corners: per border vertex, N r / 2pi rounded, where r = A_d(v) + sum of kappa_d (eq. 9)
// over the interior edges of its fan, counterclockwise, is how far the field turns relative to the
// border's tangent at v (A_d = pi - the fan's angle: the tangent's turn). 0 where the field turns
// with the border; a quarter turn where it keeps its direction while the border turns: for N = 4,
// +1 at a convex corner (valence 2 in a quad mesh following the field), -1 at a concave one
// (valence 4), valence 3 - numerator in general. Non-zero ones in vertex order; vertices with more
// than one border fan (two border loops touching) are left out.
std::vector<Singularity> border_corners(const TriMesh& mesh, const Frames& frames, const DirectionField& field);

// Builds the report of `result`, designed on `mesh` from `constraints`. Keys are sorted
// (nlohmann::json objects are ordered maps), so the text depends only on the values.
nlohmann::json field_report(const TriMesh& mesh, const DesignResult& result, const DesignConstraints& constraints);

// Writes `value` with 2-space indent and a final newline through write_atomically.
void write_json(const std::string& path, const nlohmann::json& value);

}  // namespace qr
