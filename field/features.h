// Sharp features as hard direction constraints: edges whose dihedral angle exceeds a threshold, and
// border edges, constrain the faces beside them to follow the edge. On organic and scanned meshes
// many edges exceed a moderate threshold as isolated noise (a coarse cow at 35 degrees: 182 edges,
// a 100k-face scan: 5746); a feature line, unlike noise, continues, so an edge below the strong
// angle counts only as part of a line of at least `min_line_edges` sharp edges that continue each
// other nearly straight. And a crease, unlike a strongly curved region of a coarse mesh (a horn's
// tip), is sharp relative to its surroundings: its dihedral angle must be at least `contrast` times
// the mean of the other edges of its two faces that are not on its line. A short line (below
// weak_line_length, so admitted by being strong) must also separate the surface at the output's
// scale: the faces on its two sides are not joined by a walk within 2/3 min_line_length of the edge
// that crosses neither the line, a long line, nor an edge nearly as sharp (on a coarse organic mesh
// refined by conditioning, the strong facet edges at a horn's tip are walked around; at a CAD corner
// the other creases bar the way). Where feature lines meet at an angle far from a multiple of 90
// degrees (a cross field cannot follow both), the weaker line gives up its constraint on the faces
// at that corner, and the corner is reported; two border edges never do (a border vertex carries
// no index, so the field follows both: it turns with the border or makes a quad corner there).
#pragma once
#include "field/design.h"
#include <vector>

