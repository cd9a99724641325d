// Catmull–Clark with OpenSubdiv: the topology check of the quad mesh (Far::TopologyRefiner's
// validation plus its non-manifold tags), a uniformly refined preview, and limit-surface samples.
#pragma once
#include "field/mesh.h"
#include "remesh/quad_mesh.h"
#include <string>
#include <vector>

namespace qr {

struct SubdivisionCheck {
  bool valid = false;               // accepted by OpenSubdiv and manifold
  int nonmanifold_edges = 0, nonmanifold_vertices = 0;
  std::string message;              // OpenSubdiv's first complaint, or a summary
};

// Builds a Far::TopologyRefiner from the polygons (full topology validation) and reads its tags.
SubdivisionCheck check_subdivision_topology(const QuadMesh& mesh);

struct Subdivision {
  SubdivisionCheck check;
  QuadMesh refined;               // level `levels` of uniform Catmull–Clark refinement (all quads)
  std::vector<Vec3> limit_points; // the refined vertices pushed to the limit surface (PrimvarRefiner::Limit)
};

// Refines uniformly `levels` times (border edges and corners interpolated) and evaluates the limit
// positions of the last level. On a mesh OpenSubdiv refuses, returns only the failed check.
Subdivision subdivide(const QuadMesh& mesh, int levels);

}  // namespace qr
