// Topology of a mesh, per connected component: Euler characteristic, genus, borders, and a homology
// basis of dual cycles (2g generators by tree–cotree, plus b − 1 border rings).
#pragma once
#include "field/mesh.h"
#include <vector>

namespace qr {

// A closed path in the dual graph: halfedges whose dual edges are walked in order
// (face(h[i]) -> face(opposite(h[i])) == face(h[i+1])).
struct DualCycle {
  std::vector<OpenMesh::HalfedgeHandle> halfedges;
};

struct Component {
  int vertices = 0, edges = 0, faces = 0;
  int borders = 0;   // number of border loops
  int euler = 0;     // chi = V - E + F
  int genus = 0;     // from chi = 2 - 2g - b
  int first_face = -1;  // lowest face index of the component
};

struct Topology {
  std::vector<int> face_component;    // per face
  std::vector<int> vertex_component;  // per vertex (-1 for isolated vertices)
  std::vector<Component> components;
  // Border loops, each as the halfedges of the border (face(h) invalid), in order.
  std::vector<std::vector<OpenMesh::HalfedgeHandle>> border_loops;
  std::vector<int> border_component;  // per border loop
};

// Components, border loops, chi and genus of every component.
Topology compute_topology(const TriMesh& mesh);

// The dual cycle that circles border loop `loop` through the faces touching it (oriented like the
// cycle around a virtual vertex filling the hole).
DualCycle border_ring(const TriMesh& mesh, const std::vector<OpenMesh::HalfedgeHandle>& loop);

// The dual cycle around an interior vertex (∂v*).
DualCycle vertex_cycle(const TriMesh& mesh, OpenMesh::VertexHandle v);

struct HomologyBasis {
  std::vector<DualCycle> generators;    // 2g per component (tree–cotree)
  std::vector<DualCycle> border_rings;  // b − 1 per component
  std::vector<int> generator_component, border_ring_component;
};

// Homology basis of dual cycles of every component (Theorem 2.2's 2g + b − 1 cycles).
HomologyBasis homology_basis(const TriMesh& mesh, const Topology& topology);

}  // namespace qr
