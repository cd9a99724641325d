// nsymfield: designs an N-symmetry direction field on a triangle mesh (the paper's Alg. 2) from
// prescribed singularities and directions, and writes it as a .rawfield, OBJ glyphs and a report.
#include "field/auto_field.h"
#include "field/constraints_io.h"
#include "field/design.h"
#include "field/field_io.h"
#include "field/report.h"

#include "tools/cli_common.h"

#include <CLI/CLI.hpp>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>

namespace {

const char* const kDescription = R"(nsymfield: design a smooth N-symmetry direction field on a triangle mesh.

The field has exactly the prescribed singularities; on a closed component their indices must sum
to the Euler characteristic (Poincare-Hopf) unless a remainder vertex is given to take the rest.
With --auto (docs/auto-field.md) the singularities are chosen automatically: sharp features
(--feature-angle) and borders are followed exactly, curvature softly; a constraints file with
{"auto": true, "add": [...], "remove": [...], "move": [...]} edits that choice.

Formats (docs/formats.md):
  MESH          OBJ, OFF, PLY or STL; polygons are fan-triangulated; vertices and faces are
                numbered from 0 in file order.
  constraints   JSON: {"N": 4,
                       "singularities": [{"vertex": 17, "index": "1/4"},
                                         {"position": [x, y, z], "index": "-1/4"}],
                       "directions": [{"face": 3, "direction": [1, 0, 0]},
                                      {"position": [x, y, z], "direction": [dx, dy, dz]}],
                       "remainder_vertex": 12}
                A position snaps to the nearest surface vertex (singularities) or the face under
                the closest surface point (directions). Indices are "k/N" fractions or numbers.
  .rawfield     "N F", then per face 3N numbers: the N unit vectors, representative first.
  glyphs .obj   object "field": N line segments per face; one object per singularity,
                "singularity_v<vertex>_<index>", a small cross at the vertex.
  report .json  counts, topology, singularities, turning numbers, energy, times.

Progress goes to stderr, a one-line summary to stdout. Errors: one line "nsymfield: ..." on
stderr, exit 1 (2 for usage errors); outputs are written atomically, never half-written.
)";

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// Outputs are checked before the (long) design, so a typo in an output path fails at once; the
// writes themselves still go through write_atomically, which re-checks.
void check_output_directory(const std::string& path) {
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  std::error_code ec;
  if (!parent.empty() && !std::filesystem::is_directory(parent, ec))
    throw qr::InputError("cannot write " + path + ": directory does not exist");
}

}  // namespace

