// libFuzzer target: the constraints parser (qr::parse_constraints) on a fixed mesh, a regular
// 4x4-vertex grid (9 squares, 18 triangles). InputError is the expected refusal.
#include "field/constraints_io.h"

#include <cstdint>
#include <string>

namespace {

qr::TriMesh grid() {
  qr::TriMesh mesh;
  qr::TriMesh::VertexHandle v[4][4];
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) v[i][j] = mesh.add_vertex(qr::Vec3(i, j, 0));
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      mesh.add_face(v[i][j], v[i + 1][j], v[i + 1][j + 1]);
      mesh.add_face(v[i][j], v[i + 1][j + 1], v[i][j + 1]);
    }
  return mesh;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const qr::TriMesh mesh = grid();
  const std::string text(reinterpret_cast<const char*>(data), size);
  for (const int N : {4, 6}) {
    try {
      qr::parse_constraints(text, "fuzz.json", mesh, N, N == 6);
    } catch (const qr::InputError&) {
    }
  }
  return 0;
}
