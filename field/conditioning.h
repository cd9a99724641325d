// Input conditioning: turns a dirty polygon soup (duplicate vertices, degenerate or duplicate
// faces, inconsistent orientation, non-manifold edges and vertices, junk components, coarse
// or badly shaped triangles) into a mesh load_mesh would accept, and lists everything it changed.
// The repairs are CGAL's Polygon Mesh Processing (repair_polygon_soup, orient_polygon_soup,
// duplicate_non_manifold_vertices, remove_degenerate_faces, isotropic_remeshing); see
// docs/conditioning.md.
#pragma once
#include "field/mesh.h"
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace qr {

struct ConditioningOptions {
  // Refuse, with load_mesh's message, any input that would need a repair (nothing is dropped or
  // remeshed either: the result is exactly load_mesh's).
  bool strict = false;
  // Components are kept unless they are junk. A component whose faces all have zero area (the
  // loader's tolerance) is always dropped: nothing of it would survive. With h known (below), a
  // component of area below min_component_quads * h^2 is dropped too: it cannot hold that many
  // quads of side h. 6 is the smallest closed quad mesh (a cube); with 1, b9_multicomponent at
  // 5000 quads kept pieces of 1-6 h^2 and its output came out non-manifold. 0 keeps every
  // component that has area.
  double min_component_quads = 6;
  // The quad edge length h the pipeline aims for. 0: sqrt(area / target_quads) of the repaired
  // mesh when target_quads > 0 (as param's edge_length_for_quads), else unknown: no remeshing.
  double quad_edge_length = 0;
  int target_quads = 0;
  // Remeshing target: triangle edge length = remesh_edge_ratio * h (the parameterization wants
  // several triangles per quad).
  double remesh_edge_ratio = 0.5;
  // A component is remeshed when its mean edge length exceeds coarse_factor * h ("much coarser"),
  // or curved_coarse_factor * h while more than bent_fraction of its edge length lies on edges
  // whose faces turn by bent_angle_deg or more (but less than feature_angle_deg): a curved
  // surface with triangles nearly as big as the quads (bunny_closed_lowres and elk at 1000 quads,
  // mean edge 0.82 h: Hausdorff 1.6 and 15 % unrefined, 1.4 and 1.8 % refined), whereas flat CAD
  // faces need no refinement (fandisk at 5000, 0.98 h, 1 % bent). It is also remeshed when more
  // than bad_shape_fraction of its triangles have an angle below bad_angle_deg.
  double coarse_factor = 1.0;
  double curved_coarse_factor = 0.75;
  double bent_angle_deg = 10;
  double bent_fraction = 0.2;
  double bad_angle_deg = 5;
  double bad_shape_fraction = 0.05;
  // Interior edges with a dihedral angle above this, and border edges, are kept by the remeshing
  // (as polylines: they may be split, never moved off).
  double feature_angle_deg = 35;
  // ... unless they are folds: of the sharp edges of a component to remesh, only those on lines
  // (sharp edges continuing each other within crease_line_turn_deg of straight) that are closed or
  // at least crease_line_length * h long are kept as creases; the component's other sharp edges are
  // folds of a coarse tessellation of a smooth surface, and its refined vertices are placed on a
  // smooth (Phong) interpolation of the facets instead of on the facets (features.h coarse_creases,
  // docs/conditioning.md). Only components whose folds are at least fold_share of their sharp
  // edges' length, and at least fold_length * sqrt(component area) long, are smoothed: at 5000
  // quads the coarse organic meshes have shares 0.38 (hand_lowres_open) to 0.93 and lengths 4.4 to
  // 24, the remeshed CAD parts shares 0 to 0.18 (deckel, chassis_upright), or a few stubs
  // (mech_holes_shark: share 1, length 0.37). crease_line_length 0 keeps every sharp edge.
  double crease_line_length = 8;
  double crease_line_turn_deg = 20;
  double fold_share = 0.3;
  double fold_length = 1;
  // In a smoothed component, a long or closed line is a fold too when the surface beyond it keeps
  // bending the same way within bend_radius * h (its median edge turns on by at least bend_share
  // of its own angle: features.h continuing_bends): a fillet or a finger tessellated by a few long
  // facets. Within 3 x max(h, the facets' mean edge) instead (session 14) rocker_arm_1250 (facets
  // 3.4 h at 5000 quads) kept 10 instead of 220 feature edges and 6 instead of 14 singularities,
  // but held-out meshes lost: bones.off (CGAL data) 0.90 -> 1.93 % with 651 non-quads, cactus 0.59
  // -> 0.91 %, three_peaks 0.55 -> 0.80 %, skull_lowres 0.76 -> 0.90 %; reverted (docs/conditioning.md,
  // "Session 14"). At 5000 quads (with the Phong kinks no features, features.h kOnPhongSurface), 0 / 3 / 5:
  // skull_lowres 50 / 8 / 16 singularities (skull 14), rocker_arm_1250 14 / 14 / 4 (rocker_arm 12;
  // at 5 its field is too free: Hausdorff 0.72 -> 1.26 %). 0 keeps every long line of a smoothed
  // component.
  double bend_radius = 3;
  double bend_share = 0.5;
  // ... but such a line is kept after all where rounding it would lift one of its facets by more
  // than bend_lift_limit * h off the file's facets (the Phong surface drawn with all such lines
  // released): the output's distance is measured to the facets. At 5000 quads the lines' largest
  // lifts: rocker_arm_1250 0.65 h, spot_lowres 0.44, skull_lowres 0.17, hand_lowres_open 0.51,
  // nefertiti_disk 0.66, decimated_knight 1.02, suzanne 1.48; at 0.5, rocker_arm_1250 (one line
  // kept) went 0.79 -> 1.00 % and hand_lowres_open 0.59 -> 0.77 % (34 singularities again), hence
  // 0.75 (session 14, docs/conditioning.md). 0 rounds every such line.
  double bend_lift_limit = 0.75;
  // The Phong surface of a smoothed component leaves its facets by at most phong_lift_limit * h:
  // on a large facet it spreads the bend of the facet's corners over the whole facet (helmet's flat
  // bottom, 36 h across, rose 2.9 h off the file's facets), while on the coarse organic meshes the
  // lift stays below 0.6 h but for decimated_knight (0.9 h) and suzanne (1.4 h). A facet that would
  // rise above the limit is not lifted at all when it belongs to a flat part: at least
  // planar_facets facets joined across edges where their normals agree within planar_angle_deg.
  // 0.5 h left the halved folds of a 72-degree coarse torus (lift 0.95 h) sharp, as features.
  double phong_lift_limit = 1.0;
  double planar_angle_deg = 1;
  int planar_facets = 3;
  int remesh_iterations = 3;
  // Sharp lines with other sharp lines nearly parallel within relief_spacing * h on both sides
  // (a screw's thread, knurling: fine_relief.h) are released as features, whether remeshed or
  // not: quads of side h cannot follow them. m3x10_screw at 5000 quads (pitch 2.3 h, flanks 1.7 h,
  // flat crests and roots 0.3 h wide): 362 quads + 6, 29.9 % with its thread as features, 4984 + 2,
  // 1.7 % without; at 10000 quads (flanks 2.4 h) 11072 + 70, 4.7 % -> 10105 + 0, 0.49 %. 1.5 missed
  // the flanks at 5000, 2 and 2.5 at 10000 (on the remeshed screw). 0 keeps them. Only lines at least
  // crease_line_length * h long count, and only when relief makes at least relief_share of the
  // sharp edges' length: the part is threaded or knurled (couplingdown's stepped bores are relief
  // by the rest, and releasing them took it from 1.6 to 3.5 %).
  double relief_spacing = 3;
  double relief_share = 0.5;
};

// What conditioning changed. Each change has a stable key (e.g. "duplicate_vertices_merged"), a
// count and a one-line detail; changes are listed in the order the steps ran.
struct ConditioningReport {
  struct Change {
    std::string key;
    long long count = 0;
    std::string detail;
  };
  int input_vertices = 0, input_faces = 0;    // as in the file (faces before triangulation)
  int output_vertices = 0, output_faces = 0;  // triangles
  int components = 0;                         // kept connected components
  bool renumbered = false;  // vertex and face numbers are no longer those of the file
  double remesh_edge_length = 0;  // triangle edge length used where remeshed (0: none)
  std::vector<Change> changes;

  bool changed() const { return !changes.empty(); }
  long long count(const std::string& key) const;  // 0 when `key` is not among the changes
};

nlohmann::json to_json(const ConditioningReport& report);

struct ConditionedMesh {
  TriMesh mesh;
  ConditioningReport report;
  // The repaired surface before remeshing, when the remeshing moved vertices off its facets
  // (folds_smoothed); empty otherwise. Distances to "the input" are measured to it, not to `mesh`.
  TriMesh reference;
};

// Reads `path` as a raw polygon soup (read_polygon_soup), repairs it and returns the mesh with the
// report. A mesh that loads as it is, and needs neither dropping nor remeshing, is returned exactly
// as load_mesh returns it (vertex numbers of the file, isolated vertices kept; fine relief only
// adds the kOnPhongSurface vertex marks, relief_spacing). Always refused, with
// load_mesh's message: unreadable files, no faces, non-finite coordinates, out-of-range indices. With
// options.strict every input load_mesh refuses is refused. The result passes load_mesh's checks
// (manifold, consistently oriented, no zero-area face); should a repair fall short, InputError names
// the file "(after conditioning)" and the remaining fault.
ConditionedMesh load_and_condition(const std::string& path, const ConditioningOptions& options = {});

// Same, on a soup already read; `path` only names it in messages.
ConditionedMesh condition_soup(const std::string& path, const PolygonSoup& soup,
                               const ConditioningOptions& options = {});

}  // namespace qr