namespace qr {

struct FeatureOptions {
  double feature_angle_deg = 35;    // an interior edge is sharp when its dihedral angle exceeds this
  double strong_angle_deg = 60;     // ... and a feature by itself when it exceeds this
  int min_line_edges = 3;           // below the strong angle: the edge's line has at least this many edges
  double line_turn_deg = 20;        // sharp edges at a vertex continue one line when they turn less than this (45: the
                                    // zigzag folds of scans made lines whose faces forced singularity pairs; nefertiti 120 -> 46)
  double min_line_length = 0;       // the line is at least this long (model units; auto_field: 3 target edge lengths); half for strong edges
  // A line all of whose edges are below the strong angle is at least this long (auto_field: 8 target
  // edge lengths): on scans and on refined coarse organic meshes such lines are the facets' and the
  // scanner's folds (nefertiti at 5k quads: 315 of 728 feature edges), while a CAD part's weak
  // creases are long (fandisk keeps all 17).
  double weak_line_length = 0;
  double contrast = 2;              // an interior feature edge is this many times sharper than its surroundings
  bool borders = true;              // border edges are features
  // A component that is a coarse tessellation of a smooth surface (smooth_tessellations) has no
  // folds as features: there, an interior sharp edge must lie on a crease line (closed, or at least
  // weak_line_length long) beyond which the surface does not bend on within `bend_radius` (0:
  // min_line_length; continuing_bends with bend_share). Judged as conditioning judges the
  // components it refines smoothly (conditioning.h fold_share, fold_length), plus the angle test:
  // at least band_share of the sharp length within band_deg above the feature angle. 0 fold_share
  // turns it off.
  double fold_share = 0.3;
  double fold_length = 1;
  double band_deg = 10;
  double band_share = 0.25;
  double bend_radius = 0;
  double bend_share = 0.5;
  double corner_tolerance_deg = 20; // lines meeting within this of a multiple of 360/N degrees agree
};

// Where two feature edges meet at an angle an N-field cannot follow exactly.
//  corner: at `vertex` the lines meet far from a multiple of 360/N degrees (e.g. 45): the weaker
//          edge `released_edge` constrains neither of its faces, `kept_edge` does (never two
//          border edges).
//  face:   one face has both edges and can follow only one (they are within the corner tolerance
//          but more than 1 degree off a multiple of 360/N): `released_edge` is not followed in `face`.
struct FeatureConflict {
  enum Kind { corner, face } kind = corner;
  int vertex = -1;
  int kept_edge = -1, released_edge = -1;
  int face_number = -1;  // for face conflicts
  double angle_deg = 0;  // angle between the two edges at the vertex
};

struct Features {
  std::vector<char> is_feature;                 // per edge
  std::vector<int> edges;                       // feature edges, in edge order
  std::vector<DirectionConstraint> directions;  // one per constrained face, in face order
  std::vector<int> constraining_edge;           // per face: the feature edge it follows, or -1
  std::vector<FeatureConflict> conflicts;       // corner conflicts in vertex order, then face ones
  std::vector<char> released;                   // per edge: released at a corner or in a face
  int smooth_folds = 0;  // sharp edges not followed because their component is a smooth tessellation
  std::vector<char> smooth_tessellation;  // per face: its component is a smooth tessellation (smooth_tessellations)
};

// Dihedral angle of interior edge e (0 = flat), in radians; pi for a border edge.
double dihedral_angle(const TriMesh& mesh, OpenMesh::EdgeHandle e);

// Per edge 1 where it is interior and its dihedral angle exceeds feature_angle_deg (degrees).
std::vector<char> sharp_edges(const TriMesh& mesh, double feature_angle_deg);

// The lines of the sharp edges (sharp: per edge): edges meeting at a vertex belong to one line when
// they continue each other within line_turn_deg of straight. Returns per edge the line's
// representative edge (the same for all edges of a line), -1 for edges that are not sharp.
std::vector<int> sharp_lines(const TriMesh& mesh, const std::vector<char>& sharp, double line_turn_deg);

// Which sharp edges of a mesh coarser than the output are creases, to be kept when conditioning
// refines it (field/conditioning.h), the others being folds of a coarse tessellation of a smooth
// surface, to be smoothed away. Sharp: interior, dihedral above feature_angle_deg. A sharp edge is
// a crease when its line (sharp_lines) is closed, or at least min_length long (conditioning: 8 h,
// auto_field's weak_line_length). Why length and not contrast: a decimated smooth part
// (rocker_arm_1250) is large flat facets meeting at folds, so most of its folds are as sharp
// against their neighbours as a CAD crease (244 of its 307 sharp edges pass the 2x contrast test),
// but its fold lines are short and end in the open or at other folds in any direction (76 of 307
// edges on lines of 8 h or more at 5000 quads), while a CAD part's creases run along its faces
// (fandisk 579 of 716, cube_meshed and block_admesh all, the closed rims of the holes of part,
// joint, couplingdown, chassis_upright). Failure modes: a coarse prism (a finger of hand_lowres_open
// as a hexagonal tube) has long steady folds and keeps them; a short crease that does not close
// (a small chamfer) is smoothed. Returns per edge 1 for a crease, 0 otherwise (not sharp, or a fold).
std::vector<char> coarse_creases(const TriMesh& mesh, double feature_angle_deg, double line_turn_deg,
                                 double min_length);

// Which crease lines of a coarse smooth surface (crease: per edge, e.g. coarse_creases' long lines)
// are bends that go on: lines along which the surface beyond the line keeps turning the same way,
// so that the line is one fold of a curved strip (a fillet or a finger tessellated by a few long
// facets), not a step between two flat-ish sides. Per crease edge of dihedral angle t between
// faces a and b: the faces reached from b without crossing the edge's line, their centroids within
// `radius` of the edge's midpoint and within 60 degrees of the edge's cross direction, are turned
// from a's normal by up to t + c; the edge goes on by c / t, the larger of its two sides. A line
// goes on when the median over its edges is at least `share` (conditioning: 0.5 within 3 h). A CAD
// part's creases are safe from this only because conditioning asks it of components already judged
// coarse smooth surfaces: thin walls bend on the same way within a few h (at 5000 quads, within 3 h:
// 700 of couplingdown's 1012 long-line edges, 291 of deckel's 644, all 274 of blade's).
// Returns per edge 1 for an edge of a line that goes on, 0 otherwise.
std::vector<char> continuing_bends(const TriMesh& mesh, const std::vector<char>& crease, double line_turn_deg,
                                   double radius, double share);

// Which faces lie on a connected component that is a coarse tessellation of a smooth surface, not
// a part with designed creases. Sharp: the interior edges among `sharp` (per edge; border edges
// are left out, they would join fold lines into long ones); folds: sharp edges that are not creases (coarse_creases' rule: lines closed or at least
// options.weak_line_length long). A component is such a tessellation when (1) its folds make up at
// least fold_share of its sharp edges' length and are at least fold_length x sqrt(its area) long
// (conditioning's test, conditioning.h), and (2) at least band_share of that sharp length lies on
// edges within band_deg above the feature angle. Why (2): on a tessellated smooth surface the
// dihedral angles grow with edge length / curvature radius and spread continuously, so the sharp
// ones are the tail of that spread, most just above any threshold (organic meshes at 35 degrees:
// 32 to 69 % of the sharp length below 45); a designed crease's angle is the design's, whatever
// the tessellation (90 degrees on most parts): joint (446 faces) has a fold share of 0.74 at its own
// mean edge but none of its sharp length below 45 degrees, cheese_genus133 0.72 and none either.
// Returns per face 1 on such a component.
std::vector<char> smooth_tessellations(const TriMesh& mesh, const std::vector<char>& sharp, const FeatureOptions& options);

// Name of the vertex property (char, 1 = placed) that conditioning puts on a mesh some of whose
// vertices it placed on the Phong surface of a coarse smooth surface's facets (conditioning.h
// phong_lift_limit). Where the coarse folds were sharp (70 to 130 degrees on skull_lowres' eye
// sockets and teeth), that surface keeps a kink of 35 to 100 degrees along them, and detect_features
// found it as short strong lines (skull_lowres at 5000 quads: 147 feature edges after conditioning
// with all its folds smoothed; 68 singularities with them, 16 without, skull 14). An interior edge
// with an end on that surface is no feature: conditioning has judged the surface there smooth, and
// the creases it kept keep their vertices on the facets.
inline constexpr const char* kOnPhongSurface = "qr:on_phong_surface";

// Finds the feature edges (borders; interior edges sharper than the feature angle on a line long
// enough by the options above, half as long for edges sharper than the strong angle, sharper than
// their surroundings by the contrast, and, on a short line, separating the surface; none with an end
// marked kOnPhongSurface; on a smooth tessellation (smooth_tessellations) only creases the surface
// does not bend on beyond) and the
// direction constraints they give (one per face beside a feature edge, along the strongest such
// edge of the face that is not released at a corner). N is the symmetry order the constraints are
// for (features agree modulo 360/N degrees).
Features detect_features(const TriMesh& mesh, int N, const FeatureOptions& options = {});

}  // namespace qr
