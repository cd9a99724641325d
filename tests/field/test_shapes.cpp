// The generated shapes of tests/shapes.h have the topology, orientation and quality they promise.
#include "tests/shapes.h"
#include <catch2/catch.hpp>
#include <set>

namespace {

struct Census {
  int euler = 0;    // V - E + F
  int borders = 0;  // border loops
  bool manifold = true;
  double min_area = 0;
  double signed_volume = 0;  // of the closed surface (divergence theorem); > 0 when outward
};

Census census(const qr::TriMesh& mesh) {
  Census c;
  c.euler = static_cast<int>(mesh.n_vertices()) - static_cast<int>(mesh.n_edges()) +
            static_cast<int>(mesh.n_faces());
  std::set<int> seen;
  for (auto h : mesh.halfedges()) {
    if (!mesh.is_boundary(h) || seen.count(h.idx())) continue;
    ++c.borders;
    for (auto g = h; seen.insert(g.idx()).second; g = mesh.next_halfedge_handle(g)) {
    }
  }
  for (auto v : mesh.vertices()) c.manifold = c.manifold && mesh.is_manifold(v) && !mesh.is_isolated(v);
  c.min_area = 1e300;
  for (auto f : mesh.faces()) {
    auto fv = mesh.cfv_iter(f);
    const qr::Vec3 a = mesh.point(*fv++), b = mesh.point(*fv++), d = mesh.point(*fv);
    c.min_area = std::min(c.min_area, 0.5 * cross(b - a, d - a).norm());
    c.signed_volume += dot(a, cross(b, d)) / 6;
  }
  return c;
}

// Face normal of face f, unit.
qr::Vec3 normal(const qr::TriMesh& mesh, qr::TriMesh::FaceHandle f) {
  auto fv = mesh.cfv_iter(f);
  const qr::Vec3 a = mesh.point(*fv++), b = mesh.point(*fv++), d = mesh.point(*fv);
  return cross(b - a, d - a).normalized();
}

qr::Vec3 centroid(const qr::TriMesh& mesh, qr::TriMesh::FaceHandle f) {
  qr::Vec3 c(0, 0, 0);
  for (auto v : mesh.fv_range(f)) c += mesh.point(v) / 3;
  return c;
}

void check_closed(const qr::TriMesh& mesh, int euler) {
  const Census c = census(mesh);
  CHECK(c.euler == euler);
  CHECK(c.borders == 0);
  CHECK(c.manifold);
  CHECK(c.min_area > 1e-6);
  CHECK(c.signed_volume > 0);
}

void check_flat(const qr::TriMesh& mesh, int euler, int borders) {
  const Census c = census(mesh);
  CHECK(c.euler == euler);
  CHECK(c.borders == borders);
  CHECK(c.manifold);
  CHECK(c.min_area > 1e-6);
  for (auto f : mesh.faces()) CHECK(normal(mesh, f)[2] == Approx(1.0));
}

}  // namespace

TEST_CASE("icosphere: genus 0, outward, on the unit sphere", "[shapes]") {
  for (int s = 0; s <= 3; ++s) {
    const qr::TriMesh mesh = qr::make_sphere(s);
    CHECK(mesh.n_faces() == 20u << (2 * s));
    check_closed(mesh, 2);
    for (auto v : mesh.vertices()) CHECK(mesh.point(v).norm() == Approx(1.0));
  }
}

TEST_CASE("uv sphere: genus 0 with two poles of valence `slices`", "[shapes]") {
  const qr::TriMesh mesh = qr::make_uv_sphere(24, 12);
  check_closed(mesh, 2);
  CHECK(mesh.valence(mesh.vertex_handle(0)) == 24);
  CHECK(mesh.valence(mesh.vertex_handle(static_cast<int>(mesh.n_vertices()) - 1)) == 24);
  check_closed(qr::make_uv_sphere(3, 2), 2);
}

TEST_CASE("torus: genus 1, outward", "[shapes]") {
  const qr::TriMesh mesh = qr::make_torus(32, 12, 2.0, 0.5);
  check_closed(mesh, 0);
  CHECK(mesh.n_faces() == 2u * 32 * 12);
  for (auto f : mesh.faces()) {  // outward: away from the tube's core circle
    const qr::Vec3 c = centroid(mesh, f);
    const qr::Vec3 core = qr::Vec3(c[0], c[1], 0).normalized() * 2.0;
    CHECK(dot(normal(mesh, f), c - core) > 0);
  }
}

TEST_CASE("cube: genus 0, outward, 12 n^2 faces", "[shapes]") {
  for (int n : {1, 2, 5}) {
    const qr::TriMesh mesh = qr::make_cube(n);
    CHECK(mesh.n_faces() == 12u * n * n);
    CHECK(mesh.n_vertices() == 6u * n * n + 2);
    check_closed(mesh, 2);
    CAPTURE(n);
    for (auto f : mesh.faces()) CHECK(dot(normal(mesh, f), centroid(mesh, f)) > 0);
  }
}

TEST_CASE("genus 2: closed, manifold, chi = -2", "[shapes]") {
  for (int resolution : {1, 2, 4}) {
    CAPTURE(resolution);
    check_closed(qr::make_genus2(resolution), -2);
  }
}

TEST_CASE("grid: a flat disk", "[shapes]") {
  const qr::TriMesh mesh = qr::make_grid(7, 3, 2.0, 1.0);
  check_flat(mesh, 1, 1);
  CHECK(mesh.n_vertices() == 8u * 4);
  CHECK(mesh.point(mesh.vertex_handle(31)) == qr::Vec3(2.0, 1.0, 0.0));
}

TEST_CASE("disk with holes: chi = 1 - holes", "[shapes]") {
  for (int holes = 1; holes <= 3; ++holes) {
    CAPTURE(holes);
    check_flat(qr::make_disk_with_holes(3, holes), 1 - holes, holes + 1);
  }
}

TEST_CASE("cylinder: open, two borders, outward", "[shapes]") {
  const qr::TriMesh mesh = qr::make_cylinder(16, 5, 1.0, 3.0);
  const Census c = census(mesh);
  CHECK(c.euler == 0);
  CHECK(c.borders == 2);
  CHECK(c.manifold);
  for (auto f : mesh.faces()) {
    const qr::Vec3 p = centroid(mesh, f);
    CHECK(dot(normal(mesh, f), qr::Vec3(p[0], p[1], 0)) > 0);
  }
}

TEST_CASE("shapes are deterministic", "[shapes]") {
  const qr::TriMesh a = qr::make_genus2(2), b = qr::make_genus2(2);
  REQUIRE(a.n_vertices() == b.n_vertices());
  for (auto v : a.vertices()) CHECK(a.point(v) == b.point(b.vertex_handle(v.idx())));
  for (auto f : a.faces()) {
    const OpenMesh::HalfedgeHandle ha = a.halfedge_handle(f), hb = b.halfedge_handle(b.face_handle(f.idx()));
    CHECK(a.to_vertex_handle(ha).idx() == b.to_vertex_handle(hb).idx());
  }
}
