// Field report (docs/formats.md, "Report JSON").
#include "field/report.h"

#include "field/field_io.h"

#include <cmath>
#include <numbers>
#include <ostream>

namespace qr {
namespace {

using json = nlohmann::json;

json topology_counts(int vertices, int edges, int faces, int euler, int genus, int borders) {
  return {{"vertices", vertices}, {"edges", edges}, {"faces", faces},
          {"euler", euler},       {"genus", genus}, {"borders", borders}};
}

json vertex_position(const TriMesh& mesh, int v) {
  const auto& p = mesh.point(mesh.vertex_handle(v));
  return json::array({p[0], p[1], p[2]});
}

}  // namespace

std::vector<Singularity> border_corners(const TriMesh& mesh, const Frames& frames, const DirectionField& field) {
  std::vector<Singularity> out;
  for (auto v : mesh.vertices()) {
    if (!mesh.is_boundary(v)) continue;
    int fans = 0;
    double turn = frames.angle_defect[v.idx()];
    for (auto h : mesh.vih_range(v)) {
      // kappa_d of an incoming halfedge runs from its face to the next one counterclockwise about v.
      if (mesh.is_boundary(h)) ++fans;
      else if (!mesh.is_boundary(mesh.edge_handle(h))) turn += field_curvature(mesh, frames, field, h);
    }
    if (fans != 1) continue;
    const int k = static_cast<int>(std::lround(turn * field.N / (2 * std::numbers::pi)));
    if (k != 0) out.push_back({v.idx(), k});
  }
  return out;
}

json field_report(const TriMesh& mesh, const DesignResult& result, const DesignConstraints& constraints) {
  const DirectionField& field = result.field;
  const Topology& topology = result.topology;
  const int N = field.N;
  json report;
  report["N"] = N;

  // Per component and in total: chi is additive, genus and border loops sum over components.
  json components = json::array();
  int euler = 0, genus = 0, borders = 0;
  for (const Component& c : topology.components) {
    json entry = topology_counts(c.vertices, c.edges, c.faces, c.euler, c.genus, c.borders);
    entry["first_face"] = c.first_face;
    components.push_back(entry);
    euler += c.euler, genus += c.genus, borders += c.borders;
  }
  report["components"] = components;
  report["mesh"] = topology_counts(static_cast<int>(mesh.n_vertices()), static_cast<int>(mesh.n_edges()),
                                   static_cast<int>(mesh.n_faces()), euler, genus, borders);

  // The singularities the designed field actually has (eq. 11), not the requested ones, so the
  // report shows a field with an extra or missing singularity for what it is.
  json singular = json::array();
  for (const Singularity& s : singularities(mesh, result.frames, field))
    singular.push_back({{"vertex", s.vertex},
                        {"index", index_string(s.numerator, N)},
                        {"position", vertex_position(mesh, s.vertex)}});
  report["singularities"] = singular;
  json corners = json::array();
  for (const Singularity& c : border_corners(mesh, result.frames, field))
    corners.push_back({{"vertex", c.vertex}, {"index", index_string(c.numerator, N)}});
  report["border_corners"] = corners;

  json remainder = json::array();
  for (const Singularity& s : result.remainder_indices)
    remainder.push_back({{"vertex", s.vertex}, {"index", index_string(s.numerator, N)}});
  report["remainder"] = remainder;
  json holes = json::array();
  for (std::size_t loop = 0; loop < result.hole_indices.size(); ++loop)
    holes.push_back({{"border_loop", loop}, {"index", index_string(result.hole_indices[loop], N)}});
  report["holes"] = holes;

  // Turning numbers along the homology basis: with the singularities they fix the field's
  // topology (Theorem 2.2); designs are free to choose them, so they are reported, not checked.
  const HomologyBasis basis = homology_basis(mesh, topology);
  json cycles = json::array();
  auto add_cycles = [&](const std::vector<DualCycle>& list, const std::vector<int>& component, const char* kind) {
    for (std::size_t i = 0; i < list.size(); ++i)
      cycles.push_back({{"kind", kind},
                        {"component", i < component.size() ? component[i] : -1},
                        {"length", list[i].halfedges.size()},
                        {"turning_number", index_string(turning_number(mesh, result.frames, field, list[i]), N)}});
  };
  add_cycles(basis.generators, basis.generator_component, "generator");
  add_cycles(basis.border_rings, basis.border_ring_component, "border_ring");
  report["homology_cycles"] = cycles;

  report["energy"] = result.energy;
  json times = json::array();
  double total = 0;
  for (const StageTime& t : result.times) {
    times.push_back({{"stage", t.stage}, {"seconds", t.seconds}});
    total += t.seconds;
  }
  report["times"] = times;
  report["total_seconds"] = total;

  report["zipping"] = {{"null_edges", result.zipping.null_edges.size()},
                       {"dependent_edges", result.zipping.dependent_edges.size()},
                       {"free_edges", result.zipping.free_edges.size()}};
  report["constraints"] = {{"singularities", constraints.singularities.size()},
                           {"directions", constraints.directions.size()},
                           {"remainder_vertices", constraints.remainder_vertices}};
  return report;
}

void write_json(const std::string& path, const json& value) {
  write_atomically(path, [&](std::ostream& out) { out << value.dump(2) << '\n'; });
}

}  // namespace qr
