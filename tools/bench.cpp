// Benchmark of the field core: load, Zipping, factorization, both passes and write, against one
// plain CHOLMOD factorization of the dual-graph Laplacian of the same mesh, with peak memory.
// Each mesh runs in its own child process so peak memory is per mesh.
//   bench [--subdivide K] MESH...      (K midpoint subdivisions: faces x 4^K)
#include "field/design.h"
#include "field/field_io.h"
#include "tests/shapes.h"

#include <CLI/CLI.hpp>
#include <Eigen/CholmodSupport>
#include <algorithm>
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

void run(const std::string& path, int subdivisions) {
  auto t0 = Clock::now();
  TriMesh mesh = load_mesh(path);
  const double load = since(t0);
  for (int i = 0; i < subdivisions; ++i) mesh = subdivide(mesh);
  const Topology topo = compute_topology(mesh);
  DesignConstraints c;
  const int chi = topo.components[0].euler;
  if (topo.components.size() == 1 && topo.components[0].borders == 0 && chi != 0)
    for (int v : spread_vertices(mesh, 4 * std::abs(chi))) c.singularities.push_back({v, chi > 0 ? 1 : -1});
  t0 = Clock::now();
  const DesignResult r = design_field(mesh, c);
  const double design = since(t0);
  t0 = Clock::now();
  write_rawfield("/tmp/qr_bench.rawfield", r.frames, r.field);
  const double write = since(t0);
  std::map<std::string, double> st;
  for (const auto& s : r.times) st[s.stage] += s.seconds;
  const double plain = plain_factorization_seconds(mesh);
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  const double total = load + design + write;
  std::printf("%-28s %9zu %4d %6.2f %6.2f %6.2f %7.2f %6.2f %6.2f %6.2f %7.2f %7.2f %5.2f %7.0f\n",
              (path.substr(path.find_last_of('/') + 1) + (subdivisions ? " x4^" + std::to_string(subdivisions) : "")).c_str(),
              mesh.n_faces(), 2 * topo.components[0].genus, load, st["frames"], st["zipping"],
              st["factorize"], st["pass 1"], st["pass 2"], write, total, plain, total / plain,
              ru.ru_maxrss / 1024.0);
  std::fflush(stdout);
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Benchmark of the field core (prints a table)"};
  std::vector<std::string> meshes;
  int subdivisions = 0;
  app.add_option("meshes", meshes, "meshes to time")->required();
  app.add_option("--subdivide", subdivisions, "midpoint subdivisions applied after loading (faces x 4^K)");
  CLI11_PARSE(app, argc, argv);
  std::printf("%-28s %9s %4s %6s %6s %6s %7s %6s %6s %6s %7s %7s %5s %7s\n", "mesh", "faces", "free", "load",
              "frames", "zip", "factor", "pass1", "pass2", "write", "total", "plain", "ratio", "MiB");
  for (const auto& m : meshes) {
    std::fflush(stdout);
    if (const pid_t pid = fork(); pid == 0) {
      try {
        run(m, subdivisions);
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
