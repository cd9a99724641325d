// quadremesh: remeshes a triangle mesh into quads, unattended. The pipeline of the whole project:
// load_mesh -> coarsening of inputs much finer than the quads (field/coarsen.h) -> automatic 4-field (field/auto_field.h) -> integer-grid map (param/integer_grid_map.h;
// periodic global parameterization, param/pgp.h, with --param pgp or as the fallback when the
// integer-grid map's quads fail validation; then the map at finer spacings) -> quad extraction (remesh/extract.h) -> projection onto the input and tangential
// smoothing, snapping of missed input corners (remesh/project.h); when the quads miss the input by
// more than 1 %, again (at most six times) with the size field of their measured error (param/size_field.h);
// when they still miss it and the integer-grid map integrates the field poorly, all of that again on
// the field made with fewer cancellation stages, or with the design's own set where the map merges cones -> OpenSubdiv topology check and limit surface (remesh/subdivision.h)
// -> metrics (remesh/metrics.h) -> OBJ/OFF/PLY written atomically (remesh/quad_io.h).
#include "field/auto_field.h"
#include "field/coarsen.h"
#include "field/conditioning.h"
#include "field/constraints_io.h"
#include "field/design.h"
#include "field/field_io.h"
#include "field/report.h"
#include "field/topology.h"
#include "param/integer_grid_map.h"
#include "param/parallel_chunks.h"
#include "param/param_obj.h"
#include "param/pgp.h"
#include "param/size_field.h"
#include "remesh/components.h"
#include "remesh/extract.h"
#include "remesh/metrics.h"
#include "remesh/project.h"
#include "remesh/quad_io.h"
#include "remesh/quadrangulate.h"
#include "remesh/subdivision.h"
#include "remesh/untangle.h"

#include "tools/cli_common.h"

#include <CLI/CLI.hpp>

#include <malloc.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <optional>
#include <span>
#include <sstream>

namespace {

constexpr int kDefaultQuads = 2000;
constexpr double kMaxQuads = 2e7;       // larger requests are refused before any work (memory)
constexpr double kNyquistEdges = 2;     // PGP aliases when h is below this many mesh edge lengths
// When the integer-grid map's quads fail validation at a spacing, spacings a few % off it are
// tried first: such failures are often local accidents of the rounding (elephant_with_holes at
// 2000 quads, rounded facets: valid at h = 0.0255 and 0.0263, not at 0.0259); then finer ones
// (2x and 4x the quads), where features and cones closer than a quad apart get room.
constexpr double kNudgeSteps[] = {0.97, 1.03};
constexpr double kRefineSteps[] = {0.7071067811865476, 0.5};
// With --faces, a valid map whose face count misses the request by more than this is redone once
// at the spacing that count calls for.
constexpr double kCountTolerance = 0.08;
// A map whose regions keep the input's faces gets up to this many calibrated maps (below).
constexpr int kKeepingCalibrations = 3;
constexpr int kSmoothingRounds = 5;
// Quad vertices placed on conditioning's rounded surface are kept within this (% of the
// bounding-box diagonal) of the file's facets: half the Hausdorff target, the rest for the chords.
constexpr double kReferenceDistance = 0.5;
// Input points farther than this many h from the smoothed quads get a vertex (remesh/project.h).
constexpr double kSnapTolerance = 0.5;
// Quads farther than this (Hausdorff, % of the bounding-box diagonal) from the input are redone
// with the error size field (param/size_field.h) driven by their measured distance, aiming at
// kErrorAim of the target (the map follows a size field only in part), at most kSizedSteps times;
// the nearest valid map within kSizedCountTolerance of --faces is kept. When an error step does
// not get nearer, the next one takes both maps' errors; when that does not either, the curvature
// size field at kRetrySizeTolerance is tried once (and error steps again on it when it got nearer).
constexpr double kHausdorffTarget = 1.0;
constexpr double kErrorAim = 0.8;
constexpr int kSizedSteps = 6;
constexpr double kRetrySizeTolerance = 0.05;
constexpr double kSizedCountTolerance = 0.15;
// A quad with an edge longer than this many h shrinks as a whole in the error size field.
constexpr double kStretchedEdge = 1.5;
// An error step whose map fails validation shrank so that the rounding folds (couplingdown at 5000
// quads: 2417 faces, chi -16 -> -6, where its parent validated), or whose field the map refuses
// (m3x10_screw's both-errors step): the next step from the same map shrinks each face by at most
// this factor instead of ErrorSizeOptions' 0.4, once.
constexpr double kMilderShrink = 0.7;
// When the kept map is still farther than kHausdorffTarget and the field's uniform map has a relaxed
// energy above kPoorlyIntegrable (rocker_arm's 4-singularity field 0.142; the kept maps of 29 of
// the README table's 34 meshes at 5000 quads 0-0.09), the field is made again with
// kFewerCancelStages fewer wider cancellation stages than its clean-up accepted (rocker_arm:
// 5 -> 3 stages, 4 -> 10 singularities, relaxed energy 0.069).
constexpr double kPoorlyIntegrable = 0.1;
constexpr int kFewerCancelStages = 2;
// A size-field step can reach the target by folding the map of such a field instead: rocker_arm at
// 20000 quads (4 singularities, relaxed energy 0.224) kept an error step at 0.86 % with 91
// irregular vertices. A kept size-field map with more irregular vertices than kFoldedIrregular x the
// singularities + kFoldedExtra asks for the field retry too (the only such run of the 64 shared
// meshes and the 51 held-out ones at 2000, 5000 and 20000 quads: then 18 singularities, 20
// irregular vertices, 0.44 %).
constexpr int kFoldedIrregular = 2, kFoldedExtra = 10;
// A kept map whose regions keep the input's faces (a tail or a horn thinner than a quad: the map
// cannot cover it) is made again with quads kCoverShrink x smaller there, the count kept.
constexpr double kCoverShrink = 0.5;
// Its result (after the size-field retry) is kept unless the map keeping the input's faces is
// nearer by the retry's rule and within the Hausdorff target, or the result farther than
// kCoverSlack x that map's distance.
constexpr double kCoverSlack = 1.25;
// A kept map with fewer interior irregular vertices than the field's singularities less
// max(kMergedSlack, kMergedShare x them) merges cones in its singular regions. When principal
// matching made the field keep or add them (restored clusters, an adopted, freed or read set), the
// field is made again with the design's own set (AutoFieldOptions::match_principal off) and
// parameterized again; its map is kept when its irregular vertices match its singularities better
// (`resolves_cones`).
constexpr int kMergedSlack = 4;
constexpr double kMergedShare = 0.1;
// ... and turns at most kMergedFlipSlack more quads over (before untangling).
constexpr int kMergedFlipSlack = 4;
// Why an attempt was made (param.attempts[].reason; the finer ones are warned about).
constexpr const char* kWhyRequested = "the requested spacing";
constexpr const char* kWhyFallback = "the integer-grid map failed: PGP at the same spacing";
constexpr const char* kWhyNudge = "no valid map yet: a spacing 3 % off";
constexpr const char* kWhyFiner = "no valid map yet: a finer spacing";
constexpr const char* kWhyCalibration = "face count more than 8 % off: the spacing corrected";
constexpr const char* kWhyKeepInput = "no map valid: the regions it cannot cover keep the input's faces";
constexpr const char* kWhyCover = "smaller quads where it kept the input's faces";

const char* const kDescription = R"(quadremesh: remesh a triangle mesh into a quad mesh, unattended.

Pipeline: automatic cross field (aligned to sharp features, borders and principal curvature, its
singularities chosen and cleaned automatically) -> parameterization with grid spacing h: the
integer-grid map (--param igm, default: seamless, singularities on grid points, so the irregular
vertices are the field's singularities) or periodic global parameterization (--param pgp; also the
automatic fallback when the integer-grid map's quads fail validation; when both fail, the
integer-grid map at h/sqrt(2) and h/2, with a warning, unless the map at h keeping the input's
faces where it cannot cover is nearer the count) -> extraction of the integer
iso-lines as polygons -> projection onto the input, tangential smoothing, and vertices snapped
onto input corners and tips the quads miss by more than h/2 -> OpenSubdiv
(Catmull-Clark) topology check -> OUTPUT.

Size: --faces N asks for about N quads (default 2000; a map whose count misses N by more than 8 %
is redone once at the corrected spacing), --edge-length h for quads of side h in model units.
Quads that miss the input by more than 1 % of the bounding-box diagonal (Hausdorff) are redone,
at most six times, with an error size field: smaller quads where the placed quads were measured
farther than 0.8 % from the input, larger ones where they were within 0.4 %, the spacing corrected
for the count (a step whose map misses the count by more than 15 % is made again at the spacing its
count asks for; after a map that is not nearer, one step on the errors of both maps; after one that gives no
valid map, one step shrinking by at most 0.7; then the curvature size field at 0.05 once, then
error steps on it); the nearest valid result within 15 % of --faces is kept,
a map that reaches 1 % only if it turns no more quads over than the kept one (the report's param.attempts say what was
tried and why). PGP's quads (kept when no integer-grid map validates) farther than 1 % give way to
the integer-grid map at h keeping the input's faces where it cannot cover, when that is nearer
(then retried the same way). A kept map that keeps the input's faces is first made again with
quads half as large about them, the count kept (a tail or a horn thinner than a quad then gets
quads): both maps are retried the same way, and the cover map's result is kept unless it is
farther while the other's is within 1 %, or farther than 1.25 x it. When the kept quads are still farther than 1 % (or reach it through a
size field with more than 2 x the singularities + 10 irregular vertices) and the field is poorly integrable
(the integer-grid map's relaxed energy above 0.1), or the field admits no seamless grid at all (PGP
was kept), the automatic field is made again with two fewer wider cancellation stages (more
singularities) and parameterized again; its result is kept by the same rule (param.field_retry; not
with --constraints). When the kept map has fewer interior irregular vertices than the field's
singularities less max(4, 10 %) and the clean-up kept or added singularities for principal
matching's sake (pairs closer than a quad, which the map merges), the field is made again with the
design's own set (nsymfield's principal-matching re-check off: the report lists where it
disagrees) and parameterized again; its result is kept when its irregular vertices match its
singularities better, no farther past 1 % and at most 4 more quads turned over (param.merged_retry;
not with --constraints or --adaptive-size). An explicit --adaptive-size T replaces that: the curvature size field at T
(smaller quads where an edge of side h would miss the surface by more than T h), no retry;
--adaptive-size 0 means uniform quads, no retry.
PGP needs h >= ~2 mesh edge lengths; a finer request is run but warned about (expect dislocations,
triangles and pentagons): refine the input first.

Formats:
  INPUT          OBJ, OFF, PLY or STL triangle (or polygon, fan-triangulated) mesh; must be manifold.
  OUTPUT         .obj, .off or .ply polygon mesh (mostly quads), by extension. Never the input file.
  --constraints  JSON. With "auto": true, edits of the automatic singularities
                   {"auto": true, "add": [{"vertex": 17, "index": "1/4"}], "remove": [{"vertex": 5}],
                    "move": [{"from": {"vertex": 5}, "to": {"position": [x, y, z]}}], "directions": [...]}
                 otherwise a full nsymfield constraints file (singularities, directions) that replaces
                 the automatic choice. N must be 4.
  --preview      OBJ/OFF/PLY of the Catmull-Clark refinement (--levels times, default 2) of OUTPUT.
  --param-obj    the input with the (u, v) of the parameterization per face corner (grid texture).
  --glyphs       OBJ of the cross field as line glyphs and singularity crosses.
  --report       JSON: stage times, faces by size, irregular vertices by valence, singularities,
                 topology (chi, genus, borders, components) of input and output, distances,
                 OpenSubdiv check and limit distance, parameterization and extraction figures, requested vs.
                 obtained face count.

Progress goes to stderr ("[quadremesh] field 0.41 s"; --quiet silences it; warnings stay), a
one-line summary to stdout. Errors: one line "quadremesh: ..." on stderr, exit 1 (2 for usage
errors), and no output is left behind. A mesh OpenSubdiv rejects (non-manifold polygons) is still
written, with a warning and "subdivision": {"valid": false} in the report, and exit 0 (the preview
is then not written); only an unusable result (no faces at all) is an error.
)";

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

std::string fixed(double value, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << value;
  return s.str();
}

// Outputs are checked before the (long) pipeline, so a typo in a path fails at once: the directory
// must exist, no output may be the input (compared as files: ./, symlinks and hard links too), and
// no two outputs may be the same file.
void check_outputs(const std::string& input, const std::vector<std::pair<std::string, std::string>>& outputs) {
  namespace fs = std::filesystem;
  std::vector<fs::path> seen;
  for (const auto& [option, path] : outputs) {
    if (path.empty()) continue;
    std::error_code ec;
    const fs::path parent = fs::path(path).parent_path();
    if (!parent.empty() && !fs::is_directory(parent, ec))
      throw qr::InputError("cannot write " + path + ": directory does not exist");
    if (fs::is_directory(path, ec)) throw qr::InputError("cannot write " + path + ": it is a directory");
    const bool is_input = fs::exists(path, ec) ? fs::equivalent(input, path, ec)
                                               : fs::weakly_canonical(input, ec) == fs::weakly_canonical(path, ec);
    if (is_input) throw qr::InputError(path + ": " + option + " is the input file; refusing to overwrite it");
    const fs::path canonical = fs::weakly_canonical(path, ec);
    for (const fs::path& other : seen)
      if (other == canonical) throw qr::InputError(path + ": given for two outputs (" + option + " and another)");
    seen.push_back(canonical);
  }
}

