// End to end, integer-grid map + extraction: the irregular vertices of the quad mesh are the
// field's singularities (index k/4 -> valence 4 - k), counts and valences, on the torus and the
// cube; on a real mesh with the automatic field, at most a few more.
#include "field/auto_field.h"
#include "field/design.h"
#include "param/integer_grid_map.h"
#include "param/pgp.h"
#include "remesh/extract.h"
#include "remesh/metrics.h"
#include "tests/shapes.h"

#include <catch2/catch.hpp>
#include <iostream>
#include <numbers>

using namespace qr;

namespace {

struct Outcome {
  QuadMetrics metrics;
  ExtractStats extraction;
  IgmStats igm;
  std::map<int, int> expected_irregular;  // valence -> count, from the field's singularities
};

Outcome remesh(const TriMesh& mesh, const Frames& frames, const DirectionField& field, double h,
               const std::vector<bool>& feature_edge = {}) {
  Outcome out;
  IgmOptions options;
  options.edge_length = h;
  options.feature_edge = feature_edge;
  const Parameterization param = integer_grid_map(mesh, frames, field, options, &out.igm);
  ExtractOptions extract;
  extract.singularities = singularities(mesh, frames, field);
  for (const Singularity& s : extract.singularities) ++out.expected_irregular[4 - s.numerator];
  const QuadMesh quads = extract_quads(mesh, param, extract, &out.extraction);
  out.metrics = quad_metrics(quads, &mesh);
  return out;
}

std::map<int, int> irregular(const QuadMetrics& m) {
  std::map<int, int> result;
  for (const auto& [valence, n] : m.interior_valence)
    if (valence != 4) result[valence] = n;
  return result;
}

void print(const char* name, const Outcome& o) {
  const int quads = o.metrics.faces_by_size.count(4) ? o.metrics.faces_by_size.at(4) : 0;
  int singular = 0;
  for (const auto& [valence, n] : o.expected_irregular) singular += n;
  std::cerr << name << ": " << quads << " quads, " << o.metrics.faces - quads << " other faces, "
            << o.metrics.irregular_interior << " irregular interior vertices for " << singular
            << " field singularities; IGM " << o.igm.singular_faces << " singular faces (" << o.igm.flipped_faces
            << " flipped), " << o.igm.lattice_variables << " integers, extraction " << o.extraction.refined_cones
            << " cone stars refined, " << o.extraction.wrapped_cones << " wrapped cones, "
            << (o.extraction.valid ? "valid" : "INVALID") << "\n";
}

}  // namespace

TEST_CASE("igm + extraction: torus with the principal field gives an all-regular quad grid", "[extract][igm]") {
  const TriMesh mesh = make_torus(96, 32, 3.0, 1.0);
  const Frames frames = compute_frames(mesh);
  DirectionField field;
  for (auto f : mesh.faces()) {
    const Vec3 c = mesh.calc_face_centroid(f);
    field.theta.push_back(angle_in_face(frames, f.idx(), Vec3(-c[1], c[0], 0)));
  }
  field.period_jump = principal_period_jumps(mesh, frames, field.theta, 4);
  const Outcome o = remesh(mesh, frames, field, 2 * std::numbers::pi / 8);
  print("torus 96x32", o);
  CHECK(o.extraction.valid);
  CHECK(o.metrics.euler == 0);
  CHECK(o.metrics.faces_by_size.size() == 1);
  CHECK(o.metrics.faces_by_size.count(4) == 1);
  CHECK(o.metrics.irregular_interior == 0);
  CHECK(o.extraction.dislocation_regions == 0);
}

TEST_CASE("igm + extraction: cube with 8 x +1/4 gives quads with exactly 8 valence-3 vertices", "[extract][igm]") {
  const TriMesh mesh = make_cube(12);
  DesignConstraints constraints;
  for (const int v : cube_corners(mesh)) constraints.singularities.push_back({v, 1});
  const DesignResult design = design_field(mesh, constraints);
  const Outcome o = remesh(mesh, design.frames, design.field, 1.0 / 6);
  print("cube 12", o);
  CHECK(o.extraction.valid);
  CHECK(o.metrics.euler == 2);
  CHECK(o.metrics.faces_by_size.size() == 1);
  CHECK(o.metrics.faces_by_size.count(4) == 1);
  CHECK(irregular(o.metrics) == o.expected_irregular);
  CHECK(o.expected_irregular == std::map<int, int>{{3, 8}});
}

TEST_CASE("igm + extraction: spot_lowres with the automatic field, irregular vertices near the singularities",
          "[extract][igm]") {
  const TriMesh mesh = load_mesh(std::string(QR_DATA_DIR) + "/spot_lowres.obj");
  AutoFieldOptions field_options;
  const double h = edge_length_for_quads(mesh, 300);
  field_options.target_edge_length = h;
  const AutoFieldResult automatic = auto_field(mesh, field_options);
  const Outcome o = remesh(mesh, automatic.design.frames, automatic.design.field, h,
                           std::vector<bool>(automatic.features.is_feature.begin(), automatic.features.is_feature.end()));
  print("spot_lowres", o);
  int singular = 0;
  for (const auto& [valence, n] : o.expected_irregular) singular += n;
  CHECK(o.extraction.valid);
  CHECK(o.metrics.euler == 2);
  // Slack: one extra valence-3/valence-5 pair per 8 singularities. Cone stars reaching past a grid
  // point are refined by the extractor; what remains comes from cones whose star the map wraps the
  // wrong way round (angle (4 - k) x 90 - 360 degrees, a folded face: docs/remesh.md, issue #5).
  CHECK(o.metrics.irregular_interior <= singular + singular / 4);
  CHECK(o.metrics.irregular_interior >= singular / 2);
  // The relaxed map (the lattice coordinates from the Schur complement, S = L22 L22^T of the whole
  // system's factor) is the minimum over all reals, so rounding can only raise the energy.
  CHECK(o.igm.lattice_variables > 8);
  CHECK(o.igm.energy_relaxed > 0);
  CHECK(o.igm.energy_relaxed <= o.igm.energy);
}
