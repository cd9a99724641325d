// The connection with the curvature spread (field/spread_curvature.h): indices unchanged, every
// dual cycle's transport changed by exactly what its vertex's defect lost, the total kept, borders
// untouched, and no transport changed by more than the limit.
#include "field/frames.h"
#include "field/mesh.h"
#include "field/spread_curvature.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <string>

using namespace qr;

namespace {
constexpr double kDegree = std::numbers::pi / 180;

// The properties every spread connection has, against the mesh's own frames.
void check_spread(const TriMesh& mesh, const Frames& own, const Frames& spread, double max_change_deg) {
  REQUIRE(spread.base_index == own.base_index);
  double total_own = 0, total_spread = 0;
  for (auto v : mesh.vertices()) {
    if (mesh.is_boundary(v)) {
      CHECK(spread.angle_defect[v.idx()] == own.angle_defect[v.idx()]);
      continue;
    }
    total_own += own.angle_defect[v.idx()], total_spread += spread.angle_defect[v.idx()];
    // Around v the transports changed by what its defect lost: eq. (12)'s integer stays.
    double change = 0;
    for (auto h : mesh.vih_range(v)) change += kappa0(mesh, spread, h) - kappa0(mesh, own, h);
    CHECK(change == Approx(own.angle_defect[v.idx()] - spread.angle_defect[v.idx()]).margin(1e-9));
  }
  CHECK(total_spread == Approx(total_own).margin(1e-9));
  for (auto e : mesh.edges()) {
    const double change = std::abs(spread.kappa0[e.idx()] - own.kappa0[e.idx()]);
    CHECK(change <= max_change_deg * kDegree + 1e-12);
    auto h = mesh.halfedge_handle(e, 0);
    if (mesh.is_boundary(mesh.from_vertex_handle(h)) || mesh.is_boundary(mesh.to_vertex_handle(h))) CHECK(change == 0);
  }
}
}  // namespace

TEST_CASE("spread curvature: a coarse sphere's tips spread over the length, indices and totals kept") {
  // spot_lowres holds its horns' and ears' tips at single vertices (up to 138 degrees).
  const TriMesh mesh = load_mesh(std::string(QR_DATA_DIR) + "/spot_lowres.obj");
  const Frames own = compute_frames(mesh);
  SpreadStats stats;
  const Frames spread = spread_curvature(mesh, own, mean_edge_length(mesh), 40, &stats);
  check_spread(mesh, own, spread, 40);
  CHECK(stats.length == mean_edge_length(mesh));
  CHECK(stats.held_vertices == 0);
  CHECK(stats.largest_defect_deg > 130);
  CHECK(stats.largest_spread_deg < stats.largest_defect_deg / 3);
  double total = 0;
  for (double d : spread.angle_defect) total += d;
  CHECK(total == Approx(4 * std::numbers::pi));  // Gauss-Bonnet, chi = 2
  // No length: the mesh's own frames.
  CHECK(spread_curvature(mesh, own, 0).kappa0 == own.kappa0);
}

TEST_CASE("spread curvature: a cone too sharp to spread within the limit keeps its defect") {
  // skull_lowres at its mean edge: a tooth's tip (155 degrees over few faces) would need more than
  // 40 degrees on an edge.
  const TriMesh mesh = load_mesh(std::string(QR_DATA_DIR) + "/skull_lowres.obj");
  const Frames own = compute_frames(mesh);
  SpreadStats stats;
  const Frames spread = spread_curvature(mesh, own, mean_edge_length(mesh), 40, &stats);
  CHECK(stats.held_vertices > 0);
  CHECK(stats.length == mean_edge_length(mesh));
  CHECK(stats.largest_change_deg <= 40);
  check_spread(mesh, own, spread, 40);
  // A tighter limit holds more.
  SpreadStats tight;
  check_spread(mesh, own, spread_curvature(mesh, own, mean_edge_length(mesh), 20, &tight), 20);
  CHECK(tight.held_vertices > stats.held_vertices);
}

TEST_CASE("spread curvature: borders keep their defects and their edges' transport") {
  const TriMesh mesh = load_mesh(std::string(QR_DATA_DIR) + "/nefertiti_disk.obj");
  const Frames own = compute_frames(mesh);
  SpreadStats stats;
  const Frames spread = spread_curvature(mesh, own, 4 * mean_edge_length(mesh), 40, &stats);
  CHECK(stats.length > 0);
  CHECK(stats.largest_change_deg > 0);
  check_spread(mesh, own, spread, 40);
}
