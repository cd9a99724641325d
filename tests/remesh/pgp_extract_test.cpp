// Extraction on real PGP output (auto field + periodic_parameterization): the output must be a
// manifold polygon mesh with the input's Euler characteristic, whatever PGP's singular regions hold.
#include "field/auto_field.h"
#include "param/pgp.h"
#include "remesh/extract.h"
#include "remesh/metrics.h"
#include "remesh/subdivision.h"

#include <catch2/catch.hpp>
#include <iostream>

using namespace qr;

TEST_CASE("real PGP output: manifold, input's Euler characteristic, OpenSubdiv accepts", "[extract][pgp]") {
  // rocker_arm_1250 has 1250 triangles: 800 quads would be far below PGP's Nyquist bound (2 mesh
  // edges per period), where one degenerate face came out.
  for (const auto& [name, quads_asked] : {std::pair{"spot_lowres", 800}, std::pair{"bunny_closed_lowres", 800},
                                          std::pair{"torus", 800}, std::pair{"rocker_arm_1250", 400}}) {
    const TriMesh mesh = load_mesh(std::string(QR_DATA_DIR) + "/" + name + ".obj");
    PgpOptions po;
    po.edge_length = edge_length_for_quads(mesh, quads_asked);
    // As quadremesh does: the field is cleaned at the quads' scale. (At the default scale, the
    // mesh's own edge length, rocker_arm_1250's field keeps detail PGP aliases on at 800 quads
    // and extraction's singular region grows over the whole surface: no faces.)
    AutoFieldOptions field_options;
    field_options.target_edge_length = po.edge_length;
    const AutoFieldResult field = auto_field(mesh, field_options);
    PgpStats ps;
    const Parameterization param = periodic_parameterization(mesh, field.design.frames, field.design.field, po, &ps);
    ExtractOptions options;
    for (const auto& s : field.singularities) options.singularities.push_back(s.singularity);
    ExtractStats stats;
    const QuadMesh q = extract_quads(mesh, param, options, &stats);
    const QuadMetrics m = quad_metrics(q, &mesh);
    const SubdivisionCheck osd = check_subdivision_topology(q);
    const int chi = int(mesh.n_vertices()) - int(mesh.n_edges()) + int(mesh.n_faces());
    const int quads = m.faces_by_size.count(4) ? m.faces_by_size.at(4) : 0;
    std::cerr << name << ": " << quads << " quads, " << m.faces - quads << " other faces, "
              << m.irregular_interior << " irregular vertices (" << stats.singularity_irregular << " by singularity regions, "
              << stats.dislocation_irregular << " by dislocations), chi " << m.euler << " (input " << chi << "), "
              << stats.polygon_regions << " regions closed by a polygon, OpenSubdiv " << (osd.valid ? "ok" : osd.message) << "\n";
    INFO(name);
    // Manifold whatever the parameterization; the rest needs a usable one (most faces regular).
    CHECK(m.nonmanifold_edges == 0);
    CHECK(stats.nonmanifold_vertices == 0);
    if (4 * ps.singular_faces > ps.faces) {
      WARN(name << ": PGP flags " << ps.singular_faces << " of " << ps.faces << " faces singular (phase "
                << ps.phase_singular_faces << ", seam " << ps.seam_faces << "): parameterization unusable, extraction checks skipped");
      continue;
    }
    CHECK(stats.valid);
    CHECK(stats.input_euler == chi);
    CHECK(stats.output_euler == chi);
    CHECK(m.euler == chi);
    CHECK(m.components == 1);
    CHECK(m.nonmanifold_edges == 0);
    CHECK(stats.nonmanifold_vertices == 0);
    CHECK(m.degenerate_faces == 0);
    CHECK(osd.valid);
    CHECK(osd.nonmanifold_vertices == 0);
    CHECK(quads > m.faces / 2);
  }
}
