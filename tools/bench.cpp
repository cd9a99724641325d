// Benchmark of the field core: load, Zipping, factorization, both passes and write, against one
// plain CHOLMOD factorization of the dual-graph Laplacian of the same mesh, with peak memory.
// With --param, the scaling table of the pipeline's solvers instead: per mesh and size, the field
// core (design_field), PGP and the integer-grid map on that field, wall and CPU seconds each.
// Each mesh runs in its own child process so peak memory is per mesh.
//   bench [--subdivide K...] [--param [--faces-per-quad R] [--stages]] MESH...
//   (each K: a row after K midpoint subdivisions, faces x 4^K)
//   bench --subdivide K --write OUT.obj MESH: writes MESH after K subdivisions instead (a large
//   input for the whole pipeline, e.g. igea x4 = 1,074,744 faces).
#include "field/coarsen.h"
#include "field/design.h"
#include "field/topology.h"
#include "field/field_io.h"
#include "param/integer_grid_map.h"
#include "param/pgp.h"
#include "tests/shapes.h"
#include "tools/cli_common.h"

#include <CLI/CLI.hpp>
#include <Eigen/CholmodSupport>
#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

using namespace qr;
using Clock = std::chrono::steady_clock;

namespace {
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

rusage usage() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return ru;
}

// User + system CPU seconds of this process so far (the machine may be shared: wall alone misleads).
double cpu_seconds() {
  const rusage ru = usage();
  return ru.ru_utime.tv_sec + ru.ru_stime.tv_sec + 1e-6 * (ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

double peak_mib() { return usage().ru_maxrss / 1024.0; }

// Wall and CPU seconds of f().
template <class F>
std::pair<double, double> timed(F&& f) {
  const auto t0 = Clock::now();
  const double c0 = cpu_seconds();
  f();
  return {since(t0), cpu_seconds() - c0};
}

double plain_factorization_seconds(const TriMesh& mesh) {
  std::vector<Eigen::Triplet<double>> t;
  for (auto e : mesh.edges()) {
    if (mesh.is_boundary(e)) continue;
    const int f = mesh.face_handle(mesh.halfedge_handle(e, 0)).idx(), g = mesh.face_handle(mesh.halfedge_handle(e, 1)).idx();
    t.emplace_back(f, f, 1), t.emplace_back(g, g, 1), t.emplace_back(f, g, -1), t.emplace_back(g, f, -1);
  }
  t.emplace_back(0, 0, 1);  // gauge
  Eigen::SparseMatrix<double> L(mesh.n_faces(), mesh.n_faces());
  L.setFromTriplets(t.begin(), t.end());
  const auto t0 = Clock::now();
  Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>> chol;
  chol.cholmod().nmethods = 1;
  chol.cholmod().method[0].ordering = CHOLMOD_AMD;
  chol.compute(L);
  return since(t0);
}

std::string row_name(const std::string& path, int subdivisions) {
  return path.substr(path.find_last_of('/') + 1) + (subdivisions ? " x4^" + std::to_string(subdivisions) : "");
}

// The benchmark's field: on a single closed component with chi != 0, 4|chi| spread singularities
// of index sign(chi)/4; otherwise none.
DesignConstraints bench_constraints(const TriMesh& mesh, const Topology& topo) {
  DesignConstraints c;
  const int chi = topo.components[0].euler;
  if (topo.components.size() == 1 && topo.components[0].borders == 0 && chi != 0)
    for (int v : spread_vertices(mesh, 4 * std::abs(chi))) c.singularities.push_back({v, chi > 0 ? 1 : -1});
  return c;
}

void run(const std::string& path, int subdivisions) {
  auto t0 = Clock::now();
  TriMesh mesh = load_mesh(path);
  const double load = since(t0);
  for (int i = 0; i < subdivisions; ++i) mesh = subdivide(mesh);
  const Topology topo = compute_topology(mesh);
  const DesignConstraints c = bench_constraints(mesh, topo);
  t0 = Clock::now();
  const DesignResult r = design_field(mesh, c);
  const double design = since(t0);
  t0 = Clock::now();
  write_rawfield("/tmp/qr_bench.rawfield", r.frames, r.field);
  const double write = since(t0);
  std::map<std::string, double> st;
  for (const auto& s : r.times) st[s.stage] += s.seconds;
  const double plain = plain_factorization_seconds(mesh);
  const double total = load + design + write;
  std::printf("%-28s %9zu %4d %6.2f %6.2f %6.2f %7.2f %6.2f %6.2f %6.2f %7.2f %7.2f %5.2f %7.0f\n",
              row_name(path, subdivisions).c_str(), mesh.n_faces(), 2 * topo.components[0].genus, load, st["frames"],
              st["zipping"], st["factorize"], st["pass 1"], st["pass 2"], write, total, plain, total / plain,
              peak_mib());
  std::fflush(stdout);
}

// `path` after `subdivisions` midpoint subdivisions, as an OBJ with coordinates in the shortest
// form that reads back to the same double (so the written mesh loads as exactly the subdivided one).
void write_subdivided(const std::string& path, int subdivisions, const std::string& out_path) {
  TriMesh mesh = load_mesh(path);
  for (int i = 0; i < subdivisions; ++i) mesh = subdivide(mesh);
  std::string text;
  char number[32];
  for (const auto v : mesh.vertices()) {
    text += 'v';
    for (int i = 0; i < 3; ++i) {
      text += ' ';
      text.append(number, std::to_chars(number, number + sizeof number, mesh.point(v)[i]).ptr);
    }
    text += '\n';
  }
  for (const auto f : mesh.faces()) {
    text += 'f';
    for (const auto v : mesh.fv_range(f)) text += ' ' + std::to_string(v.idx() + 1);
    text += '\n';
  }
  write_atomically(out_path, [&](std::ostream& out) { out << text; });
  std::printf("%s: %zu vertices, %zu faces\n", out_path.c_str(), mesh.n_vertices(), mesh.n_faces());
}

// One row of the --param table: the field core, then PGP and the integer-grid map (default options,
// h for faces / faces_per_quad quads) on its field. IGM's NotIntegrable (or any failure) prints
// its time and "fail".
// With `stages`, PGP and the integer-grid map print their stage times on stderr.
void run_param(const std::string& path, int subdivisions, double faces_per_quad, bool stages) {
  TriMesh mesh = load_mesh(path);
  for (int i = 0; i < subdivisions; ++i) mesh = subdivide(mesh);
  const Topology topo = compute_topology(mesh);
  const DesignConstraints c = bench_constraints(mesh, topo);
  DesignResult r;
  const auto field = timed([&] { r = design_field(mesh, c); });
  const int quads = std::max(1, static_cast<int>(std::lround(mesh.n_faces() / faces_per_quad)));
  const double h = edge_length_for_quads(mesh, quads);
  PgpOptions pgp_options;
  pgp_options.edge_length = h;
  pgp_options.quiet = !stages;
  PgpStats pgp_stats;
  const auto pgp = timed([&] { periodic_parameterization(mesh, r.frames, r.field, pgp_options, &pgp_stats); });
  IgmOptions igm_options;
  igm_options.edge_length = h;
  igm_options.quiet = !stages;
  IgmStats igm_stats;
  std::string igm_result;
  const auto igm = timed([&] {
    try {
      integer_grid_map(mesh, r.frames, r.field, igm_options, &igm_stats);
      igm_result = std::to_string(igm_stats.singular_faces);
    } catch (const std::exception&) {
      igm_result = "fail";
    }
  });
  std::printf("%-28s %9zu %7d %7.2f %7.2f %7.2f %7.2f %7d %7.2f %7.2f %7s %7.0f\n", row_name(path, subdivisions).c_str(),
              mesh.n_faces(), quads, field.first, field.second, pgp.first, pgp.second, pgp_stats.singular_faces,
              igm.first, igm.second, igm_result.c_str(), peak_mib());
  std::fflush(stdout);
}
// One row of --coarsen: the coarsening of the mesh (after k subdivisions) for `quads` quads, wall
// and CPU seconds, and the coarse mesh's faces, Euler characteristic, components and smallest angle.
void run_coarsen(const std::string& path, int k, int quads) {
  TriMesh mesh = load_mesh(path);
  for (int i = 0; i < k; ++i) mesh = subdivide(mesh);
  CoarseningOptions options;
  options.quad_edge_length = edge_length_for_quads(mesh, quads);
  CoarseningResult result;
  const auto [wall, cpu] = timed([&] { result = coarsen(mesh, options); });
  const Topology topology = compute_topology(result.coarsened ? result.mesh : mesh);
  int euler = 0;
  for (const auto& c : topology.components) euler += c.euler;
  double min_angle = 180;
  for (const auto f : result.mesh.faces()) {
    Vec3 p[3];
    int i = 0;
    for (const auto v : result.mesh.fv_range(f)) p[i++] = result.mesh.point(v);
    for (int j = 0; j < 3; ++j) {
      const Vec3 a = p[(j + 1) % 3] - p[j], b = p[(j + 2) % 3] - p[j];
      min_angle = std::min(min_angle, std::acos(std::clamp(OpenMesh::dot(a, b) / (a.norm() * b.norm()), -1.0, 1.0)) * 180 / M_PI);
    }
  }
  std::printf("%-28s %9zu %9d %7.2f %7.2f %5d %5zu %6.2f %s\n", path.substr(path.find_last_of('/') + 1).c_str(),
              mesh.n_faces(), result.faces_after, wall, cpu, euler, topology.components.size(), min_angle,
              result.skipped.c_str());
  std::fflush(stdout);
}
}  // namespace

int main(int argc, char** argv) {
  qr::quiet_library_threads(argv);  // as the programs it times
  qr::fix_blas_threads();
  CLI::App app{"Benchmark of the field core, or with --param of the field core, PGP and IGM (prints a table)"};
  std::vector<std::string> meshes;
  std::vector<int> subdivisions{0};
  bool param = false, stages = false;
  std::string write_path;
  double faces_per_quad = 13.4;
  app.add_option("meshes", meshes, "meshes to time")->required();
  app.add_option("--subdivide", subdivisions, "midpoint subdivisions applied after loading (faces x 4^K), one row per K");
  app.add_flag("--param", param, "time the field core, PGP and the integer-grid map (wall and CPU seconds)");
  app.add_option("--faces-per-quad", faces_per_quad, "with --param: input faces per target quad (13.4: 80k quads at 1.07M)")
      ->check(CLI::PositiveNumber);
  app.add_flag("--stages", stages, "with --param: print PGP's and the integer-grid map's stage times on stderr");
  int coarsen_quads = 0;
  app.add_option("--coarsen", coarsen_quads, "time the coarsening for this many quads instead (field/coarsen.h)")
      ->check(CLI::PositiveNumber);
  app.add_option("--write", write_path, "write the one MESH after the one --subdivide K as this OBJ instead of timing");
  CLI11_PARSE(app, argc, argv);
  if (!write_path.empty()) {
    if (meshes.size() != 1 || subdivisions.size() != 1) {
      std::fprintf(stderr, "bench: --write takes one mesh and one --subdivide K\n");
      return 2;
    }
    try {
      write_subdivided(meshes[0], subdivisions[0], write_path);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "bench: %s\n", e.what());
      return 1;
    }
    return 0;
  }
  if (coarsen_quads > 0)
    std::printf("%-28s %9s %9s %7s %7s %5s %5s %6s\n", "mesh", "faces", "coarse", "wall", "cpu", "chi", "comps", "angle");
  else if (param)
    std::printf("%-28s %9s %7s %7s %7s %7s %7s %7s %7s %7s %7s %7s\n", "mesh", "faces", "quads", "field", "cpu", "PGP",
                "cpu", "sing.", "IGM", "cpu", "sing.", "MiB");
  else
    std::printf("%-28s %9s %4s %6s %6s %6s %7s %6s %6s %6s %7s %7s %5s %7s\n", "mesh", "faces", "free", "load",
                "frames", "zip", "factor", "pass1", "pass2", "write", "total", "plain", "ratio", "MiB");
  for (const auto& m : meshes)
    for (int k : subdivisions) {
      std::fflush(stdout);
      if (const pid_t pid = fork(); pid == 0) {
        try {
          if (coarsen_quads > 0) run_coarsen(m, k, coarsen_quads);
          else if (param) run_param(m, k, faces_per_quad, stages);
          else run(m, k);
        } catch (const std::exception& e) {
          std::fprintf(stderr, "bench: %s: %s\n", m.c_str(), e.what());
          _exit(1);
        }
        _exit(0);
      } else {
        int status = 0;
        waitpid(pid, &status, 0);
      }
    }
}