double surface_area(const qr::TriMesh& mesh) {
  double area = 0;
  for (const auto f : mesh.faces()) area += mesh.calc_face_area(f);
  return area;
}

double bbox_diagonal(const qr::TriMesh& mesh) {
  qr::Vec3 lo(1e300, 1e300, 1e300), hi(-1e300, -1e300, -1e300);
  for (const auto v : mesh.vertices()) {
    lo.minimize(mesh.point(v));
    hi.maximize(mesh.point(v));
  }
  return (hi - lo).norm();
}

// Mean distance of `points` to the surface of `tree`, in % of `diagonal`. The queries run in chunks
// on the cores, the sum in point order (the report's figure as from one pass).
double mean_distance_percent(const std::vector<qr::Vec3>& points, const qr::SurfaceTree& tree, double diagonal) {
  if (points.empty() || diagonal <= 0) return 0;
  double sum = 0;
  for (const double d : tree.distances(points)) sum += d;
  return 100 * sum / double(points.size()) / diagonal;
}

// Per quad vertex: whether it lies on a sharp feature edge of the input (within `tolerance`),
// looking at the feature edges around the closest input triangle's corners.
std::vector<bool> on_features(const qr::QuadMesh& quads, const qr::TriMesh& mesh, const qr::SurfaceTree& tree,
                              const std::vector<char>& is_feature, double tolerance) {
  std::vector<bool> result(quads.points.size(), false);
  for (size_t i = 0; i < quads.points.size(); ++i) {
    const qr::Vec3& p = quads.points[i];
    int triangle = -1;
    tree.closest_point(p, &triangle);
    if (triangle < 0) continue;
    for (const auto corner : mesh.fv_range(mesh.face_handle(triangle)))
      for (const auto e : mesh.ve_range(corner)) {
        if (!is_feature[e.idx()]) continue;
        const qr::Vec3 a = mesh.point(e.v0()), b = mesh.point(e.v1());
        const double t = std::clamp((p - a).dot(b - a) / std::max((b - a).sqrnorm(), 1e-300), 0.0, 1.0);
        if ((a + (b - a) * t - p).norm() <= tolerance) result[i] = true;
      }
  }
  return result;
}

// Tangential smoothing that keeps the vertices on sharp features where extraction put them (on
// the crease): smooth_on_surface moves every interior vertex towards its neighbours' centroid,
// which would cut the crease; here the feature vertices go back after each round.
void smooth_keeping_features(qr::QuadMesh& quads, const qr::SurfaceTree& tree, const std::vector<bool>& fixed,
                             int rounds) {
  const std::vector<qr::Vec3> held = quads.points;
  for (int round = 0; round < rounds; ++round) {
    qr::smooth_on_surface(quads, tree, 1);
    for (size_t i = 0; i < fixed.size(); ++i)
      if (fixed[i]) quads.points[i] = held[i];
  }
}

// The quads' vertices and face centres (the samples of the mean quads -> input distance).
std::vector<qr::Vec3> quad_samples(const qr::QuadMesh& quads) {
  std::vector<qr::Vec3> samples = quads.points;
  for (const auto& face : quads.faces) samples.push_back(qr::polygon_centroid(quads, face));
  return samples;
}

// The input's vertices and face centroids with the face of `mesh` nearest each (by `mesh_tree`):
// the input samples of face_errors, the same for every map, so queried once a run (skull at 5000
// quads asked for them five times, 150k queries each). The queries run in chunks on the cores.
struct InputSamples {
  std::vector<qr::Vec3> points;  // the vertices, then the face centroids, in index order
  std::vector<int> face;         // nearest face of `mesh`, per point
  std::vector<int> order;        // qr::spatial_order of the points
};
InputSamples input_samples(const qr::TriMesh& input, const qr::SurfaceTree& mesh_tree) {
  InputSamples s;
  s.points = qr::surface_samples(input);
  s.order = qr::spatial_order(s.points);
  s.face.assign(s.points.size(), -1);
  qr::for_each_chunk(s.points.size(), [&](int, std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) mesh_tree.closest_point(s.points[i], &s.face[i]);
  }, qr::kTreeQueriesSerialBelow);
  return s;
}

// Per face of `mesh` (the mesh the map runs on): the largest distance between the placed `quads`
// and `input` of the samples nearest that face (by `mesh_tree`), both ways: the input's vertices
// and face centroids to the quads, and the quads' vertices, edge midpoints and face centres (the
// metrics' samples) to the input. A stretched quad (an edge longer than kStretchedEdge h) must
// shrink as a whole, not only at the sample that misses: its error, the largest of its own samples
// and of the input points it is the closest quad of, goes to every one of its samples (quads 2.5-4.5
// h long, next to cones or across skull's arches, miss the input at their middle; oblong_misoriented
// at 5000 quads: 1.75 -> 0.95 %). Quads of about h keep each sample's own error (where the error
// field already worked, cheburashka and armadillo, spreading it over their quads' footprint led
// to worse maps). `samples` are input_samples(input, mesh_tree), `input_tree` the input's tree. Drives
// the error size field (param/size_field.h), which treats every error up to half its target alike:
// a sample within `floor` (that half) counts as 0, which spares most of the tree queries
// (SurfaceTree::farther_than settles them).
std::vector<double> face_errors(const qr::QuadMesh& quads, double h, const qr::SurfaceTree& input_tree,
                                const qr::TriMesh& mesh, const qr::SurfaceTree& mesh_tree,
                                const InputSamples& samples, double floor) {
  // The closest-point queries run in chunks on the cores; the errors are then spread in order.
  // Every spread is a maximum, so the result is the same as in one pass.
  struct Sample {
    int face = -1;        // nearest face of `mesh`
    double distance = 0;  // to the input
  };
  // Per point, farther than `floor` from the input: its distance, and its nearest face of `mesh`
  // (the input's closest face itself when the two trees are one: the map runs on the input,
  // measured against it). The others keep distance 0 and no face (-1) until find_face.
  const bool one_tree = &mesh_tree == &input_tree;
  auto query = [&](const std::vector<qr::Vec3>& points) {
    std::vector<Sample> samples(points.size());
    const std::vector<qr::SurfaceTree::Far> far = input_tree.farther_than(points, qr::spatial_order(points), floor);
    qr::for_each_chunk(far.size(), [&](int, std::size_t begin, std::size_t end) {
      for (std::size_t k = begin; k < end; ++k) {
        Sample& q = samples[far[k].point];
        q.distance = far[k].distance;
        if (one_tree) q.face = far[k].polygon;
        else mesh_tree.closest_point(points[far[k].point], &q.face);
      }
    }, qr::kTreeQueriesSerialBelow);
    return samples;
  };
  auto find_face = [&](Sample& q, const qr::Vec3& point) {
    if (q.face < 0) mesh_tree.closest_point(point, &q.face);
  };
  std::vector<double> error(mesh.n_faces(), 0.0);
  const auto attribute = [&](int face, double distance) {
    if (face >= 0) error[face] = std::max(error[face], distance);
  };
  std::vector<bool> stretched(quads.faces.size(), false);
  for (std::size_t f = 0; f < quads.faces.size(); ++f) {
    const auto& face = quads.faces[f];
    for (std::size_t i = 0; i < face.size(); ++i)
      stretched[f] = stretched[f] ||
                     (quads.points[face[i]] - quads.points[face[(i + 1) % face.size()]]).norm() > kStretchedEdge * h;
  }
  // The input's vertices and face centroids missed by the quads (by more than `floor`).
  std::vector<double> quad_error(quads.faces.size(), 0.0);
  for (const qr::SurfaceTree::Far& far : qr::SurfaceTree(quads).farther_than(samples.points, samples.order, floor)) {
    attribute(samples.face[far.point], far.distance);
    if (far.polygon >= 0) quad_error[far.polygon] = std::max(quad_error[far.polygon], far.distance);
  }
  // The quads' vertices, then per quad its centroid and edge midpoints, against the input.
  std::vector<Sample> corner = query(quads.points);
  for (const Sample& q : corner) attribute(q.face, q.distance);
  std::vector<std::size_t> first(quads.faces.size() + 1, 0);
  for (std::size_t f = 0; f < quads.faces.size(); ++f) first[f + 1] = first[f] + 1 + quads.faces[f].size();
  std::vector<qr::Vec3> inner_points(first.back());
  for (std::size_t f = 0; f < quads.faces.size(); ++f) {
    const auto& face = quads.faces[f];
    inner_points[first[f]] = qr::polygon_centroid(quads, face);
    for (std::size_t i = 0; i < face.size(); ++i)
      inner_points[first[f] + 1 + i] = (quads.points[face[i]] + quads.points[face[(i + 1) % face.size()]]) / 2;
  }
  std::vector<Sample> inner = query(inner_points);
  for (std::size_t f = 0; f < quads.faces.size(); ++f) {
    if (!stretched[f]) {
      for (std::size_t k = first[f]; k < first[f + 1]; ++k) attribute(inner[k].face, inner[k].distance);
      continue;
    }
    double e = quad_error[f];
    for (std::size_t k = first[f]; k < first[f + 1]; ++k) e = std::max(e, inner[k].distance);
    for (const int v : quads.faces[f]) e = std::max(e, corner[v].distance);
    if (e <= floor) continue;  // all alike
    for (std::size_t k = first[f]; k < first[f + 1]; ++k) find_face(inner[k], inner_points[k]), attribute(inner[k].face, e);
    for (const int v : quads.faces[f]) find_face(corner[v], quads.points[v]), attribute(corner[v].face, e);
  }
  return error;
}

nlohmann::json input_topology(const qr::Topology& topology) {
  int euler = 0, genus = 0, borders = 0;
  for (const qr::Component& c : topology.components) {
    euler += c.euler;
    genus += c.genus;
    borders += c.borders;
  }
  return {{"euler", euler}, {"genus", genus}, {"borders", borders},
          {"components", topology.components.size()}};
}

nlohmann::json output_topology(const qr::QuadMetrics& m) {
  return {{"euler", m.euler}, {"genus", m.genus}, {"borders", m.borders}, {"components", m.components}};
}

// Valence -> count of the vertices that are irregular (interior != 4, border not 2 or 3).
nlohmann::json irregular_by_valence(const std::map<int, int>& valences, bool border) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [valence, n] : valences)
    if (border ? (valence != 2 && valence != 3) : valence != 4) j[std::to_string(valence)] = n;
  return j;
}

nlohmann::json times_json(const std::vector<qr::StageTime>& times) {
  nlohmann::json j = nlohmann::json::array();
  for (const auto& t : times) j.push_back({{"stage", t.stage}, {"seconds", t.seconds}});
  return j;
}

nlohmann::json pgp_json(const qr::PgpStats& s) {
  return {{"faces", s.faces},
          {"singular_faces", s.singular_faces},
          {"field_singular_faces", s.field_singular_faces},
          {"phase_singular_faces", s.phase_singular_faces},
          {"flipped_faces", s.flipped_faces},
          {"seam_faces", s.seam_faces},
          {"held_vertices", s.held_vertices},
          {"matching_residual", s.matching_residual},
          {"energy", s.energy},
          {"curl_before", s.curl_before},
          {"curl_after", s.curl_after},
          {"times", times_json(s.times)}};
}

nlohmann::json igm_json(const qr::IgmStats& s) {
  return {{"faces", s.faces},
          {"singular_faces", s.singular_faces},
          {"field_singular_faces", s.field_singular_faces},
          {"flipped_faces", s.flipped_faces},
          {"relaxed_flipped_faces", s.relaxed_flipped_faces},
          {"relaxed_flipped_unstiffened", s.relaxed_flipped_unstiffened},
          {"stiffening_rounds", s.stiffening_rounds},
          {"stiffening_kept_round", s.stiffening_kept_round},
          {"cut_edges", s.cut_edges},
          {"singular_vertices", s.singular_vertices},
          {"held_coordinates", s.held_coordinates},
          {"released_edges", s.released_edges},
          {"integer_variables", s.integer_variables},
          {"lattice_variables", s.lattice_variables},
          {"continuous_variables", s.continuous_variables},
          {"max_rounding_change", s.max_rounding_change},
          {"energy_relaxed", s.energy_relaxed},
          {"energy", s.energy},
          {"area_ratio", s.area_ratio},
          {"matching_residual", s.matching_residual},
          {"times", times_json(s.times)}};
}

// An attempt's failure when its quads fail validation ("" when they pass), with the checks that failed.
std::string validation_failure(const qr::ExtractStats& s) {
  return s.valid ? "" : "its quad mesh fails validation: " + s.failure;
}

