#include "remesh/quad_io.h"

#include "field/field_io.h"
#include "field/quiet_openmesh.h"

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>

#include <algorithm>
#include <filesystem>

namespace qr {

namespace {
using PolyMesh = OpenMesh::PolyMesh_ArrayKernelT<MeshTraits>;

std::string extension(const std::string& path) {
  std::string e = std::filesystem::path(path).extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return e;
}
}  // namespace

void check_output_path(const std::string& input, const std::string& output) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const bool same = fs::exists(output, ec) ? fs::equivalent(input, output, ec)
                                           : fs::weakly_canonical(input, ec) == fs::weakly_canonical(output, ec);
  if (same) throw InputError(output + ": output is the input file; refusing to overwrite it");
  const std::string e = extension(output);
  if (e != ".obj" && e != ".off" && e != ".ply")
    throw InputError(output + ": unknown output format '" + e + "' (use .obj, .off or .ply)");
}

int write_quad_mesh(const std::string& path, const QuadMesh& mesh) {
  const QuietOpenMesh quiet;  // a refused add_face is counted (the return value), not printed
  PolyMesh out;
  std::vector<PolyMesh::VertexHandle> v;
  for (const auto& p : mesh.points) v.push_back(out.add_vertex(p));
  int detached = 0;
  for (const auto& face : mesh.faces) {
    std::vector<PolyMesh::VertexHandle> f;
    for (int i : face) f.push_back(v[i]);
    if (out.add_face(f).is_valid()) continue;
    for (auto& h : f) h = out.add_vertex(out.point(h));
    out.add_face(f);
    ++detached;
  }
  const std::string ext = extension(path);
  write_atomically(path, [&](std::ostream& os) {
    if (!OpenMesh::IO::write_mesh(out, os, ext, OpenMesh::IO::Options::Default, 10))
      throw InputError(path + ": OpenMesh could not write this format");
  });
  return detached;
}

QuadMesh read_quad_mesh(const std::string& path) {
  PolyMesh in;
  if (!OpenMesh::IO::read_mesh(in, path)) throw InputError(path + ": cannot read polygon mesh");
  QuadMesh q;
  for (auto v : in.vertices()) q.points.push_back(in.point(v));
  for (auto f : in.faces()) {
    std::vector<int> face;
    for (auto v : in.fv_range(f)) face.push_back(v.idx());
    q.faces.push_back(face);
  }
  return q;
}

}  // namespace qr
