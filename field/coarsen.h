// Coarsening of inputs much finer than the quads need: the field, the parameterization and the
// extraction then run on a mesh with about `target_triangles_per_quad` triangles per quad, and the
// quads are projected back onto (and measured against) the original input. CGAL edge collapse
// (Surface_mesh_simplification, Lindstrom–Turk cost and placement); see docs/coarsening.md.
#pragma once
#include "field/features.h"
#include "field/mesh.h"

namespace qr {

struct CoarseningOptions {
  double quad_edge_length = 0;            // h, model units (> 0)
  double trigger_triangles_per_quad = 24;  // coarsen only inputs with more triangles per quad (area / h^2)
  double target_triangles_per_quad = 12;   // ... down to this many
  FeatureOptions features;                 // the edges kept: borders and detect_features' feature edges
};

struct CoarseningResult {
  bool coarsened = false;
  TriMesh mesh;              // the coarse mesh when coarsened, else empty
  int faces_before = 0, faces_after = 0;
  int kept_edges = 0;        // border and feature edges never collapsed (their vertices never moved)
  std::string skipped;       // why not coarsened (empty when coarsened): fine enough, or topology changed
};

// Coarsens `mesh` when it has more than trigger_triangles_per_quad triangles per quad of side
// h = options.quad_edge_length, to about target_triangles_per_quad per quad, by edge collapses
// that keep every border edge and feature edge (detect_features with options.features) in place:
// their vertices do not move, so borders and feature polylines are exactly the input's. A collapse
// that would turn a face normal by more than 90 degrees is refused (no fold-overs). Preserved: the
// Euler characteristic and border count of every component and the number of components (checked
// after the collapses; if they differ, nothing is returned, with `skipped` saying so). Vertex and
// face numbers are not kept. From 20,000 faces on, the Lindstrom-Turk collapses run on two halves
// on two threads, then on the band along their cut; the result still depends on the input alone.
// Throws InputError when h is not positive or the collapse fails.
CoarseningResult coarsen(const TriMesh& mesh, const CoarseningOptions& options);

}  // namespace qr