nlohmann::json extract_json(const qr::ExtractStats& s) {
  return {{"singular_faces", s.singular_faces},
          {"added_singular_faces", s.added_singular_faces},
          {"grid_vertices", s.grid_vertices},
          {"border_vertices", s.border_vertices},
          {"singular_regions", s.singular_regions},
          {"singular_vertices", s.singular_vertices},
          {"through_edges", s.through_edges},
          {"unmatched_traces", s.unmatched_traces},
          {"lost_borders", s.lost_borders},
          {"small_holes", s.small_holes},
          {"open_regions", s.open_regions},
          {"split_faces", s.split_faces},
          {"hole_corner_splits", s.hole_corner_splits},
          {"merged_short_edges", s.merged_short_edges},
          {"grid_point_chain_vertices", s.grid_point_chain_vertices},
          {"straight_border_corners", s.straight_border_corners},
          {"perturbation_rounds", s.perturbation_rounds},
          {"grown_faces", s.grown_faces},
          {"crossing_joins", s.crossing_joins},
          {"singularity_regions", s.singularity_regions},
          {"multi_singularity_regions", s.multi_singularity_regions},
          {"dislocation_regions", s.dislocation_regions},
          {"refined_cones", s.refined_cones},
          {"wrapped_cones", s.wrapped_cones},
          {"singularity_irregular", s.singularity_irregular},
          {"dislocation_irregular", s.dislocation_irregular},
          {"polygon_regions", s.polygon_regions},
          {"input_regions", s.input_regions},
          {"kept_input_faces", s.kept_input_faces},
          {"requadrangulated_patches", s.requadrangulated_patches},
          {"paired_odd_faces", s.paired_odd_faces},
          {"split_polygons", s.split_polygons},
          {"input_euler", s.input_euler},
          {"output_euler", s.output_euler},
          {"nonmanifold_vertices", s.nonmanifold_vertices},
          {"nonmanifold_edges", s.nonmanifold_edges},
          {"valid", s.valid},
          {"failure", s.failure}};
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw qr::InputError(path + ": cannot open the constraints file");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// Files written so far by this run, removed again if a later write fails (no partial output).
struct WrittenFiles {
  std::vector<std::string> paths;
  bool done = false;
  ~WrittenFiles() {
    if (done) return;
    std::error_code ec;
    for (const auto& p : paths) std::filesystem::remove(p, ec);
  }
};

// One parameterization at spacing `spacing` and its quads. Its time goes to the "param" stage
// except for the extraction of the map that is finally kept (the "extract" stage).
struct MapAttempt {
  double h = 0;
  std::optional<qr::IgmStats> igm;
  std::optional<qr::PgpStats> pgp;
  std::string failure;  // why the integer-grid map gave no usable quads ("" if it did)
  bool integrable = true;
  std::string reason;        // why it was made (kWhy..., or the error size field's step)
  bool calibration = false;  // the spacing corrected for the face count of a valid map
  bool keeps_input = false;  // extracted with the regions it cannot cover kept as the input's faces
  std::string size_field;    // "uniform", "curvature" (--adaptive-size T) or "error"
  std::vector<double> scale; // its face_scale (empty = uniform)
  double hausdorff = -1;     // % of the diagonal after placement, when measured for the retry
  std::optional<qr::QuadMetrics> metrics;  // of the placed quads, when measured for the retry
  int feature_vertices = 0, snapped_vertices = 0;  // of the placement
  double place_seconds = 0;
  qr::Parameterization param;
  qr::ExtractStats extraction;
  qr::QuadMesh quads;
  double extract_seconds = 0;
};

// The faces the user gets of `quads`: the kept output's hexagons are cut and, unless
// --keep-polygons, every face made a quad (below), which adds faces where the polygons are.
std::size_t delivered_faces(const qr::QuadMesh& quads, bool keep_polygons) {
  qr::QuadMesh cut = quads;
  qr::cut_hexagons(cut);
  if (!keep_polygons) qr::make_all_quads(cut);
  return cut.faces.size();
}

// Whether `candidate`, a map placed and measured like `kept`, replaces it as the map kept
// (`counted`: its face count is within kSizedCountTolerance of --faces, or no count was asked).
// Nearer; but between two maps within the target the one with fewer quads turned over, then
// fewer irregular vertices, then the nearer: those are defects, a distance below 1 % only a better
// figure. Above the target the nearer map leads (rocker_arm's error steps 1.63 % with no flipped
// quad, 1.52 % with 1, then 1.05 %; armadillo's both-errors step 0.82 % with 1 after 1.15 % with
// none). Used by the size-field retry between its steps and by the field retry between fields.
bool replaces(const MapAttempt& candidate, const MapAttempt& kept, bool counted) {
  if (!candidate.extraction.valid || candidate.hausdorff < 0) return false;
  const bool nearer = counted && candidate.hausdorff < kept.hausdorff;
  const bool both_within = candidate.hausdorff <= kHausdorffTarget && kept.hausdorff <= kHausdorffTarget && kept.metrics;
  if (!both_within) return nearer;
  const auto defects = [](const qr::QuadMetrics& m) {
    return std::pair{m.flipped_faces, m.irregular_interior + m.irregular_border};
  };
  return counted && (defects(*candidate.metrics) < defects(*kept.metrics) ||
                     (defects(*candidate.metrics) == defects(*kept.metrics) && nearer));
}

// Whether `candidate`, the map of the design's own set (the merged-cones retry), is kept instead of
// `kept`, both placed and measured, `cones` the singularities of each one's field: valid, within
// the count, not farther past the Hausdorff target, at most kMergedFlipSlack more quads turned over
// (before untangling, which mends most: the held-out mannequin-devil's 2 against 1), and its
// interior irregular vertices nearer its singularities in number.
bool resolves_cones(const MapAttempt& candidate, int candidate_cones, const MapAttempt& kept, int kept_cones, bool counted) {
  if (!counted || !candidate.extraction.valid || candidate.hausdorff < 0 || !candidate.metrics || !kept.metrics) return false;
  const auto miss = [](const MapAttempt& a, int cones) { return std::abs(a.metrics->irregular_interior - cones); };
  return candidate.hausdorff <= std::max(kHausdorffTarget, kept.hausdorff) &&
         candidate.metrics->flipped_faces <= kept.metrics->flipped_faces + kMergedFlipSlack &&
         miss(candidate, candidate_cones) < miss(kept, kept_cones);
}

// Whether `cover`, the map made with smaller quads where `keeping` kept the input's faces (then
// retried), is kept instead of it, both placed and measured: by the retry's rule, or, when both
// miss the target, if it is within the count and at most kCoverSlack x as far. The input's faces
// a map keeps are places it failed, and cut into quads they give irregular vertices by the dozen
// (held-out triceratops at 2000 quads: 283 irregular vertices for 55 singularities at 1.26 %, the
// cover map 48 at 1.31 %): a distance a few hundredths smaller does not make up for them. The
// target itself does (b9_multicomponent at 20000 quads: 0.97 % with 3204 irregular vertices for
// 883 singularities, the cover map's retry 1.07 % with 1092: the first stays).
bool covers(const MapAttempt& cover, const MapAttempt& keeping, bool counted) {
  if (replaces(cover, keeping, counted)) return true;
  return counted && cover.extraction.valid && keeping.hausdorff > kHausdorffTarget && cover.hausdorff >= 0 &&
         cover.hausdorff <= kCoverSlack * keeping.hausdorff;
}

}  // namespace