int main(int argc, char** argv) {
  qr::quiet_library_threads(argv);
  qr::fix_blas_threads();
  CLI::App app(kDescription, "nsymfield");
  std::string mesh_path, constraints_path, field_path, report_path, glyphs_path;
  int N = 4;
  bool fill_holes = false, quiet = false;
  std::vector<int> remainder_vertices;

  app.add_option("MESH", mesh_path, "input triangle mesh (OBJ, OFF, PLY, STL)")->required();
  auto* N_option = app.add_option("-N", N, "symmetry order: 4 for cross fields, 2 for line fields, 1 for "
                                           "vector fields (1..12; overrides the constraints file's \"N\"; default 4)")
                       ->check(CLI::Range(1, 12));
  app.add_option("--constraints", constraints_path, "constraints JSON: singularities, directions, remainder vertex");
  app.add_option("--field", field_path, "write the field as a .rawfield (Directional's format)");
  app.add_option("--report", report_path, "write a JSON report (topology, singularities, energy, times)");
  app.add_option("--glyphs", glyphs_path, "write an OBJ of line glyphs and singularity crosses for viewers");
  std::string weight_name = "geometric";
  app.add_option("--weights", weight_name,
                 "edge weights of the smoothness energy: uniform (the paper's, 1 per edge) or geometric "
                 "(|e|/|e*|, independent of the triangulation density; default)")
      ->check(CLI::IsMember({"uniform", "geometric"}));
  app.add_flag("--fill-holes", fill_holes, "treat each border loop as a filled hole: constrain border vertices too");
  double constraint_smoothing = 0;
  app.add_option("--constraint-smoothing", constraint_smoothing,
                 "weight of the paper's Laplacian smoothing term on the 3 rings of faces around each constrained "
                 "direction (0 = off, the default; try 1-10)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--remainder-vertex", remainder_vertices,
                 "vertex (0-based) that takes the Poincare-Hopf remainder on its closed component; repeatable");
  app.add_flag("--quiet", quiet, "no progress on stderr");
  // Automatic fields (docs/auto-field.md): a constraints file with "auto": true also selects them.
  bool automatic = false;
  qr::AutoFieldOptions auto_options;
  app.add_flag("--auto", automatic,
               "choose the singularities automatically: feature- and curvature-aligned smoothest field, "
               "cleaned, then designed with exactly that set; --constraints may edit the choice");
  app.add_option("--feature-angle", auto_options.features.feature_angle_deg,
                 "with --auto: edges with a dihedral angle above this (degrees; default 35) are hard features")
      ->check(CLI::Range(0.0, 180.0));
  bool free_loops = false;
  qr::add_auto_field_options(app, auto_options, free_loops, "with --auto: ", "target edge lengths");
  app.add_option("--target-edge-length", auto_options.target_edge_length,
                 "with --auto: the length the clean-up scale refers to (default: the mean edge length)")
      ->check(CLI::NonNegativeNumber);

  if (const auto stop = qr::parse_command_line(app, argc, argv, "nsymfield")) return *stop;

  const auto start = Clock::now();
  auto progress = [&](const std::string& stage, Clock::time_point since) {
    if (!quiet) std::cerr << "[nsymfield] " << stage << ' ' << std::fixed << std::setprecision(2)
                          << seconds_since(since) << " s\n";
  };
  try {
    for (const std::string* path : {&field_path, &report_path, &glyphs_path})
      if (!path->empty()) check_output_directory(*path);

    auto stage_start = Clock::now();
    const qr::TriMesh mesh = qr::load_mesh(mesh_path);
    progress("load", stage_start);

    stage_start = Clock::now();
    std::string constraints_text;
    if (!constraints_path.empty()) {
      std::ifstream in(constraints_path, std::ios::binary);
      std::ostringstream text;
      text << in.rdbuf();
      constraints_text = text.str();
    }
    automatic = automatic || (!constraints_path.empty() && qr::is_auto_constraints(constraints_text));
    qr::DesignConstraints constraints;
    constraints.N = N;
    qr::AutoEdits edits;
    if (!constraints_path.empty() && automatic)
      edits = qr::read_auto_edits(constraints_path, mesh, &N, N_option->count() > 0);
    else if (!constraints_path.empty())
      constraints = qr::read_constraints(constraints_path, mesh, N, N_option->count() > 0);
    if (automatic && !remainder_vertices.empty())
      throw qr::InputError("--remainder-vertex cannot be combined with --auto (the automatic set sums to chi)");
    for (const int v : remainder_vertices) {
      if (v < 0 || v >= static_cast<int>(mesh.n_vertices()))
        throw qr::InputError("--remainder-vertex " + std::to_string(v) + ": " + mesh_path + " has " +
                             std::to_string(mesh.n_vertices()) + " vertices (numbered from 0)");
      constraints.remainder_vertices.push_back(v);
    }
    if (!constraints_path.empty()) progress("constraints", stage_start);

    stage_start = Clock::now();
    qr::DesignOptions options;
    options.weights = weight_name == "uniform" ? qr::EdgeWeights::uniform : qr::EdgeWeights::geometric;
    options.fill_holes = fill_holes;
    options.constraint_smoothing = constraint_smoothing;
    options.quiet = quiet;
    qr::AutoFieldResult automatic_result;
    // design_field's messages say what is inconsistent, not in which input: name the inputs.
    const qr::DesignResult result = [&] {
      try {
        if (!automatic) return qr::design_field(mesh, constraints, options);
        auto_options.N = N;
        auto_options.weights = options.weights;
        auto_options.fill_holes = fill_holes;
        auto_options.quiet = quiet;
        auto_options.seamless_loops = !free_loops;
        automatic_result = qr::auto_field(mesh, auto_options, constraints_path.empty() ? nullptr : &edits);
        constraints = automatic_result.constraints;
        return std::move(automatic_result.design);
      } catch (const qr::InputError& e) {
        const std::string inputs = constraints_path.empty() ? mesh_path : mesh_path + " with " + constraints_path;
        throw qr::InputError(inputs + ": " + e.what());
      }
    }();
    if (!quiet)
      for (const qr::StageTime& t : result.times)
        std::cerr << "[nsymfield]   " << t.stage << ' ' << std::fixed << std::setprecision(2) << t.seconds << " s\n";
    progress("design", stage_start);

    stage_start = Clock::now();
    if (!field_path.empty()) qr::write_rawfield(field_path, result.frames, result.field);
    if (!glyphs_path.empty()) qr::write_glyphs(glyphs_path, mesh, result.frames, result.field);
    if (!report_path.empty()) {
      nlohmann::json report = qr::field_report(mesh, result, constraints);
      if (automatic) report["auto"] = qr::auto_field_report(mesh, automatic_result);
      qr::write_json(report_path, report);
    }
    if (!field_path.empty() || !glyphs_path.empty() || !report_path.empty()) progress("write", stage_start);

    const auto found = qr::singularities(mesh, result.frames, result.field);
    std::ostringstream summary;
    summary << "nsymfield: " << mesh_path << ": N = " << result.field.N << ", " << mesh.n_faces() << " faces, "
            << found.size() << " singularities (" << qr::singularity_summary(found, result.field.N) << "), energy "
            << std::setprecision(6) << result.energy << ", " << std::fixed << std::setprecision(2)
            << seconds_since(start) << " s";
    if (automatic) {
      const qr::AutoFieldStats& st = automatic_result.stats;
      summary << "; auto: " << st.feature_edges << " feature edges (" << std::setprecision(1) << 100 * st.aligned_fraction
              << "% aligned within 1 deg, " << automatic_result.features.conflicts.size() << " conflicts), "
              << st.found << " found, " << st.cancelled_clusters << " clusters cancelled"
              << (st.read_by_principal.empty() ? "" : ", " + std::to_string(st.read_by_principal.size()) + " vertices read by principal matching")
              << (st.principal_matches ? "" : ", principal matching DISAGREES (see report)");
    }
    std::cout << summary.str() << '\n';
  } catch (const qr::InputError& e) {
    std::cerr << "nsymfield: " << qr::one_line(e.what()) << '\n';
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "nsymfield: internal error: " << qr::one_line(e.what()) << '\n';
    return 1;
  }
  return 0;
}
