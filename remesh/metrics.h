// Quality figures of an extracted quad mesh: counts, valences, topology, angles, distances.
#pragma once
#include "field/field.h"
#include "field/mesh.h"
#include "remesh/components.h"
#include "remesh/project.h"
#include "remesh/quad_mesh.h"
#include <map>
#include <nlohmann/json.hpp>

namespace qr {

struct QuadMetrics {
  int vertices = 0, edges = 0, faces = 0;
  std::map<int, int> faces_by_size;      // polygon size -> count
  std::map<int, int> interior_valence;   // valence -> count, interior vertices
  std::map<int, int> border_valence;     // valence -> count, border vertices
  int irregular_interior = 0;            // interior vertices of valence != 4
  int irregular_border = 0;              // border vertices of valence other than 3 (2 at corners not counted)
  int euler = 0, genus = 0, borders = 0, components = 0;  // chi = V - E + F; genus summed over components
  int nonmanifold_edges = 0;             // edges with more than two faces, or used twice the same way
  double angle_p01 = 0, angle_p99 = 0, angle_min = 0, angle_max = 0;  // corner angles, degrees
  int degenerate_faces = 0;              // repeated vertex, or area below 1e-12 of the bbox diagonal^2
  int flipped_faces = 0;                 // normal opposite to the input's own component's (only with an input)
  // One-sided Hausdorff distances in % of the input's bounding-box diagonal (only with an input):
  // from samples of the quads (vertices, edge midpoints, face centres) to the input, and from the
  // input's vertices and face centroids to the quads.
  double quads_to_input = 0, input_to_quads = 0;
  double mean_input_to_quads = 0;        // mean distance of the input's vertices to the quads, same unit (not in
                                         // to_json; only when asked for, else 0)
  double diagonal = 0;
};

// Whether polygon `face` of `quads` is degenerate: a vertex repeated, or half its vector area at
// most 1e-12 diagonal^2 (`diagonal`: of the quads' bounding box).
bool degenerate_face(const QuadMesh& quads, const std::vector<int>& face, double diagonal);

// Whether polygon `face` of `quads` is flipped: its vector area has a negative dot product with the
// normal of the `surface` triangle closest to its centroid.
bool flipped_face(const QuadMesh& quads, const std::vector<int>& face, const SurfaceTree& surface);

// Figures of `quads` (degenerate faces by degenerate_face); with `input`, also flipped faces
// (flipped_face) and distances. `input_tree`, when given, is a
// SurfaceTree of `input` (a caller that also projects onto the input builds it once: at 1M input
// faces a tree costs about 1.3 s and 200 MB); without it one is built here. Without `with_mean`,
// mean_input_to_quads is left 0 and the input -> quads maximum skips the queries that cannot change
// it (SurfaceTree::max_distance): a map being compared needs only the maxima.
// A face is judged against the component of the input its own component lies on (remesh/components.h:
// `input_parts`, surface_components(*input), built here when not given).
QuadMetrics quad_metrics(const QuadMesh& quads, const TriMesh* input = nullptr, const SurfaceTree* input_tree = nullptr,
                         bool with_mean = true, const SurfaceComponents* input_parts = nullptr);

// QuadMetrics::mean_input_to_quads of `quads` and `input` alone, the same value as quad_metrics with
// with_mean gives (for a map measured without it and kept).
double mean_input_to_quads(const QuadMesh& quads, const TriMesh& input);

nlohmann::json to_json(const QuadMetrics& m);

// The quads' border valences against the field's border corners (field/report.h border_corners,
// N = 4): a quad mesh following the field has valence 3 - k at a corner of numerator k and 3 at the
// other border vertices, so "irregular vertices are exactly the singularities" extends to borders
// as "border vertices of valence other than 3 are exactly the corners". Counts only, per valence:
// "expected" (from the corners), "found" (border vertices of the quads other than valence 3),
// "excess" (sum of found beyond expected) and "missing" (expected beyond found).
nlohmann::json border_corner_check(const QuadMetrics& m, const std::vector<Singularity>& corners);

// Largest distance of the points to the input, in % of its bbox diagonal; `input_tree` as for quad_metrics.
double max_distance_percent(const std::vector<Vec3>& points, const TriMesh& input,
                            const SurfaceTree* input_tree = nullptr);

}  // namespace qr
