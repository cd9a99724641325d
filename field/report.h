// The JSON report of a designed field: mesh counts and topology, the singularities the field has,
// the indices the remainder vertices and holes took, turning numbers of the homology basis (Thm 2.2),
// energy (16), stage times and Zipping's edge classes. Format: docs/formats.md.
#pragma once
#include "field/design.h"
#include <nlohmann/json.hpp>
#include <string>

namespace qr {

// Builds the report of `result`, designed on `mesh` from `constraints`. Keys are sorted
// (nlohmann::json objects are ordered maps), so the text depends only on the values.
nlohmann::json field_report(const TriMesh& mesh, const DesignResult& result, const DesignConstraints& constraints);

// Writes `value` with 2-space indent and a final newline through write_atomically.
void write_json(const std::string& path, const nlohmann::json& value);

}  // namespace qr
