// Relief finer than the quads: a corrugation of sharp lines (a screw's thread, knurling, a stack
// of thin fins) whose neighbouring lines lie closer than about a quad edge on both sides. Quads of
// that size cannot follow such lines: held as hard constraints, flat crests and roots 0.3 h wide
// and flanks 1.7 h long, the same crest line coming back a turn later (a helix), they ask the
// integer-grid map for iso-lines it cannot make (m3x10_screw at 5000 quads, thread pitch 2.3 h:
// "the field admits no seamless grid", PGP at h, 362 quads + 6, Hausdorff 29.9 %; released, 4984
// quads + 2, 1.7 %). The quads then smooth over the relief instead (docs/conditioning.md, session 13).
#pragma once
#include "field/mesh.h"
#include <vector>

namespace qr {

// Which interior sharp edges of `mesh` (dihedral angle above feature_angle_deg) lie on fine relief
// at quad edge length h. A sharp edge has a neighbour on a side when a sharp edge nearly parallel to
// it (within 20 degrees) has its midpoint within spacing * h (conditioning: 3 h) of the edge's midpoint and off the
// edge's line (by a quarter of that on the same line, a sixteenth on another), on that side of it
// (the side of the surface across the edge, about the mean normal of its two faces). An edge with neighbours on both sides is relief;
// a thin wall's rim or a chamfer has them on one side only. Lines of sharp edges (features.h
// sharp_lines) at least line_length * h long whose relief edges make up at least half their length
// are relief as a whole (the thread's first and last turn, with no line beyond them, go with it).
// Short lines are left alone: couplingdown's steps at 5000 quads (single 90-degree edges of 0.5 h,
// convex and concave side by side) passed the rest, and released they took its Hausdorff distance
// from 1.6 to 3.5 %. And relief is only released where it makes the part: when its edges are at
// least `share` of the sharp edges' length (m3x10_screw 95 %; couplingdown's stepped bores, two
// lines of 19 and 29 h whose steps are 0.7 h, passed every test above and, released, still took
// it to 3.5 %). Returns per edge 1 for relief (none when below the share).
std::vector<char> fine_relief_edges(const TriMesh& mesh, double h, double feature_angle_deg, double spacing,
                                    double line_length, double share);

}  // namespace qr
