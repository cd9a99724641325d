// Untangling the output: moving the vertices of faces turned against the surface (issue #5).
#pragma once
#include "remesh/project.h"
#include "remesh/quad_mesh.h"
#include <algorithm>
#include <vector>

namespace qr {

struct UntangleStats {
  int flipped_before = 0;     // faces whose vector area opposes the input's normal at their centroid
  int degenerate_before = 0;  // faces of (near) zero area or with a repeated vertex
  int flipped_after = 0;
  int degenerate_after = 0;
  int moved_vertices = 0;     // distinct vertices moved
  int rounds = 0;             // rounds run (each visits the region once)
  // The figures of two parts of a mesh untangled apart (its components): counts add, rounds are the most.
  UntangleStats& operator+=(const UntangleStats& o) {
    flipped_before += o.flipped_before, degenerate_before += o.degenerate_before;
    flipped_after += o.flipped_after, degenerate_after += o.degenerate_after;
    moved_vertices += o.moved_vertices, rounds = std::max(rounds, o.rounds);
    return *this;
  }
};

// Moves vertices of `mesh` so that fewer faces are flipped or degenerate, by the metrics' measure
// (flipped_face against `measured_tree`, degenerate_face, remesh/metrics.h). The region is the vertices of those faces, grown by
// one ring of faces after a round that fixed none (at most kMaxGrowth times). Each region vertex
// in index order moves, within the input's tangent plane at it, to the centre of the largest
// circle inside its kernel (the intersection of the half-planes in which each face around it
// keeps a positive area against its own input normal: a small linear programme solved exactly by
// its vertices), the move bounded by a box of half its mean edge length, then onto the input. The
// move is kept only when the faces around the vertex then count fewer bad ones (or as many, with a
// larger smallest area), the closest point faces the same way, the vertex moved at most its mean
// edge length, and the edge midpoints and centroids around it stay within max(their distance
// before, 0.25 mean edge) of the input (the quads -> input samples of the metrics). `fixed`
// vertices (on sharp features; empty = none) and border vertices never move, nor vertices repeated
// in a face. Faces are judged and distances measured against `measured` (its tree
// `measured_tree`; the metrics' surface: conditioning places the quads on a rounded `input` and
// judges them against the file's facets), while moved vertices land on `input`. Last, the input ->
// quads samples of the metrics (`measured`'s vertices and face centroids) that came farther from
// the quads than the largest distance before put back the moved corners of the polygon nearest
// them, until none does (a vertex moved off a tip it sampled); if that turns more faces than
// before, nothing is kept. Then the folds left (several vertices deep, no single vertex's kernel
// in reach): each cluster of bad faces alone, with one ring of faces, then two (twice), moves jointly by
// descent on a penalty of the corners' areas below a margin (against the faces' input normals,
// each step in the tangent planes then onto the input, each vertex within 0.6 of its first mean
// edge of its start), kept when its faces count fewer flipped + degenerate ones, none more of
// either, none more with a negative corner (no bowtie), and its samples stay within max(before,
// min(0.25 mean edge, the mesh's quads -> input maximum)); the input -> quads samples that then
// got farther put back the joint moves within two rings of them; the joint moves stay only when
// the mesh then counts fewer bad faces. A mesh without a bad face is not touched. Deterministic
// (serial, index order).
UntangleStats untangle(QuadMesh& mesh, const SurfaceTree& input, const TriMesh& measured,
                       const SurfaceTree& measured_tree, const std::vector<bool>& fixed);

}  // namespace qr
