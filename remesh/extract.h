// Quad extraction from a parameterization (in the manner of QEx, Ebke et al. 2013).
//
// Vertices are the integer points of (u, v) inside the non-singular faces; edges follow the integer
// iso-lines from each such point one unit in the four directions ±u, ±v, through triangles and
// across edges with the exact transitions; faces are the loops obtained by turning left at every
// vertex. Borders of the non-singular region are cut where the iso-lines cross them: the input's
// border becomes the output's border (border vertices on the input border), and each region of
// singular faces is closed by joining the iso-lines that enter it — straight through when they
// continue each other (in the chart unrolled along the region's boundary), at one new vertex
// otherwise, so a singularity of index k/4 becomes a vertex of valence 4 - k.
//
// Topology is decided by exact predicates only: the corner coordinates are snapped to a dyadic
// lattice so that the transitions (rotation in Z4, integer translation) are applied exactly, and
// every vertex's coordinates get a tiny deterministic offset (a few 1e-7 grid units) so that no
// grid point lies on an edge and no iso-line passes through a vertex (checked; a new offset is
// drawn if one does).
#pragma once
#include "field/mesh.h"
#include "param/parameterization.h"
#include "field/field.h"
#include "remesh/quad_mesh.h"
#include <map>
#include <string>
#include <vector>

