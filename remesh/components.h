// Quads placed on their own component of the surface. An input of several components that touch
// or cross (the bones of a skeleton at their joints, a plane's wing through its fuselage) has
// places where another component is nearer than a quad's own: projected there, a vertex lands on
// the neighbour, and the quads are judged flipped against its normal (held-out bones at 5000
// quads: 73 of its 75 flipped quads). A valid output has the input's components, one for one, so
// each of its components can be placed on, and judged against, the one it stands for.
#pragma once
#include "remesh/project.h"
#include "remesh/quad_mesh.h"
#include <deque>
#include <functional>
#include <vector>

namespace qr {

// A surface's connected components, each a mesh of its own (its faces in the surface's order) with
// its tree. Empty (no meshes) for a surface of one component: the whole serves.
struct SurfaceComponents {
  std::vector<int> face_component;  // per face of the surface
  std::vector<TriMesh> meshes;      // per component
  std::deque<SurfaceTree> trees;    // of `meshes`
};
SurfaceComponents surface_components(const TriMesh& surface);

// The connected components of a quad mesh (faces sharing a vertex), and for each the component of
// a surface it lies on.
struct QuadComponents {
  std::vector<int> vertex_component;  // per vertex of the quads, -1 for a vertex of no face
  int count = 0;
};
QuadComponents quad_components(const QuadMesh& quads);

// Per component of `quads`: the component of `parts` (of the surface whose tree is `whole`) that
// most of its vertices are nearest, ties to the lower number. Empty unless that is one for one
// (as many components on both sides, each surface component taken once): then the whole surface
// serves every vertex.
std::vector<int> components_lying_on(const QuadMesh& quads, const QuadComponents& components,
                                     const SurfaceTree& whole, const SurfaceComponents& parts);

// Per face of `quads`: the tree it is placed on and judged against, that of the surface component
// its component lies on (components_lying_on), or `whole` for every face when there is none.
std::vector<const SurfaceTree*> face_surfaces(const QuadMesh& quads, const SurfaceTree& whole,
                                              const SurfaceComponents& parts);

// Runs `step(piece, vertex, c)` on each component c of `quads` as a mesh of its own: `piece` holds
// the component's faces with its vertices renumbered in index order, vertex[i] being piece vertex
// i's number in `quads`. The step may move the piece's points (not change its faces); they are
// written back. Components in order, each piece serially (a step may run in parallel inside).
void for_each_component(QuadMesh& quads, const QuadComponents& components,
                        const std::function<void(QuadMesh& piece, const std::vector<int>& vertex, int c)>& step);

}  // namespace qr
