// Turning the non-quads of an extracted polygon mesh into quads by local re-quadrangulation.
//
// PGP dislocations (an iso-line that ends) leave odd faces — a triangle and a pentagon, often a few
// quads apart — and failed regions leave large polygons. A patch of faces whose union is a disk
// (a face alone, two odd faces and the shortest strip of faces joining them, a vertex star) is
// replaced by the best quadrangulation of its boundary polygon (all quadrangulations enumerated up
// to 14 sides, larger polygons cut down by quad ears first; an odd polygon keeps one triangle).
// Best = fewest non-quads, then fewest irregular vertices (valence != 4 inside, != 2, 3 on the
// border), then no folded corner, then corner angles nearest 90 degrees. A patch is replaced only
// when the count of non-quads and irregular vertices strictly decreases, and only by diagonals that
// are not already edges of the mesh, so the mesh stays a manifold with the same Euler characteristic.
#pragma once
#include "remesh/quad_mesh.h"
#include "remesh/project.h"
#include <vector>

namespace qr {

struct QuadrangulateStats {
  int patches = 0;            // patches replaced
  int paired_odd_faces = 0;   // odd faces removed by pairing them with another through a strip
  int traces = 0;             // iso-lines ending at a pentagon continued to a triangle or pentagon
  int split_polygons = 0;     // faces of 6 or more sides cut into quads (and at most one triangle)
  int removed_vertices = 0;   // vertices inside replaced patches (a vertex star re-quadrangulated)
  long long measured_polygons = 0;  // polygons whose corner angles were measured: the pass's work
};

// Improves `mesh` in place (it must be a manifold, consistently oriented polygon mesh). Returns the
// new index of every vertex (-1 for the removed ones): the old ones first, then those the pass
// made (edge midpoints of continued iso-lines); unused points are dropped.
std::vector<int> improve_quads(QuadMesh& mesh, QuadrangulateStats* stats = nullptr);

// Cuts each hexagon of `mesh` by a diagonal between two opposite interior corners of valence 4
// into two quads, where that diagonal is no edge yet and both quads keep the hexagon's
// orientation. A hexagon carries the index -2/4 of two valence-5 vertices; on closed meshes it
// sits on two -1/4 field singularities closer than a cell, and the cut makes exactly those two
// vertices. No vertex moves, appears or vanishes (vertex indices are kept; the two quads of a cut
// replace its hexagon at the end of the face list). Returns the number of hexagons cut.
int cut_hexagons(QuadMesh& mesh);

struct AllQuadsStats {
  int odd_faces = 0;         // faces of odd size before the pass
  int merged_pairs = 0;      // pairs of adjacent odd faces merged into one even polygon
  int paths = 0;             // dual paths between two odd faces
  int border_paths = 0;      // dual paths from an odd face to a border edge
  int absorbed_corners = 0;  // end triangles merged into the quad their path turns in (valence-5 corner)
  int edges_split = 0;       // edges split at their midpoint (crossed by an odd number of paths)
  int polygons_cut = 0;      // even polygons of 6 or more sides cut into quads by diagonals
  int fans = 0;              // even polygons cut into quads around a new centre vertex
  int left = 0;              // faces that are not quads after the pass (0 unless the mesh is not manifold)
  int irregular_before = 0;  // vertices of valence != 4 (inside) or > 2 (on the border)
  int irregular_after = 0;
};

// Makes every face of `mesh` (manifold, consistently oriented) a quad, accepting the irregular
// vertices that takes. Adjacent odd faces are merged first (pairs whose union is a simple even
// polygon, two triangles into an unfolded quad best-shaped first); each remaining odd face is
// joined by the cheapest dual path (Dijkstra over steps, turns and folded faces, through any faces)
// to an unpaired odd face or to a border edge; every edge crossed by an odd number of paths is
// split at its midpoint, so each face on a path gains two corners and each end one: all faces are
// then even. A triangle with a corner of valence 5 whose path turns about that corner in the next
// quad is merged into that quad instead of split: its +1/4 and the corner's -1/4 cancel, where the
// split leaves the 5 and a valence 3 at the midpoint. Every polygon that is not a quad is cut into
// quads by its best diagonals (the enumeration of improve_quads, its vertex and fold costs: a
// triangle's end leaves one valence-3
// vertex, a pentagon's one valence 5), or, where no diagonals keep it unfolded and oriented, into
// a fan of quads around a new vertex at its centroid. New points are projected onto `surface`
// (when given; not where that moves a midpoint by more than a quarter of its edge: another sheet).
// The Euler characteristic, borders, components and orientation are kept; vertex indices are kept,
// the new points appended. Returns what it did.
AllQuadsStats make_all_quads(QuadMesh& mesh, const SurfaceTree* surface = nullptr);

}  // namespace qr
