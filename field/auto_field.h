// Automatic shape-aligned N-fields for unattended remeshing (docs/auto-field.md):
//  1. alignment data: sharp feature and border edges become hard directions (features.h),
//     principal curvature directions weighted by anisotropy |k1 - k2| soft alignment (curvature.h);
//  2. the smoothest aligned field, globally (Knöppel et al. 2013, smooth_field.h), whose
//     singularities are read off by principal matching;
//  3. clean-up: clusters of index sum 0 (pairs, a +1/2 between two -1/4, ...) closer than a few
//     quads cancel, then wider ones while the design's smoothness energy stays within a tolerance
//     (the index sum stays chi; singularities on feature faces stay);
//  4. the cleaned set goes to Zipping and the design algorithm (design.h) with the feature
//     directions as hard constraints, so the final field has exactly that set; for N = 4 the
//     generator loops' turning numbers are fixed to whole turns (seamless_loops);
//  5. user edits (add, remove, move singularities) are applied on top of the automatic choice.
#pragma once
#include "field/design.h"
#include "field/features.h"
#include "field/spread_curvature.h"
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace qr {

struct AutoFieldOptions {
  int N = 4;
  FeatureOptions features;
  bool curvature_alignment = true;
  int curvature_smoothing = 5;     // at least this many rounds of averaging of the curvature tensor (curvature.h),
                                   // and (target edge length / mean edge length)^2 (at most 200)
  // lambda of smooth_field.h: follow curvature beyond ~sqrt(A / lambda). 10 keeps the field mostly
  // the smoothest one (Knöppel's "s"-like trade-off): at 100 curvature noise of organic meshes
  // added singularities (spot 52 -> 60, skull_lowres 92 -> 96, nefertiti 172 -> 184).
  double alignment_weight = 10;
  double target_edge_length = 0;   // 0 = the mesh's mean edge length
  // The smooth field and the design transport across dual edges with the angle defects spread
  // over this x target edge length (spread_curvature.h), so that a coarse and a fine mesh of one
  // shape have the same singularities at the quads' scale (spot_lowres at spot_lowres' mean
  // edge 28 -> 8, spot 7 -> 8); 0 = the mesh's own. Principal matching (the re-check) keeps the
  // mesh's own. Not with fill_holes.
  double curvature_spread = 1;
  double cancel_distance = 2;      // clusters of index sum 0 within this x target edge length cancel
  // Stages of wider clusters (radius x2 each) that cancel while the design's smoothness energy
  // grows by at most cancel_energy_tolerance (relative) per stage (a stage that costs more is
  // retried with its tighter half, twice at most).
  int cancel_stages = 5;
  double cancel_energy_tolerance = 0.2;
  double cancel_energy_limit = 1.5;  // and to at most this x the energy after the close clusters cancelled
  // Protrusions (horns, ears): cancelled wider clusters whose members of the same sign lie within
  // protrusion_join x target edge length of each other form a group; it is restored when the
  // angle defect nearer to its + members than to its - ones (the cap) is at least protrusion_min_cap
  // turns and within a factor protrusion_match of what its + cones stand for, and it spans at
  // least protrusion_min_radius x target edge length. Largest caps first, at most protrusion_budget
  // x the kept singularities in all (0 turns it off).
  double protrusion_join = 4;
  double protrusion_min_cap = 0.75;
  double protrusion_match = 1.5;
  double protrusion_min_radius = 4;
  double protrusion_budget = 2;
  // ... and its largest cluster radius is at most protrusion_max_extent x sqrt(area of its
  // component): a protrusion is a small part of the shape. A group as wide as half the shape
  // matches its cones whatever the shape (a wide region of positive curvature holds + cones), so
  // only the budget decided, and it depends on what the re-check kept: skull (100k faces) and
  // skull_lowres (10k) at 2000 quads have the same group (19 h wide, 0.43 sqrt(area)), rejected on
  // skull by the budget (8 kept), restored on skull_lowres (26 kept). The groups restored on the
  // shared meshes are at most 0.25 wide (spot_lowres at 5000 quads, horn and ear as one group).
  double protrusion_max_extent = 0.3;
  // A vertex where principal matching of a design reads another index than the design's restores
  // the cancelled cluster with a member nearest to it within that cluster's radius (at least one
  // target edge length); beside a cone of the tessellation (on a component judged a smooth
  // tessellation, features.h, a vertex holding a quarter turn of angle defect or more by itself,
  // or its neighbour) within restore_distance x target edge length at most. Within the cluster's
  // radius alone (up to 64 h for the wider stages' clusters), skull_lowres at 2000 quads restored
  // 30 clusters for the same few vertices beside its teeth (135-155 degrees at single vertices),
  // which disagreed again after each restore: 26 singularities against the fine skull's 8; within
  // 2 h, 18. Within 2 h everywhere changed CAD and fine meshes too (sf129110_genus24 at 5000
  // quads 0.73 -> 1.13 %, stanford_bunny_original 0.65 -> 0.94 %), hence the gate.
  double restore_distance = 2;
  // Where principal matching of the final design reads other indices, those vertices and their
  // interior neighbours get their index from the design (remainder vertices), at most this many
  // times, before principal matching's set is adopted (0: adopt at once).
  int free_rounds = 12;
  // Whether principal matching of the design must read exactly the reported set (nsymfield: the
  // re-check of issue #3): cancelled clusters are restored and the set settled (adopted, freed,
  // read) where it reads others. Off, the design's set stands and the disagreement is reported
  // (principal_matches false): quadremesh's map follows the design's period jumps, and the pairs
  // restored for principal matching's sake lie closer than a quad, where the map merges them (the
  // held-out man at 5000 quads: 271 singularities, 139 irregular vertices).
  bool match_principal = true;
  EdgeWeights weights = EdgeWeights::geometric;
  bool fill_holes = false;
  // N = 4 only: on a component without singularities, every homology generator loop gets a whole
  // turning number (trivial Z4 holonomy), which a seamless integer-grid map needs there (a torus
  // field with no singularity and a quarter turn along a loop has none); the design picks the
  // smoothest whole number. Components with singularities keep their loops free: their cones make
  // the holonomy, and fixing it cost cancellations (eight: 8 -> 24 singularities). Loops around
  // borders stay free.
  bool seamless_loops = true;
  bool quiet = true;
};

// A singularity given by vertex number or by a point (snapped to the closest surface vertex).
struct VertexRef {
  int vertex = -1;
  bool has_position = false;
  Vec3 position{0, 0, 0};
  std::string where;  // "edits.json: add[0]", for messages
};

// User edits on top of the automatic singularities (the user's word wins).
struct AutoEdits {
  struct Add {
    VertexRef at;
    int numerator = 0;
  };
  struct Move {
    VertexRef from, to;
  };
  std::vector<Add> add;
  std::vector<VertexRef> remove;  // the automatic singularity at (or nearest to) each reference
  std::vector<Move> move;
  std::vector<DirectionConstraint> directions;  // extra hard directions; they replace a feature's on the same face
};

// automatic: the clean-up's set; design: the index the design chose at a freed vertex
// (AutoFieldOptions::free_rounds); user_added, moved: the user's edits; principal: read from the
// final angles by principal matching where no design settled it (AutoFieldStats::read_by_principal).
enum class SingularityOrigin { automatic, design, user_added, moved, principal };

struct AutoSingularity {
  Singularity singularity;
  SingularityOrigin origin = SingularityOrigin::automatic;
  int from_vertex = -1;  // for moved ones: where the automatic choice had it
};

// A homology generator loop whose turning number the automatic stage chose (seamless_loops).
struct LoopChoice {
  int component = -1, length = 0;  // length: dual edges crossed
  int smooth = 0;   // N * T of the smooth field (principal matching)
  bool constrained = false;  // to a multiple of N in the final design (its component has no singularity)
  bool met = false;          // and the design could take it (DesignResult::loops_met)
  int final = 0;    // N * T of the final field: the multiple of N the design chose, if constrained
};

struct AutoFieldStats {
  int feature_edges = 0, border_edges = 0, constrained_faces = 0;
  int found = 0;              // singularities of the smooth field (principal matching)
  int cancelled_clusters = 0;
  int restored_clusters = 0;  // cancellations undone because the design could not do without them
  int restored_protrusions = 0;     // groups of cancelled clusters around a protrusion restored (AutoFieldOptions)
  int protrusion_singularities = 0; // and their singularities
  int freed_vertices = 0, free_rounds = 0;  // vertices whose index the design chose, designs redone for it
  int adopted = 0;            // vertices whose index was taken from principal matching of a design (no cluster to restore)
  int cancel_stages_accepted = 0;              // wider stages whose energy stayed within the tolerance
  std::vector<std::vector<int>> cancelled;     // vertices of each cancelled cluster (index sum 0)
  double energy_smooth = 0;   // smoothness energy (16) of the smooth field under principal matching
  double energy_close = 0;    // of the design once the clusters within the cancel radius are gone
  int removed_by_user = 0;
  double aligned_fraction = 1;          // feature edges whose field is within 1 degree of the edge
  double aligned_fraction_unreleased = 1;  // the same, leaving out edges released at conflicting corners
  double max_feature_deviation_deg = 0;
  bool smooth_eigenvector = false;
  SpreadStats spread;                   // the curvature spreading (AutoFieldOptions::curvature_spread)
  bool principal_matches = false;       // principal matching of the output == the designed set
  std::vector<Singularity> principal_extra;  // if not: the differing vertices (index by principal matching)
  // Where no design settled principal matching: the vertices it read otherwise, whose indices the
  // final field takes from principal matching's period jumps (auto_field, after step 4).
  std::vector<Singularity> read_by_principal;
  std::vector<LoopChoice> loops;
  std::vector<StageTime> times;
};

struct AutoFieldResult {
  Features features;
  std::vector<double> smooth_theta;           // the global field (stage 2)
  std::vector<Singularity> smooth_singularities;
  std::vector<AutoSingularity> singularities; // the final set with provenance, in vertex order
  DesignConstraints constraints;              // what design_field was given
  DesignResult design;
  AutoFieldStats stats;
};

// Runs stages 1-5. Throws InputError on bad edits (unknown vertex, nothing to remove near a
// point, a border vertex) and, with the field core's message, when the edited set breaks
// Poincaré–Hopf on a closed component.
AutoFieldResult auto_field(const TriMesh& mesh, const AutoFieldOptions& options, const AutoEdits* edits = nullptr);

// True when the JSON text is an object with "auto": true (an edits file rather than a plain
// constraints file). Malformed JSON gives false (the constraints reader reports it).
bool is_auto_constraints(const std::string& json_text);

// Parses an edits file: {"auto": true, "N": 4,
//   "add": [{"vertex": 17, "index": "1/4"}, {"position": [x, y, z], "index": "-1/4"}],
//   "remove": [{"vertex": 5}, {"position": [x, y, z]}],
//   "move": [{"from": {"vertex": 5}, "to": {"position": [x, y, z]}}],
//   "directions": [...as in constraints_io.h...]}
// Positions snap to the closest surface vertex. N from the file unless N_forced. Strict like
// constraints_io: unknown keys and wrong types are errors naming the entry.
AutoEdits parse_auto_edits(const std::string& json_text, const std::string& source, const TriMesh& mesh,
                           int* N, bool N_forced);

// Same, from a file.
AutoEdits read_auto_edits(const std::string& path, const TriMesh& mesh, int* N, bool N_forced);

// "auto", "user_added" or "moved".
std::string origin_name(SingularityOrigin origin);

// The report section of an automatic field (features, conflicts, cancelled pairs, the final
// singularities with their origin, alignment and timing figures), for field_report's "auto" key.
nlohmann::json auto_field_report(const TriMesh& mesh, const AutoFieldResult& result);

}  // namespace qr