namespace qr {

struct ExtractOptions {
  // The field's singularities (vertex, index numerator / 4), optional. A singular region holding
  // exactly one of them gets its vertex there; regions holding none are counted as dislocations.
  std::vector<Singularity> singularities;
  // Re-quadrangulate patches around the non-quads of a valid output (remesh/quadrangulate.h):
  // dislocation pairs of odd faces joined through their strip, large polygons cut into quads.
  bool quadrangulate = true;
  // When joins and polygons give no valid mesh, close the regions that are not disks (around a
  // handle, a whole component), then every region, by the input's own faces: the output then has
  // the input's topology, with triangles (and polygons around them) where the map gave no quads.
  // When the regions that are not disks are not enough, the input faces to keep are searched by
  // halving blocks of them while the output validates, so they stay only around the places the map
  // cannot cover (a handle inside a cell, a component that comes apart).
  // Off by default: a caller may prefer another map with all quads (a finer spacing) first.
  bool keep_input_faces = false;
};

struct ExtractStats {
  int singular_faces = 0;       // given singular, plus faces found folded or inconsistent
  int added_singular_faces = 0; // of these, the ones found folded (negative uv area) or inconsistent
  int grid_vertices = 0;        // integer points found inside non-singular faces
  int border_vertices = 0;      // vertices of the output on the input border
  int singular_regions = 0;     // connected regions of singular faces (with their boundary loops)
  int singular_vertices = 0;    // vertices placed inside singular regions (one per region at most)
  int through_edges = 0;        // iso-lines joined straight through a singular region
  int unmatched_traces = 0;     // traces whose reverse trace did not come back (inconsistent charts)
  int lost_borders = 0;         // input border loops that could not be kept (no output face around them)
  int small_holes = 0;          // border loops no iso-line or region reaches, kept in a ring of faces
  int open_regions = 0;         // singular regions touching the input border (closed up to it)
  int split_faces = 0;          // loops visiting a vertex twice, split there into simple polygons
  int hole_corner_splits = 0;   // ... of which around a hole reached at one vertex, split by a diagonal
  int merged_short_edges = 0;   // edges shorter than 1e-3 h whose ends were merged
  int grid_point_chain_vertices = 0;  // border chain vertices at which a grid point lies, merged into it
                                      // (only when the extraction is redone: see extract_quads)
  int straight_border_corners = 0;  // input border corners left out: the map runs the border straight
                                    // through them on an iso-line (see extract_quads)
  int perturbation_rounds = 0;  // offsets drawn until no predicate was degenerate
  int grown_faces = 0;          // faces made singular so that every singular region is a disk
  int crossing_joins = 0;       // straight-through joins refused because they crossed another one
  int singularity_regions = 0;  // singular regions holding at least one field singularity
  int multi_singularity_regions = 0;  // ... holding two or more
  int dislocation_regions = 0;  // singular regions holding none (an iso-line that ends: PGP dislocation)
  int singularity_irregular = 0;   // irregular output vertices made in regions with a field singularity
  int dislocation_irregular = 0;   // irregular output vertices made in dislocation regions
  int polygon_regions = 0;      // regions closed by one polygon through their cuts (fallback)
  int input_regions = 0;        // regions keeping the input's own faces (last fallbacks: any topology)
  int kept_input_faces = 0;     // ... their input faces
  std::vector<int> kept_input_vertices;  // ... the vertices of `mesh` on them, in increasing order
  int refined_cones = 0;        // cones whose star reached past a grid point, refined about the cone first
  int wrapped_cones = 0;        // interior cones whose star's (u, v) angle is not (4 - k) x 90 degrees (the map's)
  int requadrangulated_patches = 0;  // patches of faces replaced by a better quadrangulation
  int paired_odd_faces = 0;     // odd faces (triangles, pentagons) removed by pairing them through a strip
  int split_polygons = 0;       // polygons of 6 or more sides cut into quads (at most one triangle)
  int input_euler = 0, output_euler = 0;
  int nonmanifold_vertices = 0, nonmanifold_edges = 0;  // of the output (0 unless all fallbacks failed)
  bool valid = false;           // output manifold with the input's Euler characteristic, border loops, components
  // Why validation failed ("" when valid): the checks that failed with their counts, input -> output
  // ("2 non-manifold edges, 3 non-manifold vertices, the first at (x, y, z); chi 2 -> 0; border
  // loops 53 -> 49; components 20 -> 19"), of the last attempt (the one returned).
  std::string failure;
  std::map<int, int> faces_by_size;
};

// Extracts the polygon mesh of the integer iso-lines of `param` on `mesh`. Output vertices lie on
// the input surface (barycentric interpolation of the integer point in its face; border vertices
// on the border edges); faces are oriented like the input. `stats` may be null.
//
// Each singular region is first grown (by whole vertex stars) until it is a topological disk; its
// iso-lines are joined straight through when they continue each other and no two joins cross, the
// others meet at one vertex per part of the region the joins leave (at the field singularity when
// the region holds exactly one). Every border loop of the input becomes a border loop of the
// output with its vertices on the input border: regions touching the border are closed by
// polygons up to it, and a hole no iso-line reaches is kept inside the face around it by a ring
// of faces. The border's corners (turning by more than 30 degrees) are output vertices too, except
// where the map runs the border straight through one on an iso-line (a coarse input's border
// polygon): there it would split a quad's side into an odd face. The output is then validated (every edge in at most two faces, consistently oriented,
// every vertex star a single fan; Euler characteristic, border loops and components equal to the
// input's); if that fails, it is redone with those corners kept, then with each border chain vertex at which a grid point lies
// (a border on an iso-line) merged into that grid point, which removes the pinch the two made, and
// each iso-line that runs along the border (a border edge lying on it: a concave border corner on
// a grid point, a hole the map squeezed onto an iso-line) ended where it meets the border, so that
// such a grid point has only the sectors the surface has there; then regions around failing vertices, then all regions, are closed instead by one polygon
// through their cuts (a fan of quads round a centre from six cuts on), which keeps a disk a disk;
// then, with `keep_input_faces`, the regions that are not disks (around a handle, or a whole
// component), and at last every region, keep the input's own faces (triangles with the cuts of the
// iso-lines on their sides), so the output has the input's topology whatever the map (tested);
// after that last one, a search by halving (from every face kept, a block of kept faces replaced by
// one of its halves whenever the output still validates, the regions that are not disks keeping
// their faces too) finds a smaller set of input faces to keep, taken when it gives more quads
// (a step's two halves are extracted at once on two threads; the result does not depend on it).
// `stats->valid` tells whether validation passed; `stats->input_regions` how many regions kept
// the input's faces, `stats->kept_input_faces` how many faces they have.
QuadMesh extract_quads(const TriMesh& mesh, const Parameterization& param, const ExtractOptions& options,
                       ExtractStats* stats);
QuadMesh extract_quads(const TriMesh& mesh, const Parameterization& param, ExtractStats* stats);

}  // namespace qr