int main(int argc, char** argv) {
  qr::quiet_library_threads(argv);
  // Large inputs allocate and free many blocks of tens of MiB (meshes, factors, trees); by default
  // glibc maps each above 32 MiB afresh and trims the heap after each free, page faults that cost
  // 1.5 of 16 CPU s at 1M faces. Kept mapped instead: the peak at 1M faces is the same (565 against
  // 576 MiB), at 269k faces it is 8 % higher (381 against 351 MiB).
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  // One arena for all threads: the coarsening runs half of its collapses on a second thread, and the
  // blocks that thread frees would otherwise stay mapped in an arena of its own, where the main
  // thread never reuses them (igea at 10k quads: peak 303 MiB, 297 with one arena; 291 before the
  // second thread).
  mallopt(M_ARENA_MAX, 1);
  mallopt(M_TOP_PAD, 256 << 20);
  qr::fix_blas_threads();
  CLI::App app(kDescription, "quadremesh");
  std::string input_path, output_path, constraints_path, preview_path, report_path, param_obj_path, glyphs_path;
  int target_faces = kDefaultQuads, levels = 2;
  double edge_length = 0, adaptive_size = 0;
  bool no_smoothing = false, quiet = false, no_conditioning = false, strict = false, no_coarsening = false;
  bool keep_polygons = false;
  std::string param_method = "igm";
  qr::AutoFieldOptions auto_options;

  app.add_option("INPUT", input_path, "input triangle mesh (OBJ, OFF, PLY, STL)")->required();
  app.add_option("OUTPUT", output_path, "output polygon mesh (.obj, .off, .ply)")->required();
  auto* faces_option = app.add_option("--faces", target_faces,
                                      "target number of quads (default " + std::to_string(kDefaultQuads) + ")")
                           ->check(CLI::Range(1, static_cast<int>(kMaxQuads)));
  auto* length_option = app.add_option("--edge-length", edge_length, "target quad edge length h in model units")
                            ->check(CLI::PositiveNumber);
  faces_option->excludes(length_option);
  app.add_option("--constraints", constraints_path,
                 "JSON: edits of the automatic singularities (\"auto\": true) or a full constraints file");
  app.add_option("--feature-angle", auto_options.features.feature_angle_deg,
                 "edges with a dihedral angle above this (degrees; default 35) are sharp features the quads follow")
      ->check(CLI::Range(0.0, 180.0));
  app.add_flag("--fill-holes", auto_options.fill_holes,
               "treat each border loop as a filled hole when designing the field (a hole then takes an index like a singularity)");
  // The automatic field's options, as nsymfield --auto has them (its clean-up scale is h here).
  // The curvature is not spread by default: the integer-grid map needs the cones where the surface
  // concentrates its curvature (at 5000 quads spreading over h took m3x10_screw from 0.86 to
  // 7.62 %, couplingdown 1.16 to 1.58 %, boot 0.89 to 1.18 %; docs/auto-field.md, session 20).
  auto_options.curvature_spread = 0;
  bool free_loops = false;
  qr::add_auto_field_options(app, auto_options, free_loops, "", "h");
  app.add_option("--preview", preview_path, "write the Catmull-Clark refinement of the output (OBJ/OFF/PLY)");
  app.add_option("--levels", levels, "refinement levels of --preview and of the limit-distance check (1..4; default 2)")
      ->check(CLI::Range(1, 4));
  app.add_option("--report", report_path, "write a JSON report");
  app.add_option("--param", param_method,
                 "parameterization: igm (integer-grid map, default) or pgp (periodic global parameterization)")
      ->check(CLI::IsMember({"igm", "pgp"}));
  auto* adaptive_option = app.add_option(
      "--adaptive-size", adaptive_size,
      "curvature size field: smaller quads where an edge of side h would miss the surface by more than this x h, "
      "no retry (0 = uniform, no retry; default: uniform, redone with the measured error's size field when the "
      "quads miss the input by more than 1 % of the diagonal)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--param-obj", param_obj_path, "write the input with the parameterization's (u, v) per corner (OBJ)");
  app.add_option("--glyphs", glyphs_path, "write the cross field as OBJ line glyphs");
  app.add_flag("--no-conditioning", no_conditioning,
               "read the input as it is (the strict loader), without the conditioning stage");
  double min_component = qr::ConditioningOptions().min_component_quads;
  app.add_option("--min-component", min_component,
                 "drop components with room for fewer than Q quads (area < Q h^2; default 6, 0 keeps all; "
                 "the largest component is always kept)")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--no-coarsening", no_coarsening,
               "run the field and parameterization on the input itself, even when it is much finer than the quads");
  app.add_flag("--strict", strict, "refuse an input that conditioning would repair, instead of repairing it");
  app.add_flag("--no-smoothing", no_smoothing, "only project the extracted vertices: no tangential smoothing, no snapping onto missed input corners");
  app.add_flag("--keep-polygons", keep_polygons,
               "keep the output's few non-quads (odd faces at dislocations, polygons of failed regions) instead of "
               "pairing them by dual paths and cutting them into quads (which adds irregular vertices)");
  app.add_flag("--quiet", quiet, "no progress on stderr (warnings are still printed)");

  if (const auto stop = qr::parse_command_line(app, argc, argv, "quadremesh")) return *stop;

  const auto start = Clock::now();
  std::vector<qr::StageTime> stage_times;
  auto stage_start = Clock::now();
  // Ends a stage: records its time and prints "[quadremesh] stage 0.41 s (detail)".
  auto finish_stage = [&](const std::string& stage, const std::string& detail = "") {
    const double seconds = seconds_since(stage_start);
    stage_times.push_back({stage, seconds});
    if (!quiet)
      std::cerr << "[quadremesh] " << stage << ' ' << fixed(seconds, 2) << " s"
                << (detail.empty() ? "" : " (" + detail + ")") << '\n';
    stage_start = Clock::now();
  };
  auto warn = [](const std::string& message) { std::cerr << "quadremesh: warning: " << message << '\n'; };

  WrittenFiles written;
  try {
    qr::check_output_path(input_path, output_path);  // the input itself, and the output format
    if (!preview_path.empty()) qr::check_output_path(input_path, preview_path);
    check_outputs(input_path, {{"OUTPUT", output_path},
                               {"--preview", preview_path},
                               {"--report", report_path},
                               {"--param-obj", param_obj_path},
                               {"--glyphs", glyphs_path}});

    // Conditioning (field/conditioning.h): repairs, drops tiny components, remeshes components
    // much coarser than h; --strict and --no-conditioning read the file as the loader does.
    // `conditioned` holds the mesh every stage reads (`input`) and, when conditioning moved the
    // surface off the file's facets, those facets (`reference`): built in place, never copied
    // (OpenMesh meshes have no move constructor).
    std::optional<qr::ConditioningReport> conditioning;
    const qr::ConditionedMesh conditioned = [&] {
      if (no_conditioning) return qr::ConditionedMesh{qr::load_mesh(input_path), {}, {}};
      qr::ConditioningOptions options;
      options.strict = strict;
      options.quad_edge_length = length_option->count() ? edge_length : 0;
      options.target_quads = length_option->count() ? 0 : target_faces;
      options.feature_angle_deg = auto_options.features.feature_angle_deg;
      options.min_component_quads = min_component;
      return qr::load_and_condition(input_path, options);
    }();
    if (!no_conditioning) conditioning = conditioned.report;
    const qr::TriMesh& input = conditioned.mesh;
    const qr::TriMesh& reference = conditioned.reference;  // the file's facets, when conditioning moved the surface off them
    if (conditioning && !quiet)
      for (const auto& change : conditioning->changes)
        std::cerr << "[quadremesh] conditioning: " << change.key << " " << change.count << " (" << change.detail << ")\n";
    // Vertex and face numbers of a constraints file name elements of the input file; after
    // conditioning renumbered the mesh they would silently name others, so refuse them.
    // Coarsening renumbers too: with such a file it is skipped.
    const bool numbered_constraints = [&] {
      if (constraints_path.empty()) return false;
      std::ifstream in(constraints_path);
      const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      for (const char* key : {"\"vertex\"", "\"face\"", "\"remainder_vertex", "\"from\": {\"vertex", "\"to\": {\"vertex"})
        if (text.find(key) != std::string::npos) return true;
      return false;
    }();
    if (conditioning && conditioning->renumbered && numbered_constraints)
      throw qr::InputError(constraints_path + ": names vertices or faces by number, but conditioning changed the mesh " +
                           "(use positions, or --no-conditioning to keep the input's numbering)");
    const qr::Topology topology = qr::compute_topology(input);
    finish_stage("load", std::to_string(input.n_vertices()) + " vertices, " + std::to_string(input.n_faces()) + " faces");

    // Size: h, and the number of quads it should give.
    const double area = surface_area(input), diagonal = bbox_diagonal(input);
    const double error_target = kErrorAim * kHausdorffTarget / 100 * diagonal;  // the error size field's aim, model units
    const double h = length_option->count() ? edge_length : qr::edge_length_for_quads(input, target_faces);
    const double expected_faces = area / (h * h);
    if (expected_faces > kMaxQuads)
      throw qr::InputError("--edge-length " + fixed(h, 6) + " gives about " + fixed(expected_faces, 0) +
                           " quads on " + input_path + "; refusing more than " + fixed(kMaxQuads, 0));

    // Coarsening (field/coarsen.h): an input much finer than the quads is collapsed to about 12
    // triangles per quad for the field, the parameterization and the extraction; the quads are
    // projected onto, and measured against, `input` itself. `mesh` is what those stages run on.
    std::optional<qr::CoarseningResult> coarsening;
    double coarsening_seconds = 0;
    if (!no_coarsening && numbered_constraints && !quiet)
      std::cerr << "[quadremesh] coarsening skipped: " << constraints_path << " names vertices or faces by number\n";
    if (!no_coarsening && !numbered_constraints) {
      qr::CoarseningOptions options;
      options.quad_edge_length = h;
      options.features = auto_options.features;
      options.features.min_line_length = 3 * h;  // auto_field's feature-line lengths at this h
      options.features.weak_line_length = 8 * h;
      coarsening = qr::coarsen(input, options);
      if (coarsening->coarsened) {  // a stage of its own only when it ran (the check costs nothing)
        finish_stage("coarsen", std::to_string(coarsening->faces_before) + " -> " +
                                    std::to_string(coarsening->faces_after) + " faces, " +
                                    std::to_string(coarsening->kept_edges) + " border and feature edges kept");
        coarsening_seconds = stage_times.back().seconds;
      } else if (!quiet) {
        std::cerr << "[quadremesh] coarsening skipped: " << coarsening->skipped << '\n';
      }
    }
    const qr::TriMesh& mesh = coarsening && coarsening->coarsened ? coarsening->mesh : input;
    const double mean_edge = qr::mean_edge_length(mesh);
    // Field: the automatic choice, edited by an "auto" constraints file; a plain constraints file
    // replaces the automatic choice (nsymfield's format). Quads need N = 4.
    constexpr int N = 4;
    const bool is_automatic = constraints_path.empty() || qr::is_auto_constraints(read_text(constraints_path));
    auto_options.N = N;
    auto_options.seamless_loops = !free_loops;
    auto_options.target_edge_length = h;  // clean-up scale and feature-line length follow the quads
    // One field of `mesh`: the automatic one with at most `cancel_stages` wider cancellation stages
    // (AutoFieldOptions; the field retry below asks for fewer), or the constraints file's.
    struct FieldChoice {
      int cancel_stages = 0;
      qr::AutoFieldResult automatic;  // its design moved to `design`
      qr::DesignConstraints constraints;
      qr::DesignResult design;
      std::vector<qr::Singularity> found;
      qr::Features features;  // sharp features, held on integer iso-lines where the field follows them
    };
    auto make_field = [&](int cancel_stages, bool match_principal = true) {
      FieldChoice c;
      c.cancel_stages = cancel_stages;
      c.design = [&] {
        try {
          int file_N = N;
          if (!is_automatic) {
            c.constraints = qr::read_constraints(constraints_path, mesh, N, false);
            file_N = c.constraints.N;
          }
          qr::AutoEdits edits;
          if (is_automatic && !constraints_path.empty()) edits = qr::read_auto_edits(constraints_path, mesh, &file_N, false);
          if (file_N != N)
            throw qr::InputError(constraints_path + ": \"N\": " + std::to_string(file_N) +
                                 ": quad remeshing needs a cross field, N = 4");
          if (!is_automatic) {
            qr::DesignOptions options;
            options.fill_holes = auto_options.fill_holes;
            options.weights = auto_options.weights;
            return qr::design_field(mesh, c.constraints, options);
          }
          qr::AutoFieldOptions options = auto_options;
          options.cancel_stages = cancel_stages;
          options.match_principal = match_principal;
          c.automatic = qr::auto_field(mesh, options, constraints_path.empty() ? nullptr : &edits);
          c.constraints = c.automatic.constraints;
          return std::move(c.automatic.design);
        } catch (const qr::InputError& e) {
          // The field core names what is inconsistent, not in which input: name the inputs.
          const std::string inputs = constraints_path.empty() ? input_path : input_path + " with " + constraints_path;
          const std::string message = e.what();
          const bool named = message.rfind(input_path, 0) == 0 ||
                             (!constraints_path.empty() && message.rfind(constraints_path, 0) == 0);
          throw qr::InputError(named ? message : inputs + ": " + message);
        }
      }();
      c.found = qr::singularities(mesh, c.design.frames, c.design.field);
      c.features = is_automatic ? c.automatic.features : qr::detect_features(mesh, N, auto_options.features);
      return c;
    };
    const FieldChoice first_field = make_field(auto_options.cancel_stages);
    finish_stage("field", std::to_string(first_field.found.size()) + " singularities: " +
                              qr::singularity_summary(first_field.found, N));

    // The maps of every field tried, in order (the report's param.attempts).
    std::vector<MapAttempt> attempts;
    // A map that can no longer be kept or compounded on: its map and size field go (per halfedge
    // and face of `mesh`, 6 MB an attempt on armadillo, which makes five); its figures and quads
    // stay for the report.
    auto release = [](MapAttempt& a) {
      a.param = qr::Parameterization();
      std::vector<double>().swap(a.scale);
    };
    // One tree of the input for projection, smoothing, the limit distance and the metrics (at 1M
    // input faces each tree costs about 1.3 s and 200 MB; there used to be three of them). Built
    // after the first field's maps of the requested spacing, rather than before them: alive during
    // their prepare it added to the peak (igea at 10000 quads: 51 MB).
    // Distances are the user's: to the file's surface. Conditioning that rounds a coarse smooth
    // input's facets (folds_smoothed) places the quads on the rounded surface, measured to the facets.
    const qr::TriMesh& measured = reference.n_faces() > 0 ? reference : input;
    // With them the components of both surfaces when there are several (remesh/components.h): each
    // component of the quads is placed on and judged against its own.
    struct Trees {
      qr::SurfaceTree input;
      std::optional<qr::SurfaceTree> reference;  // of `measured`, when it is not the input
      qr::SurfaceComponents input_parts, reference_parts;
      Trees(const qr::TriMesh& input_mesh, const qr::TriMesh& measured_mesh)
          : input(input_mesh), input_parts(qr::surface_components(input_mesh)) {
        if (&measured_mesh != &input_mesh)
          reference.emplace(measured_mesh), reference_parts = qr::surface_components(measured_mesh);
      }
      const qr::SurfaceTree& measured() const { return reference ? *reference : input; }
      const qr::SurfaceComponents& measured_parts() const { return reference ? reference_parts : input_parts; }
    };
    std::optional<Trees> built_trees;
    auto build_trees = [&]() -> const Trees& {
      if (!built_trees) built_trees.emplace(input, measured);
      return *built_trees;
    };
    // A tree of `mesh`, built when first asked for: for the feature vertices' closest triangles and
    // for attributing the retry's samples to the faces of the map's mesh.
    std::optional<qr::SurfaceTree> coarse_tree;
    auto mesh_tree = [&]() -> const qr::SurfaceTree& {
      if (&mesh == &input) return build_trees().input;
      if (!coarse_tree) coarse_tree.emplace(mesh);
      return *coarse_tree;
    };
    // The quad vertices on sharp features of `mesh` (coarsening kept them as they are in `input`),
    // held by the smoothing, the snapping and the untangling; without any feature edge none is,
    // and mesh_tree() is not built for it.
    auto held_on_features = [&](const qr::QuadMesh& quads, const std::vector<char>& is_feature) {
      if (std::find(is_feature.begin(), is_feature.end(), 1) == is_feature.end())
        return std::vector<bool>(quads.points.size(), false);
      return on_features(quads, mesh, mesh_tree(), is_feature, 1e-6 * diagonal);
    };
    // The surfaces a placement step works on: the input, where vertices go, and the measured surface,
    // what they are judged against; whole, or one component of each.
    struct Surfaces {
      const qr::TriMesh& input;
      const qr::SurfaceTree& input_tree;
      const qr::TriMesh& measured;
      const qr::SurfaceTree& measured_tree;
      const qr::SurfaceTree* reference_tree;  // measured_tree when the measured surface is not the input
    };
    // Runs step(quads, fixed, surfaces) on each component of `quads` with the components of the
    // input and of the measured surface it lies on, or once on the whole when the input has one
    // component or the quads' components do not correspond one for one (remesh/components.h).
    // `fixed` is per vertex of `quads`; the step may move vertices, not change faces.
    auto on_own_components = [&](qr::QuadMesh& quads, const std::vector<bool>& fixed, auto&& step) {
      const Trees& trees = build_trees();
      const Surfaces whole{input, trees.input, measured, trees.measured(),
                           trees.reference ? &*trees.reference : nullptr};
      if (trees.input_parts.meshes.empty()) return step(quads, fixed, whole);
      const qr::QuadComponents components = qr::quad_components(quads);
      const std::vector<int> on_input = qr::components_lying_on(quads, components, trees.input, trees.input_parts);
      const std::vector<int> on_measured =
          trees.reference ? qr::components_lying_on(quads, components, *trees.reference, trees.reference_parts)
                          : on_input;
      if (on_input.empty() || on_measured.empty()) return step(quads, fixed, whole);
      const qr::SurfaceComponents& measured_parts = trees.measured_parts();
      qr::for_each_component(quads, components, [&](qr::QuadMesh& piece, const std::vector<int>& vertex, int c) {
        std::vector<bool> piece_fixed;
        for (const int v : vertex) piece_fixed.push_back(fixed[v]);
        const int i = on_input[c], m = on_measured[c];
        step(piece, piece_fixed,
             Surfaces{trees.input_parts.meshes[i], trees.input_parts.trees[i], measured_parts.meshes[m],
                      measured_parts.trees[m], trees.reference ? &measured_parts.trees[m] : nullptr});
      });
    };
    // The size-field retry's input samples (face_errors), made when first asked for.
    std::optional<InputSamples> retry_samples;
    auto errors_input = [&]() -> const InputSamples& {
      if (!retry_samples) retry_samples = input_samples(measured, mesh_tree());
      return *retry_samples;
    };
    // The faces a map is counted for: what a map that keeps the input's faces delivers (its kept
    // regions' polygons become many quads; the calibration below), what the others extract.
    const auto counted_faces = [&](const MapAttempt& a) {
      return a.keeps_input ? delivered_faces(a.quads, keep_polygons) : a.quads.faces.size();
    };
    const auto count_miss = [&](std::size_t count) { return std::abs(double(count) / target_faces - 1); };
    const auto within_count = [&](const MapAttempt& a) {
      return length_option->count() || count_miss(counted_faces(a)) <= kSizedCountTolerance;
    };
    // A field's maps: attempts[first, end) and the one kept of them.
    struct FieldMaps {
      std::size_t first = 0, kept = 0;
      bool igm_prepared = false;       // a system was prepared (the walls' retry comes after the first map only)
      qr::IgmStats igm_prepare_stats;  // the prepare's stage times, reported once (each attempt's are its solve's)
    };
    // The parameterization of `field`: its maps appended to `attempts`, the first one made for
    // `first_reason`; the map kept of them placed (and measured when the size-field retry can run).
    auto parameterize = [&](const FieldChoice& field, const std::string& first_reason) {
      const std::size_t base = attempts.size();
      FieldMaps maps;
      maps.first = base;
      const qr::DesignResult& design = field.design;
      const qr::Features& features = field.features;
      // IGM first (unless --param pgp); PGP when IGM fails or its quads fail validation.
      const std::vector<bool> feature_edge(features.is_feature.begin(), features.is_feature.end());
      // Adaptive spacing (param/size_field.h): quads shrink where quads of side h would cut through
      // the surface, the flat parts give them up (same quad count).
      std::vector<double> face_scale;
      auto curvature_field = [&](double tolerance) {
        qr::SizeFieldOptions size_options;
        size_options.edge_length = h;
        size_options.tolerance = tolerance;
        size_options.feature_edge = feature_edge;
        return qr::curvature_size_field(mesh, design.frames, size_options);
      };
      if (adaptive_size > 0) face_scale = curvature_field(adaptive_size);
      qr::ExtractOptions extract_options;
      extract_options.singularities = field.found;  // a singular region holding one gets its vertex there
      // Extracts `a` as it asks: keeping the input's faces where the map cannot cover, or not.
      auto extract = [&](MapAttempt& a) {
        const auto t = Clock::now();
        extract_options.keep_input_faces = a.keeps_input;
        a.quads = qr::extract_quads(mesh, a.param, extract_options, &a.extraction);
        a.extract_seconds = seconds_since(t);
      };
      // The same map extracted again keeping the input's faces where it cannot cover.
      auto keeping_input = [&](const MapAttempt& a) {
        MapAttempt keeping = a;
        keeping.keeps_input = true;
        extract(keeping);
        keeping.failure = validation_failure(keeping.extraction);
        return keeping;
      };
      auto progress = [&](const std::string& detail) {
        if (!quiet) std::cerr << "[quadremesh] param " << fixed(seconds_since(stage_start), 2) << " s (" << detail << ")\n";
      };
      // Prepared once: the retries' spacings and size fields change only its right-hand side. Empty
      // after a released-walls retry that was not kept (below): prepared again, the same system, only
      // if another integer-grid map is asked for.
      std::optional<qr::IntegerGridMapSystem> igm_system;
      auto igm_attempt = [&](double spacing, bool keeps_input = false) {
        MapAttempt a;
        a.h = spacing;
        a.keeps_input = keeps_input;
        a.size_field = face_scale.empty() ? "uniform" : "curvature";
        a.scale = face_scale;
        qr::IgmOptions igm_options;
        igm_options.edge_length = spacing;
        igm_options.feature_edge = feature_edge;
        igm_options.face_scale = face_scale;
        try {
          qr::IgmStats stats;
          const bool first = !maps.igm_prepared;
          if (!igm_system)
            igm_system = qr::prepare_integer_grid_map(mesh, design.frames, design.field, igm_options, &maps.igm_prepare_stats);
          maps.igm_prepared = true;
          a.param = qr::integer_grid_map(*igm_system, igm_options, &stats);
          // Walls thinner than a quad held on both sides fold to a line in the rounding (blade's rims:
          // 1105 flat faces, 456 irregular vertices for a field without singularities): their holds
          // are released and the system prepared again, kept when that at least halves the flipped
          // faces (couplingdown's folds are not walls: 969 -> 961 when released). Once: a second
          // round was never kept on the CAD meshes (fandisk 2 -> 6, boot 55 -> 43).
          igm_options.released_edge = first ? qr::collapsed_held_edges(*igm_system, a.param) : std::vector<bool>{};
          if (std::find(igm_options.released_edge.begin(), igm_options.released_edge.end(), true) !=
              igm_options.released_edge.end()) {
            qr::IgmStats prepare_stats = maps.igm_prepare_stats, released_stats;
            // The first system goes before the second is prepared: both alive made the peak (igea at
            // 10000 quads: 394 MB of RSS, of which 90 MB the first system; tower_holes 443 MB, 170 MB).
            // When the retry is not kept, the first is prepared again only if another map is asked for
            // (on igea and nefertiti_closed none is).
            igm_system.reset();
            qr::IntegerGridMapSystem system =
                qr::prepare_integer_grid_map(mesh, design.frames, design.field, igm_options, &prepare_stats);
            qr::Parameterization param = qr::integer_grid_map(system, igm_options, &released_stats);
            const bool better = 2 * released_stats.flipped_faces <= stats.flipped_faces;
            progress(std::to_string(released_stats.released_edges) + " held edges of collapsed walls released: " +
                     std::to_string(stats.flipped_faces) + " -> " + std::to_string(released_stats.flipped_faces) +
                     " flipped faces" + (better ? "" : ", not kept"));
            if (better) {
              igm_system = std::move(system), a.param = std::move(param), stats = std::move(released_stats);
              maps.igm_prepare_stats = std::move(prepare_stats);
            } else {
              maps.igm_prepare_stats.times = std::move(prepare_stats.times);  // its time is reported, its counts are not
            }
          }
          a.igm = stats;
          progress("integer-grid map, h = " + fixed(spacing, 6) + ", " + std::to_string(stats.singular_faces) +
                   " singular faces (" + std::to_string(stats.flipped_faces) + " flipped), " +
                   std::to_string(stats.lattice_variables) + " integers rounded");
          extract(a);
          a.failure = validation_failure(a.extraction);
        } catch (const qr::NotIntegrable& e) {
          // A property of the field, not a failure: PGP's dislocations are the only way (reported, no warning).
          a.failure = qr::one_line(e.what());
          a.integrable = false;
          progress(a.failure + ": periodic global parameterization instead");
        } catch (const std::runtime_error& e) {
          if (dynamic_cast<const qr::InputError*>(&e)) throw;
          a.failure = qr::one_line(e.what());
          warn("the integer-grid map of " + input_path + " at h = " + fixed(spacing, 6) + " failed (" + a.failure + ")");
        }
        return a;
      };
      auto pgp_attempt = [&](double spacing, bool keeps_input = false) {
        // PGP's periodic functions alias on triangles larger than half a period (the integer-grid
        // map, piecewise linear in (u, v) itself, does not).
        if (spacing < kNyquistEdges * mean_edge)
          warn("h = " + fixed(spacing, 6) + " is below " + fixed(kNyquistEdges, 0) + " mean edge lengths of " +
               input_path + " (" + fixed(mean_edge, 6) + "): periodic global parameterization aliases at that size; "
               "expect many non-quads. At most about " + fixed(area / std::pow(kNyquistEdges * mean_edge, 2), 0) +
               " quads are safe without refining the input");
        MapAttempt a;
        a.h = spacing;
        a.keeps_input = keeps_input;
        a.size_field = face_scale.empty() ? "uniform" : "curvature";
        qr::PgpOptions pgp_options;
        pgp_options.edge_length = spacing;
        pgp_options.feature_edge = feature_edge;
        pgp_options.face_scale = face_scale;
        pgp_options.quiet = true;
        qr::PgpStats stats;
        a.param = qr::periodic_parameterization(mesh, design.frames, design.field, pgp_options, &stats);
        a.pgp = stats;
        progress("PGP, h = " + fixed(spacing, 6) + ", " + std::to_string(stats.singular_faces) + " singular faces");
        extract(a);
        return a;
      };
      // IGM first (unless --param pgp), PGP at the same spacing when its quads fail validation. When
      // both fail and the map was integrable, the integer-grid map is tried at finer spacings: where
      // it fails, features and cones lie closer than a quad apart (couplingdown at 5000 quads: 1886
      // flipped faces; at 20000 it validates), and a valid mesh with more quads than asked serves a
      // user better than an invalid one of the right size.
      auto add = [&](MapAttempt a, std::string reason) {
        a.reason = std::move(reason);
        attempts.push_back(std::move(a));
      };
      if (param_method == "igm") add(igm_attempt(h), first_reason);
      if (param_method == "pgp" || !attempts.back().failure.empty()) {
        if (attempts.size() == base + 1 && attempts[base].igm)
          warn("the integer-grid map's quad mesh of " + input_path +
               " fails validation; falling back to periodic global parameterization");
        add(pgp_attempt(h), attempts.size() == base ? first_reason : kWhyFallback);
      }
      // The integer-grid map at h times each step until one validates; true if one did.
      auto until_valid = [&](std::span<const double> steps, const char* why) {
        for (const double step : steps) {
          add(igm_attempt(h * step), why);
          if (attempts.back().extraction.valid) return true;
        }
        return false;
      };
      // The spacings 3 % off are tried even when PGP's quads validate, and a valid integer-grid map is
      // kept before PGP's (below): its irregular vertices are the field's singularities, PGP adds
      // dislocations, and no size field redoes a PGP map that misses the input (held-out dino at 2000
      // quads: PGP 2.22 %, 261 irregular vertices for 86 singularities; the map at 0.97 h, retried
      // by its error, 1.41 %, 69).
      const bool pgp_valid = attempts.back().pgp && attempts.back().extraction.valid;
      if (param_method == "igm" && !attempts[base].extraction.valid && attempts[base].integrable &&
          !until_valid(kNudgeSteps, kWhyNudge) && !pgp_valid)
        until_valid(kRefineSteps, kWhyFiner);
      // No map is valid by joins and polygons (features, cones or handles closer than a quad apart:
      // boot, sf129110_genus24): the map at the requested spacing (the integer-grid map when it
      // exists) is extracted again with the regions it cannot cover kept as the input's own faces
      // (remesh/extract.h, keep_input_faces), so the output has the input's topology, quads where
      // the map gives them and reported triangles elsewhere, instead of a wrong chi or no faces.
      // When the map at h fails even so, the integer-grid maps 3 % off it are tried the same way
      // (as in until_valid, the failures are often local accidents of the rounding).
      // The finer spacings validate where the maps at h fail, but with 2-4x the quads asked for
      // (b9_multicomponent at 20000 quads: the maps at h lose two small holes' border loops, only the
      // map at h/2 validates, 80769 quads): the count is the user's request, so the maps at h are then
      // extracted keeping the input's faces too, and such a map is kept instead when its count is
      // nearer (below).
      const auto finer_off_count = [&](const MapAttempt& a) {
        return a.reason == kWhyFiner && a.extraction.valid && !within_count(a);
      };
      if (std::none_of(attempts.begin() + base, attempts.end(),
                       [&](const MapAttempt& a) { return a.extraction.valid && !finer_off_count(a); })) {
        std::vector<std::size_t> candidates{base + (attempts[base].igm || attempts.size() == base + 1 ? 0 : 1)};
        for (std::size_t i = base + 1; i < attempts.size(); ++i)
          if (attempts[i].igm && attempts[i].reason == kWhyNudge) candidates.push_back(i);
        for (const std::size_t i : candidates) {
          add(keeping_input(attempts[i]), kWhyKeepInput);
          if (attempts.back().extraction.valid) break;
        }
      }
      // The first valid map; else the last resort at the requested spacing, unless it has no faces
      // and another attempt has some (an invalid mesh, reported, is more use than none).
      auto first = [&](auto&& accept) {
        for (std::size_t i = base; i < attempts.size(); ++i)
          if (accept(attempts[i])) return std::optional<std::size_t>(i);
        return std::optional<std::size_t>();
      };
      std::size_t kept = base + std::min<std::size_t>(attempts.size() - base - 1, param_method == "igm" ? 1 : 0);  // last resort
      if (const auto valid = first([](const MapAttempt& a) { return a.igm && a.extraction.valid; }))
        kept = *valid;
      else if (const auto valid = first([](const MapAttempt& a) { return a.extraction.valid; }))
        kept = *valid;
      else if (attempts[kept].quads.faces.empty())
        kept = first([](const MapAttempt& a) { return !a.quads.faces.empty(); }).value_or(kept);
      if (finer_off_count(attempts[kept]) && attempts.back().keeps_input && attempts.back().extraction.valid) {
        if (count_miss(counted_faces(attempts.back())) < count_miss(counted_faces(attempts[kept]))) kept = attempts.size() - 1;
      }
      // Border cells and feature strips make the count drift from area / h² (elephant_with_holes
      // +16 %, blade +20 % at 5000 quads): one more map at the spacing that count asks for, kept
      // when it is valid and nearer the request. (Judged by the extracted count: by the delivered
      // one, elephant_with_holes at 2000 quads, 2679 extracted and 2434 delivered since the
      // all-quads pass merges adjacent odd faces, asks for a spacing that fails validation.)
      // A map whose regions keep the input's faces delivers many more quads than it extracts (the
      // all-quads pass cuts those regions' triangles and polygons: boot 4933 + 712 faces became
      // 6107 quads) and its kept regions do not scale with h: when its delivered count misses by
      // more than kSizedCountTolerance it gets up to kKeepingCalibrations such maps, each from the
      // nearest so far, aimed kCountTolerance inside the tolerance rather than at the request, since
      // every widening of the quads costs distance (boot aimed at 5000: 5210 quads, 0.86 -> 1.02 %,
      // 27 -> 47 flipped).
      // (A lambda: a PGP map far from the input is followed by a map keeping the input's faces, below,
      // which gets the same calibration.)
      auto calibrate = [&] {
        if (length_option->count() || !attempts[kept].extraction.valid ||
            (attempts[kept].h != h && !attempts[kept].keeps_input))
          return;
        const bool keeping = attempts[kept].keeps_input;
        std::size_t kept_count = counted_faces(attempts[kept]);
        const double tolerance = keeping ? kSizedCountTolerance : kCountTolerance;
        std::optional<std::pair<double, double>> previous;  // the nearest map before: spacing, count
        for (int round = 0; round < (keeping ? kKeepingCalibrations : 1) && count_miss(kept_count) > tolerance; ++round) {
          const double aim = !keeping ? target_faces
                             : double(kept_count) > target_faces ? target_faces * (1 + kCountTolerance)
                                                         : target_faces * (1 - kCountTolerance);
          double spacing = attempts[kept].h * std::sqrt(double(kept_count) / aim);
          // After a round, count = a / h² + k through the last two maps: k, the kept regions' share,
          // does not shrink with h (helmet at 200 quads: 313 extracted at h, 261 after two
          // rounds of h·√(count / aim); three rounds of the model: 229, 224, 169 extracted).
          if (previous) {
            const double s0 = previous->first, n0 = previous->second, s1 = attempts[kept].h, n1 = double(kept_count);
            const double a = (n0 - n1) / (1 / (s0 * s0) - 1 / (s1 * s1)), k = n1 - a / (s1 * s1);
            if (a > 0 && aim > k) spacing = std::sqrt(a / (aim - k));
          }
          const bool pgp = attempts[kept].pgp.has_value();
          bool nearer = false;
          for (const double nudge : {1.0, kNudgeSteps[0], kNudgeSteps[1]}) {
            MapAttempt calibrated = pgp ? pgp_attempt(spacing * nudge, keeping) : igm_attempt(spacing * nudge, keeping);
            calibrated.calibration = true;
            const bool valid = calibrated.extraction.valid;
            const std::size_t count = valid ? counted_faces(calibrated) : 0;
            nearer = valid && count_miss(count) < count_miss(kept_count);
            add(std::move(calibrated), nudge == 1.0 ? kWhyCalibration : kWhyNudge);
            if (nearer) previous = {attempts[kept].h, double(kept_count)}, kept = attempts.size() - 1, kept_count = count;
            if (valid || pgp) break;
          }
          if (!nearer) break;
        }
      };
      calibrate();
      // From here on only attempts[kept] of this field's maps can still be kept or compounded on;
      // and, while PGP's quads are kept, the integer-grid map at h, which they may give way to
      // (below).
      std::size_t spared = attempts[kept].pgp && attempts[base].igm ? base : kept;
      auto release_unkept = [&] {
        for (std::size_t i = base; i < attempts.size(); ++i)
          if (i != kept && i != spared) release(attempts[i]);
      };
      release_unkept();
      const Trees& trees = build_trees();
      const qr::SurfaceTree& measured_tree = trees.measured();
      // Placement of an attempt's quads: projection onto the input, then (unless --no-smoothing)
      // tangential smoothing with the vertices on sharp features held, each component of the quads
      // on its own (on_own_components), and the snapping of missed tips and corners
      // (remesh/project.h).
      auto place = [&](MapAttempt& a) {
        const auto t = Clock::now();
        const std::vector<bool> fixed = no_smoothing ? std::vector<bool>(a.quads.points.size(), false)
                                                     : held_on_features(a.quads, features.is_feature);
        a.feature_vertices = static_cast<int>(std::count(fixed.begin(), fixed.end(), true));
        on_own_components(a.quads, fixed, [&](qr::QuadMesh& quads, const std::vector<bool>& held, const Surfaces& on) {
          qr::project_onto(quads, on.input_tree);
          if (!no_smoothing) smooth_keeping_features(quads, on.input_tree, held, kSmoothingRounds);
        });
        if (!no_smoothing) {
          // The gaps of the union: the distance is measured to all the quads, and per component the
          // parts of one lying inside another count as gaps and take the vertices its tips need
          // (held-out bones at 5000 quads: 0.90 -> 1.05 %).
          a.snapped_vertices = qr::snap_to_missed_points(a.quads, input, trees.input, fixed, kSnapTolerance * a.h);
          // Placed on conditioning's rounded surface, judged against the file's facets.
          if (trees.reference)
            on_own_components(a.quads, fixed, [&](qr::QuadMesh& quads, const std::vector<bool>&, const Surfaces& on) {
              qr::limit_distance(quads, *on.reference_tree, kReferenceDistance / 100 * diagonal);
            });
        }
        a.place_seconds = seconds_since(t);
      };
      auto measure = [&](MapAttempt& a) {
        // The mean: once, of the kept map.
        a.metrics = qr::quad_metrics(a.quads, &measured, &measured_tree, false, &trees.measured_parts());
        a.hausdorff = std::max(a.metrics->quads_to_input, a.metrics->input_to_quads);
        return a.hausdorff;
      };
      // A map's distance, measured once (the map keeping the input's faces that replaces PGP's far
      // quads, below, was measured when it was chosen).
      auto distance = [&](MapAttempt& a) { return a.hausdorff >= 0 ? a.hausdorff : measure(a); };
      // Uniform quads cut through the surface where it is curved at their scale (tips, fingers,
      // horns, polyhedral corners): when the kept integer-grid map's placed quads miss the input by
      // more than kHausdorffTarget % and no --adaptive-size was given, the map is redone with the
      // size field of their measured error (per face of `mesh`, both ways), at the spacing that
      // keeps the count, compounding on the nearest attempt so far while each step gets nearer;
      // when a step does not, the curvature size field (nearer on some meshes where the error field
      // is not: skull, plane_holes) is tried, then error steps on it, at most kSizedSteps maps in all. The nearest valid map within kSizedCountTolerance of --faces is kept (docs/param.md,
      // "Size field"). Not on a map that keeps the input's faces and is off the count even so
      // (cheese_genus133 at 2000 quads: 10260 faces; sized maps at its spacing are as far off, and
      // such maps are not kept).
      place(attempts[kept]);
      // PGP's quads, kept when no integer-grid map validates, are redone by no size field and cut
      // through where the integer-grid maps fold (held-out camel at 5000 quads: a tail thinner than a
      // quad, where the maps at h and 3 % off fail on 20 non-manifold edges; PGP 3.15 %). When they
      // miss the input, the integer-grid map at h is extracted keeping the input's faces where it
      // cannot cover, and kept by the retry's rule (`replaces`); the size-field retry below then
      // starts from it.
      if (!adaptive_option->count() && attempts[kept].pgp && attempts[kept].extraction.valid && attempts[base].igm &&
          measure(attempts[kept]) > kHausdorffTarget) {
        const std::size_t pgp_map = kept;
        add(keeping_input(attempts[base]), "PGP's quads are " + fixed(attempts[kept].hausdorff, 2) +
                                               " % from the input: the integer-grid map keeping the input's faces where it cannot cover");
        kept = attempts.size() - 1;
        calibrate();
        MapAttempt& keeping = attempts[kept];
        bool better = false;
        if (keeping.extraction.valid) {
          place(keeping);
          const bool counted = within_count(keeping);
          if (counted) measure(keeping);
          better = replaces(keeping, attempts[pgp_map], counted);
        }
        if (!better) kept = pgp_map;
        spared = kept;
        release_unkept();
      }
      // Where the kept map keeps the input's faces, smaller quads (a size field of kCoverShrink
      // about its kept faces, the count kept) may cover what it could not: held-out camel at 5000
      // quads, a tail thinner than a quad (at 6000 quads the uniform map validates); data/cow.off at
      // 2000, a horn. Extracted without keeping the input's faces; when valid and within the count,
      // it is retried by its error below like the map keeping the input's faces, and kept when
      // its result `covers` that one's. Handles thinner
      // than a quad stay uncovered (boot, sf129110_genus24, the held-out turbine: chi -20 -> 2 at
      // half the spacing; a second step from the half-sized map's own kept faces, a quarter of the
      // spacing there, covered none either).
      std::optional<std::size_t> keeping_map;  // the map keeping the input's faces that the cover map stands in for
      if (!adaptive_option->count() && attempts[kept].igm && attempts[kept].keeps_input &&
          attempts[kept].extraction.valid && within_count(attempts[kept])) {
        distance(attempts[kept]);  // what the cover map's result is judged against in the end
        const MapAttempt& source = attempts[kept];
        qr::ErrorSizeOptions cover_options;
        cover_options.edge_length = source.h;
        cover_options.target = error_target;
        cover_options.min_factor = kCoverShrink;
        std::vector<double> errors(mesh.n_faces(), 0.0);
        for (const int v : source.extraction.kept_input_vertices)
          for (const auto f : mesh.vf_range(mesh.vertex_handle(v))) errors[f.idx()] = cover_options.target / kCoverShrink;
        face_scale = qr::error_size_field(mesh, design.frames, source.scale, errors, cover_options);
        // The spacing for the count of the faces the map extracted: its kept regions' triangles and
        // polygons, which the all-quads pass multiplies, are to become the map's quads.
        double spacing = source.h;
        if (!length_option->count()) spacing *= std::sqrt(double(source.quads.faces.size()) / target_faces);
        MapAttempt cover = igm_attempt(spacing);
        cover.size_field = "cover";
        face_scale.clear();
        const bool counted = cover.extraction.valid && within_count(cover);
        if (counted) {
          place(cover);
          measure(cover);
          keeping_map = kept;
          spared = kept;
        }
        add(std::move(cover), "attempt " + std::to_string(kept) + ": " + kWhyCover);
        if (counted) kept = attempts.size() - 1;
        release_unkept();
      }
      // The size-field retry of attempts[kept] (its steps appended, `kept` the nearest).
      auto retry_by_error = [&] {
        if (adaptive_option->count() || !attempts[kept].igm || !attempts[kept].extraction.valid ||
            attempts[kept].reason == kWhyFiner || (attempts[kept].keeps_input && !within_count(attempts[kept])) ||
            distance(attempts[kept]) <= kHausdorffTarget)
          return;
        // Each step is one map: the error size field of the nearest attempt so far while the steps
        // get nearer; after a step that does not, the error size field of both (below); after one
        // that still does not, the curvature size field once, and error steps again from it when it
        // got nearer. After an error step that gives no valid map, one milder step (kMilderShrink) from
        // the same map comes before the curvature field. The worst quad decides the distance (a stretched
        // quad next to cones on pegasus, two across skull's arches) and each map places it
        // elsewhere: skull at 5000 quads went 1.35 (uniform), 1.54 (error), 1.25 (curvature), 1.16,
        // 1.06 (error steps on it). (A half error step, the square root of the shrink, tried as a
        // further fallback, was nearer on none of the five meshes it ran on: pegasus, skull,
        // chassis_upright, mushroom_open, cheburashka.)
        // A step that is not nearer usually missed elsewhere (the shrunk places came out near, others
        // stretched or cut through): the next step from the same nearest map takes the larger of both
        // maps' errors per face, so that it shrinks where either missed, before the curvature field
        // is tried (elk at 5000 quads: uniform 1.20, error step 1.83, both errors 0.83 %; skull:
        // 1.03, 1.07, both 0.89 % where the curvature field gave 0.95).
        enum class Next { error, combined, milder, curvature } next = Next::error;
        bool curvature_tried = false, milder_tried = false;
        std::vector<double> missed;  // per face of `mesh`: the errors of the last step not nearer (Next::combined)
        // The kept map's face errors, measured once: a both-errors step starts from the map the plain
        // step before it started from.
        std::vector<double> kept_errors;
        std::size_t errors_of = attempts.size();  // whose errors kept_errors are (none yet)
        for (int step = 1; step <= kSizedSteps; ++step) {
          const MapAttempt& from = attempts[kept];
          std::string reason = "attempt " + std::to_string(kept) + " is " + fixed(from.hausdorff, 2) + " % from the input: ";
          double spacing = from.h;
          if (next != Next::curvature) {
            qr::ErrorSizeOptions error_options;
            error_options.edge_length = from.h;
            error_options.target = error_target;
            if (next == Next::milder) error_options.min_factor = kMilderShrink, milder_tried = true;
            if (errors_of != kept)
              kept_errors = face_errors(from.quads, from.h, measured_tree, mesh, mesh_tree(), errors_input(), error_target / 2),
              errors_of = kept;
            std::vector<double> errors = kept_errors;
            if (next == Next::combined)
              for (std::size_t f = 0; f < errors.size(); ++f) errors[f] = std::max(errors[f], missed[f]);
            face_scale = qr::error_size_field(mesh, design.frames, from.scale, errors, error_options);
            // The shrunk faces' quads come from the faces with slack, but a seamless map follows the
            // field only in part: the spacing is corrected for the count the measured map had.
            if (!length_option->count()) spacing *= std::sqrt(double(counted_faces(from)) / target_faces);
            reason += next == Next::combined ? "error size field with the last step's misses, step "
                      : next == Next::milder ? "the last step gave no valid map: error size field shrinking by at most " +
                                                   fixed(kMilderShrink, 1) + ", step "
                                             : "error size field, step ";
            reason += std::to_string(step);
          } else {
            face_scale = curvature_field(kRetrySizeTolerance);
            curvature_tried = true;
            // Tried while the kept map is within the target only because it turned quads over (below).
            reason += from.hausdorff <= kHausdorffTarget ? "quads turned over: curvature size field"
                                                         : "the error size field did not get nearer: curvature size field";
          }
          // A map that keeps the input's faces is followed by maps extracted the same way.
          const bool keeps_input = from.keeps_input;
          auto sized_attempt = [&](double at) {
            MapAttempt a = igm_attempt(at, keeps_input);
            if (next != Next::curvature) a.size_field = "error";
            return a;
          };
          MapAttempt sized = sized_attempt(spacing);
          // The spacing's correction assumes the sized map keeps its predecessor's count; where the
          // field shrinks many quads it does not (held-out ChineseDragon-10kv at 2000 quads: the first
          // error step gave 2338 faces, was not measured, and 3.07 % stayed; couplingdown 2338,
          // elephant_with_holes 2304, chassis_upright 1697): off the count, the same size field is
          // made again at the spacing its count asks for (not for a map keeping the input's faces,
          // whose kept regions do not scale with h).
          if (sized.extraction.valid && !keeps_input && !within_count(sized)) {
            const double corrected = spacing * std::sqrt(double(counted_faces(sized)) / target_faces);
            add(std::move(sized), reason);
            sized = sized_attempt(corrected);
            reason += ", the spacing corrected for its count";
          }
          bool better = false;
          if (sized.extraction.valid) {
            place(sized);
            const bool counted = within_count(sized);
            if (counted) measure(sized);  // a map off the count is not measured (not kept)
            better = replaces(sized, attempts[kept], counted);
          }
          std::vector<double> sized_errors;  // where a plain error step that is not nearer missed
          if (!better && next == Next::error && sized.hausdorff >= 0)
            sized_errors = face_errors(sized.quads, sized.h, measured_tree, mesh, mesh_tree(), errors_input(), error_target / 2);
          add(std::move(sized), reason);
          if (better) kept = attempts.size() - 1;
          release_unkept();
          // Within the target: done, unless the map turned quads over and the curvature field was not
          // tried; then it is, once (skull at 5000 quads: the both-errors step 0.89 % with 3 flipped
          // quads and 20 irregular vertices for 14 singularities; the curvature step 0.95 %, none, 14).
          const MapAttempt& now = attempts[kept];
          if (now.hausdorff <= kHausdorffTarget) {
            if (curvature_tried || !now.metrics || now.metrics->flipped_faces == 0) break;
            next = Next::curvature;
            continue;
          }
          if (better) next = Next::error;
          else if (!sized_errors.empty()) next = Next::combined, missed = std::move(sized_errors);
          else if (next != Next::curvature && !milder_tried && !attempts.back().extraction.valid) next = Next::milder;
          else if (!curvature_tried) next = Next::curvature;
          else break;
        }
      };
      if (keeping_map) {
        // Both chains are retried, the cover map's first (the map keeping the input's faces spared),
        // and their results compared: the cover map alone is farther than the map it stands in for
        // before either is retried (camel 1.05 against 0.92 %, b9_multicomponent at 20000 quads
        // 1.62 against 1.62 %, its retry 1.07 against 0.97 %).
        retry_by_error();
        const std::size_t cover_kept = kept;
        kept = *keeping_map;
        spared = cover_kept;
        retry_by_error();
        if (covers(attempts[cover_kept], attempts[kept], within_count(attempts[cover_kept]))) kept = cover_kept;
        spared = kept;
        release_unkept();
      } else {
        retry_by_error();
      }
      // A kept map the size-field retry does not redo (PGP's, a finer spacing's) is measured too,
      // so that the field retry below can judge it (held-out cow at 2000 quads: PGP's quads 4.84 %).
      if (attempts[kept].extraction.valid) distance(attempts[kept]);
      maps.kept = kept;
      return maps;
    };
    FieldMaps maps = parameterize(first_field, kWhyRequested);
    // The field retry. A field the integer-grid map integrates poorly (its relaxed energy, the
    // least-squares misfit of the seamless map to the field, above kPoorlyIntegrable) stretches the
    // map everywhere, and the size-field retry only moves the worst quad around (rocker_arm at 5000
    // quads: 4 singularities, relaxed energy 0.142, error steps 2.47 -> 1.05 %). The clean-up's
    // wider cancellation stages judge the design's smoothness, which does not see integrability:
    // when the kept map is still above the target, the field is made again with kFewerCancelStages
    // fewer of the stages it accepted and parameterized again, and its kept map replaces the first
    // field's by the size-field retry's rule (`replaces`).
    const FieldChoice* chosen = &first_field;
    // The retries below make a field again: when it is the chosen one (its angles and period jumps),
    // it would make the same maps, so none are made; otherwise its kept map replaces the chosen
    // field's when `better`, and the map that loses goes (`release`).
    const auto same_as_chosen = [&](const FieldChoice& again) {
      return again.design.field.theta == chosen->design.field.theta &&
             again.design.field.period_jump == chosen->design.field.period_jump;
    };
    const auto keep_if = [&](bool better, FieldMaps& retried, const FieldChoice& again) {
      release(attempts[better ? maps.kept : retried.kept]);
      if (better) maps = std::move(retried), chosen = &again;
    };
    std::optional<FieldChoice> retry_field;
    nlohmann::json field_retry_report;  // null when no retry ran
    double field_retry_seconds = 0;
    const int accepted_stages = first_field.automatic.stats.cancel_stages_accepted;
    // Not with a constraints file: its edits name singularities of the automatic choice, which the
    // retried field's clean-up may not have (a "remove" would find nothing to remove).
    // A field that admits no seamless grid at all (NotIntegrable) is retried the same way whatever
    // PGP's distance: PGP's dislocations are irregular vertices that are no singularities (the
    // held-out knot, a tube without singularities, at 5000 quads: PGP 456 irregular vertices for
    // none, 0.55 %; the retried field's integer-grid map 32 for 32, 0.53 %).
    const MapAttempt& first_map = attempts[maps.first];
    const bool poorly_integrable =
        !first_map.integrable || (first_map.igm && first_map.igm->energy_relaxed > kPoorlyIntegrable);
    const MapAttempt& kept_map = attempts[maps.kept];
    const bool folded = kept_map.size_field != "uniform" && kept_map.metrics &&
                        kept_map.metrics->irregular_interior + kept_map.metrics->irregular_border >
                            kFoldedIrregular * static_cast<int>(first_field.found.size()) + kFoldedExtra;
    if (constraints_path.empty() && !adaptive_option->count() && poorly_integrable && accepted_stages > 0 &&
        (kept_map.hausdorff > kHausdorffTarget || !first_map.integrable || folded)) {
      const auto field_start = Clock::now();
      const FieldChoice& again = retry_field.emplace(make_field(std::max(0, accepted_stages - kFewerCancelStages)));
      field_retry_seconds = seconds_since(field_start);
      if (!quiet)
        std::cerr << "[quadremesh] field retry " << fixed(field_retry_seconds, 2) << " s (" << again.found.size()
                  << " singularities: " << qr::singularity_summary(again.found, N) << "; at most "
                  << again.cancel_stages << " wider cancellation stages)\n";
      const std::string reason =
          "attempt " + std::to_string(maps.kept) + " is " + fixed(kept_map.hausdorff, 2) + " % from the input" +
          (folded && kept_map.hausdorff <= kHausdorffTarget ? " through folds" : "") + " and the field " +
          (first_map.integrable ? "integrates poorly (relaxed energy " + fixed(first_map.igm->energy_relaxed, 3) + ")"
                                : std::string("admits no seamless grid")) +
          ": a field with at most " + std::to_string(again.cancel_stages) + " wider cancellation stages, the requested spacing";
      // The fewer stages may cancel the same clusters (nefertiti_closed at 2000 quads): the same
      // field would make the same maps again, so they are not made.
      const bool same_field = same_as_chosen(again);
      if (same_field && !quiet) std::cerr << "[quadremesh] field retry: the same field, the first field's maps are kept\n";
      field_retry_report = {{"cancel_stages", again.cancel_stages},
                            {"singularities", again.found.size()},
                            {"same_field", same_field},
                            {"first_attempt", nullptr},
                            {"energy_relaxed", nullptr},
                            {"kept", false}};
      if (!same_field) {
        FieldMaps retried = parameterize(again, reason);
        const bool better = replaces(attempts[retried.kept], attempts[maps.kept], within_count(attempts[retried.kept]));
        field_retry_report["first_attempt"] = retried.first;
        if (attempts[retried.first].igm) field_retry_report["energy_relaxed"] = attempts[retried.first].igm->energy_relaxed;
        field_retry_report["kept"] = better;
        keep_if(better, retried, again);
      }
    }
    // The merged-cones retry (kMergedSlack): principal matching of the triangles' vectors reads
    // pairs that the quads cannot resolve, restored or adopted by the clean-up; the map merges them
    // in one singular region, where they cancel or add (held-out man at 5000 quads: 271
    // singularities, 139 irregular vertices). The design's own set is what the map follows.
    std::optional<FieldChoice> merged_field;
    nlohmann::json merged_retry_report;  // null when no retry ran
    double merged_retry_seconds = 0;
    {
      const MapAttempt& current = attempts[maps.kept];
      const qr::AutoFieldStats& st = chosen->automatic.stats;
      const bool settled = st.restored_clusters > 0 || st.adopted > 0 || st.free_rounds > 0 || !st.read_by_principal.empty();
      const int cones = static_cast<int>(chosen->found.size());
      if (constraints_path.empty() && !adaptive_option->count() && settled && current.extraction.valid && current.metrics &&
          current.metrics->irregular_interior + std::max(double(kMergedSlack), kMergedShare * cones) < cones) {
        const auto field_start = Clock::now();
        const FieldChoice& again = merged_field.emplace(make_field(chosen->cancel_stages, false));
        merged_retry_seconds = seconds_since(field_start);
        if (!quiet)
          std::cerr << "[quadremesh] merged-cones retry " << fixed(merged_retry_seconds, 2) << " s (" << again.found.size()
                    << " singularities: " << qr::singularity_summary(again.found, N) << ", the design's own set)\n";
        const int irregular = current.metrics->irregular_interior;
        const std::string reason = "attempt " + std::to_string(maps.kept) + " has " + std::to_string(irregular) +
                                   " irregular vertices for " + std::to_string(cones) +
                                   " singularities: the design's own set, the requested spacing";
        // The restores may have been undone by the stages' own choices (beetle at 5000 quads).
        const bool same_field = same_as_chosen(again);
        merged_retry_report = {{"singularities_before", cones},
                               {"irregular_before", irregular},
                               {"singularities", again.found.size()},
                               {"same_field", same_field},
                               {"first_attempt", nullptr},
                               {"kept", false}};
        if (!same_field) {
          FieldMaps retried = parameterize(again, reason);  // appends to `attempts`: `current` is not used after
          const bool better = resolves_cones(attempts[retried.kept], static_cast<int>(again.found.size()),
                                             attempts[maps.kept], cones, within_count(attempts[retried.kept]));
          merged_retry_report["first_attempt"] = retried.first;
          merged_retry_report["kept"] = better;
          keep_if(better, retried, again);
        }
      }
    }
    const qr::DesignResult& design = chosen->design;
    const std::vector<qr::Singularity>& found = chosen->found;
    const std::size_t kept = maps.kept;
    const qr::SurfaceTree& measured_tree = build_trees().measured();
    MapAttempt& map = attempts[kept];
    if (map.reason == kWhyFiner)
      warn("the integer-grid map of " + input_path + (map.extraction.valid ? " validates" : " has quads") +
           " only at h = " + fixed(map.h, 6) + " (requested " + fixed(h, 6) + "): about " +
           fixed(h * h / (map.h * map.h), 1) + "x the quads asked for");
    if (map.keeps_input) {
      const auto quads = std::count_if(map.quads.faces.begin(), map.quads.faces.end(), [](const auto& f) { return f.size() == 4; });
      warn(std::string(map.igm ? "the integer-grid map" : "the periodic parameterization") + " of " + input_path +
           " covers only part of it (features, cones or handles closer than a quad): " +
           std::to_string(map.extraction.input_regions) + " regions keep the input's triangles; " + std::to_string(quads) +
           " of the " + std::to_string(map.quads.faces.size()) + " faces are quads");
    }
    const std::string fallback_reason = attempts[maps.first].failure;
    const std::optional<qr::IgmStats>& igm = map.igm;
    const std::optional<qr::PgpStats>& pgp = map.pgp;
    qr::Parameterization& param = map.param;
    qr::ExtractStats& extraction = map.extraction;
    qr::QuadMesh& quads = map.quads;
    // Hexagons on pairs of -1/4 singularities closer than a cell become two quads, in the kept
    // output only: inside the attempts the cut changed which map the retry ended on (couplingdown
    // 1.16 -> 1.35 %, docs/remesh.md "Session 14"). The kept map's measures are then redone.
    const int hexagons_cut = qr::cut_hexagons(quads);
    if (hexagons_cut > 0) map.metrics.reset();
    // Then every face a quad (issue #5), on the kept output only, like the cut above.
    std::optional<qr::AllQuadsStats> all_quads;
    double all_quads_seconds = 0;
    if (!keep_polygons) {
      const auto all_quads_start = Clock::now();
      all_quads = qr::make_all_quads(quads, &build_trees().input);
      all_quads_seconds = seconds_since(all_quads_start);
      if (all_quads->merged_pairs + all_quads->edges_split + all_quads->polygons_cut + all_quads->fans > 0) map.metrics.reset();
    }
    // Then no face turned against the surface (issue #5): the vertices of flipped and degenerate
    // faces move into their kernels on the input, those on sharp features held as `place` holds
    // them (remesh/untangle.h). Not with --no-smoothing, whose vertices are only projected.
    std::optional<qr::UntangleStats> untangled;
    double untangle_seconds = 0;
    if (!no_smoothing) {
      const auto untangle_start = Clock::now();
      untangled.emplace();
      on_own_components(quads, held_on_features(quads, chosen->features.is_feature),
                        [&](qr::QuadMesh& piece, const std::vector<bool>& held, const Surfaces& on) {
                          *untangled += qr::untangle(piece, on.input_tree, on.measured, on.measured_tree, held);
                        });
      untangle_seconds = seconds_since(untangle_start);
      if (untangled->moved_vertices > 0) map.metrics.reset();
    }
    if (retry_field) stage_times.push_back({"field_retry", field_retry_seconds});
    if (merged_field) stage_times.push_back({"merged_retry", merged_retry_seconds});
    stage_times.push_back({"param", seconds_since(stage_start) - field_retry_seconds - merged_retry_seconds -
                                        map.extract_seconds - map.place_seconds});
    stage_times.push_back({"extract", map.extract_seconds});
    stage_start = Clock::now();
    if (quads.faces.empty()) {
      // Every attempt came out empty (else one with faces would be kept): say which were tried.
      double finest = h;
      for (const MapAttempt& a : attempts) finest = std::min(finest, a.h);
      const bool coarse = h < kNyquistEdges * mean_edge;
      const std::string aliasing = "periodic global parameterization aliases on triangles of mean edge " +
                                   fixed(mean_edge, 6) + ", more than h/2";
      std::string why;
      if (attempts[0].igm)
        why = "the surface is smaller than a few quads, or handles, holes or sharp features lie closer than a few quads "
              "apart at that size; ask for more --faces" + (coarse ? " (and " + aliasing + ")" : std::string());
      else
        why = coarse ? aliasing + ": ask for at most about " + fixed(area / std::pow(kNyquistEdges * mean_edge, 2), 0) +
                           " quads or refine the input"
                     : "the surface is smaller than a few quads: ask for more --faces";
      throw qr::InputError(input_path + ": no faces extracted at any spacing tried (h = " + fixed(h, 6) +
                           (finest < h ? " down to " + fixed(finest, 6) : std::string()) + "): " + why);
    }
    if (!extraction.valid)
      warn("the quad mesh of " + input_path + " is not a manifold with the input's Euler characteristic (" +
           std::to_string(extraction.input_euler) + " -> " + std::to_string(extraction.output_euler) +
           "); it is written anyway, see the report");
    if (!quiet)
      std::cerr << "[quadremesh] extract " << fixed(map.extract_seconds, 2) << " s (" << quads.faces.size()
                << " faces, " << extraction.dislocation_regions << " dislocation regions"
                << (extraction.valid ? "" : ", NOT manifold with the input's chi") << ")\n";

    const int feature_vertices = map.feature_vertices, snapped_vertices = map.snapped_vertices;
    stage_times.push_back({no_smoothing ? "project" : "smooth", map.place_seconds});
    if (!quiet)
      std::cerr << "[quadremesh] " << stage_times.back().stage << ' ' << fixed(map.place_seconds, 2) << " s"
                << (no_smoothing ? "" : " (" + std::to_string(feature_vertices) + " vertices held on sharp features, " +
                                            std::to_string(snapped_vertices) + " snapped onto missed input points)")
                << '\n';

    const qr::Subdivision subdivision = qr::subdivide(quads, levels);
    const bool subdivision_valid = subdivision.check.valid;
    const double limit_distance =
        subdivision_valid ? qr::max_distance_percent(subdivision.limit_points, measured, &measured_tree) : 0;
    finish_stage("subdivision", subdivision_valid ? "OpenSubdiv accepts, limit distance " +
                                                        fixed(limit_distance, 3) + "% of diagonal"
                                                  : "OpenSubdiv REJECTS: " + subdivision.check.message);
    if (!subdivision_valid)
      warn("OpenSubdiv rejects the quad mesh of " + input_path + " (" + qr::one_line(subdivision.check.message) +
           "); it is written anyway" + (preview_path.empty() ? "" : ", the preview is not"));

    const qr::QuadMetrics metrics =
        map.metrics ? *map.metrics : qr::quad_metrics(quads, &measured, &measured_tree, true, &build_trees().measured_parts());
    const double mean_quads_to_input = mean_distance_percent(quad_samples(quads), measured_tree, diagonal);
    // A measured attempt's metrics leave the mean out (measure, above).
    const double mean_input_to_quads = map.metrics ? qr::mean_input_to_quads(quads, measured) : metrics.mean_input_to_quads;
    finish_stage("metrics");

    const int detached = qr::write_quad_mesh(output_path, quads);
    written.paths.push_back(output_path);
    if (detached > 0)
      warn(std::to_string(detached) + " faces of the output could not be attached manifoldly and are written on "
           "their own vertices");
    if (!preview_path.empty() && subdivision_valid) {
      qr::write_quad_mesh(preview_path, subdivision.refined);
      written.paths.push_back(preview_path);
    }
    if (!param_obj_path.empty()) {
      qr::write_param_obj(param_obj_path, mesh, param);
      written.paths.push_back(param_obj_path);
    }
    if (!glyphs_path.empty()) {
      qr::write_glyphs(glyphs_path, mesh, design.frames, design.field);
      written.paths.push_back(glyphs_path);
    }
    finish_stage("write");

    const int quad_count = metrics.faces_by_size.count(4) ? metrics.faces_by_size.at(4) : 0;
    const int other_faces = metrics.faces - quad_count;
    const int irregular = metrics.irregular_interior + metrics.irregular_border;
    const double hausdorff = std::max(metrics.quads_to_input, metrics.input_to_quads);
    const double total = seconds_since(start);

    if (!report_path.empty()) {
      nlohmann::json report;
      report["input"] = input_path;
      report["output"] = output_path;
      report["conditioning"] = conditioning ? to_json(*conditioning) : nlohmann::json();
      report["coarsening"] = coarsening ? nlohmann::json{{"coarsened", coarsening->coarsened},
                                                         {"faces_before", coarsening->faces_before},
                                                         {"faces_after", coarsening->faces_after},
                                                         {"kept_edges", coarsening->kept_edges},
                                                         {"skipped", coarsening->skipped},
                                                         {"seconds", coarsening_seconds}}
                                        : nlohmann::json();
      report["options"] = {{"faces", faces_option->count() ? nlohmann::json(target_faces) : nlohmann::json()},
                           {"edge_length", length_option->count() ? nlohmann::json(edge_length) : nlohmann::json()},
                           {"feature_angle_deg", auto_options.features.feature_angle_deg},
                           {"fill_holes", auto_options.fill_holes},
                           {"alignment_weight", auto_options.alignment_weight},
                           {"cancel_distance", auto_options.cancel_distance},
                           {"cancel_tolerance", auto_options.cancel_energy_tolerance},
                           {"curvature_spread", auto_options.curvature_spread},
                           {"free_loops", free_loops},
                           {"smoothing", no_smoothing ? 0 : kSmoothingRounds},
                           {"levels", levels},
                           {"conditioning", !no_conditioning},
                           {"min_component_quads", min_component},
                           {"strict", strict},
                           {"coarsening", !no_coarsening},
                           {"constraints", constraints_path},
                           {"param", param_method},
                           {"adaptive_size", adaptive_size}};
      report["face_count"] = {{"requested", faces_option->count() || !length_option->count()
                                                ? nlohmann::json(target_faces) : nlohmann::json()},
                              {"expected", std::lround(expected_faces)},
                              {"obtained", metrics.faces},
                              {"quads", quad_count}};
      report["edge_length"] = {{"h", h}, {"input_mean_edge", mean_edge},
                               {"h_over_mean_edge", mean_edge > 0 ? h / mean_edge : 0}};
      report["faces_by_size"] = to_json(metrics)["faces_by_size"];
      report["irregular_vertices"] = {{"interior", metrics.irregular_interior},
                                      {"border", metrics.irregular_border},
                                      {"interior_by_valence", irregular_by_valence(metrics.interior_valence, false)},
                                      {"border_by_valence", irregular_by_valence(metrics.border_valence, true)},
                                      {"border_corners", qr::border_corner_check(
                                                             metrics, qr::border_corners(mesh, design.frames, design.field))}};
      nlohmann::json singular = nlohmann::json::array();
      for (const auto& s : found) singular.push_back({{"vertex", s.vertex}, {"index", qr::index_string(s.numerator, N)}});
      report["singularities"] = singular;
      report["topology"] = {{"input", input_topology(topology)}, {"output", output_topology(metrics)}};
      report["distances_percent_of_diagonal"] = {{"hausdorff", hausdorff},
                                                 {"hausdorff_quads_to_input", metrics.quads_to_input},
                                                 {"hausdorff_input_to_quads", metrics.input_to_quads},
                                                 {"mean_quads_to_input", mean_quads_to_input},
                                                 {"mean_input_to_quads", mean_input_to_quads},
                                                 {"opensubdiv_limit_to_input",
                                                  subdivision_valid ? nlohmann::json(limit_distance) : nlohmann::json()}};
      report["subdivision"] = {{"valid", subdivision_valid},
                               {"message", subdivision.check.message},
                               {"nonmanifold_edges", subdivision.check.nonmanifold_edges},
                               {"nonmanifold_vertices", subdivision.check.nonmanifold_vertices},
                               {"levels", levels},
                               {"preview", subdivision_valid && !preview_path.empty() ? preview_path : ""}};
      nlohmann::json param_report = {{"method", pgp ? "pgp" : "igm"},
                                      {"requested", param_method},
                                      {"fallback", fallback_reason.empty() ? nlohmann::json() : nlohmann::json(fallback_reason)},
                                      {"faces", mesh.n_faces()},
                                      {"singular_faces", pgp ? pgp->singular_faces : igm->singular_faces}};
      nlohmann::json tried = nlohmann::json::array();
      for (const MapAttempt& a : attempts)
        tried.push_back({{"method", a.pgp ? "pgp" : "igm"},
                         {"h", a.h},
                         {"valid", a.extraction.valid},
                         {"faces", a.quads.faces.size()},
                         // An invalid PGP map has no failure of its own (it is not a fallback's reason).
                         {"failure", a.failure.empty() ? validation_failure(a.extraction) : a.failure},
                         {"reason", a.reason},
                         {"calibration", a.calibration},
                         {"keeps_input", a.keeps_input},
                         {"size_field", a.size_field},
                         {"kept", &a == &map},
                         {"hausdorff", a.hausdorff >= 0 ? nlohmann::json(a.hausdorff) : nlohmann::json()},
                         {"flipped_quads", a.metrics ? nlohmann::json(a.metrics->flipped_faces) : nlohmann::json()}});
      param_report["h"] = map.h;
      param_report["attempts"] = tried;
      param_report["field_retry"] = field_retry_report;
      param_report["merged_retry"] = merged_retry_report;
      if (igm) param_report["igm"] = igm_json(*igm);
      if (maps.igm_prepared) param_report["igm_prepare_times"] = times_json(maps.igm_prepare_stats.times);
      if (pgp) param_report["pgp"] = pgp_json(*pgp);
      report["param"] = param_report;
      report["extract"] = extract_json(extraction);
      report["extract"]["hexagons_cut"] = hexagons_cut;
      report["all_quads"] = all_quads ? nlohmann::json{{"odd_faces", all_quads->odd_faces},
                                                       {"merged_pairs", all_quads->merged_pairs},
                                                       {"paths", all_quads->paths},
                                                       {"border_paths", all_quads->border_paths},
                                                       {"edges_split", all_quads->edges_split},
                                                       {"polygons_cut", all_quads->polygons_cut},
                                                       {"fans", all_quads->fans},
                                                       {"absorbed_corners", all_quads->absorbed_corners},
                                                       {"left", all_quads->left},
                                                       {"irregular_before", all_quads->irregular_before},
                                                       {"irregular_after", all_quads->irregular_after},
                                                       {"seconds", all_quads_seconds}}
                                      : nlohmann::json();
      report["untangle"] = untangled ? nlohmann::json{{"flipped_before", untangled->flipped_before},
                                                      {"degenerate_before", untangled->degenerate_before},
                                                      {"flipped_after", untangled->flipped_after},
                                                      {"degenerate_after", untangled->degenerate_after},
                                                      {"moved_vertices", untangled->moved_vertices},
                                                      {"rounds", untangled->rounds},
                                                      {"seconds", untangle_seconds}}
                                     : nlohmann::json();
      report["quad_metrics"] = to_json(metrics);
      report["detached_faces"] = detached;
      report["feature_vertices"] = feature_vertices;
      report["snapped_vertices"] = snapped_vertices;
      nlohmann::json field = qr::field_report(mesh, design, chosen->constraints);
      if (is_automatic) field["auto"] = qr::auto_field_report(mesh, chosen->automatic);
      report["field"] = field;
      report["stage_times"] = times_json(stage_times);
      report["total_seconds"] = total;
      qr::write_json(report_path, report);
      written.paths.push_back(report_path);
    }
    written.done = true;

    std::cout << "quadremesh: " << input_path << " -> " << output_path << ": " << quad_count << " quads, "
              << other_faces << " other faces, " << irregular << " irregular vertices, Hausdorff "
              << fixed(hausdorff, 3) << "% of bbox diagonal, " << fixed(total, 2) << " s"
              << (subdivision_valid ? "" : " (OpenSubdiv rejects it)") << '\n';
  } catch (const qr::InputError& e) {
    std::cerr << "quadremesh: " << qr::one_line(e.what()) << '\n';
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "quadremesh: internal error: " << qr::one_line(e.what()) << '\n';
    return 1;
  }
  return 0;
}
