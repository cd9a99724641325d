#include "remesh/subdivision.h"

#include <opensubdiv/far/error.h>
#include <opensubdiv/far/primvarRefiner.h>
#include <opensubdiv/far/topologyDescriptor.h>
#include <opensubdiv/far/topologyRefinerFactory.h>

#include <memory>

namespace qr {

namespace {
using namespace OpenSubdiv;

std::string& last_error() {
  static std::string message;
  return message;
}
void record_error(Far::ErrorType, const char* message) {
  if (last_error().empty()) last_error() = message;
}

struct Point {  // primvar for OpenSubdiv's templates
  Vec3 p{0, 0, 0};
  void Clear(void* = nullptr) { p = Vec3(0, 0, 0); }
  void AddWithWeight(const Point& src, float weight) { p += src.p * double(weight); }
};

std::unique_ptr<Far::TopologyRefiner> make_refiner(const QuadMesh& mesh, SubdivisionCheck& check) {
  std::vector<int> sizes, indices;
  for (const auto& f : mesh.faces) {
    sizes.push_back(int(f.size()));
    indices.insert(indices.end(), f.begin(), f.end());
  }
  Far::TopologyDescriptor desc;
  desc.numVertices = int(mesh.points.size());
  desc.numFaces = int(mesh.faces.size());
  desc.numVertsPerFace = sizes.data();
  desc.vertIndicesPerFace = indices.data();
  Sdc::Options sdc;
  sdc.SetVtxBoundaryInterpolation(Sdc::Options::VTX_BOUNDARY_EDGE_AND_CORNER);
  Far::TopologyRefinerFactory<Far::TopologyDescriptor>::Options options(Sdc::SCHEME_CATMARK, sdc);
  options.validateFullTopology = true;
  last_error().clear();
  Far::SetErrorCallback(record_error);
  std::unique_ptr<Far::TopologyRefiner> refiner(
      Far::TopologyRefinerFactory<Far::TopologyDescriptor>::Create(desc, options));
  Far::SetErrorCallback(nullptr);
  check.message = last_error();
  if (!refiner) {
    if (check.message.empty()) check.message = "OpenSubdiv refused the topology";
    return nullptr;
  }
  const Far::TopologyLevel& base = refiner->GetLevel(0);
  for (int e = 0; e < base.GetNumEdges(); ++e) check.nonmanifold_edges += base.IsEdgeNonManifold(e);
  for (int v = 0; v < base.GetNumVertices(); ++v) check.nonmanifold_vertices += base.IsVertexNonManifold(v);
  check.valid = check.message.empty() && check.nonmanifold_edges == 0 && check.nonmanifold_vertices == 0;
  if (check.message.empty() && !check.valid)
    check.message = std::to_string(check.nonmanifold_edges) + " non-manifold edges, " +
                    std::to_string(check.nonmanifold_vertices) + " non-manifold vertices";
  return refiner;
}
}  // namespace

SubdivisionCheck check_subdivision_topology(const QuadMesh& mesh) {
  SubdivisionCheck check;
  make_refiner(mesh, check);
  return check;
}

Subdivision subdivide(const QuadMesh& mesh, int levels) {
  Subdivision s;
  auto refiner = make_refiner(mesh, s.check);
  if (!refiner || !s.check.valid) return s;
  Far::TopologyRefiner::UniformOptions uniform(levels);
  uniform.fullTopologyInLastLevel = true;
  refiner->RefineUniform(uniform);
  std::vector<Point> src(mesh.points.size());
  for (size_t v = 0; v < src.size(); ++v) src[v].p = mesh.points[v];
  const Far::PrimvarRefiner primvar(*refiner);
  for (int level = 1; level <= levels; ++level) {
    std::vector<Point> dst(refiner->GetLevel(level).GetNumVertices());
    primvar.Interpolate(level, src, dst);
    src = std::move(dst);
  }
  std::vector<Point> limit(src.size());
  primvar.Limit(src, limit);
  const Far::TopologyLevel& last = refiner->GetLevel(levels);
  for (const auto& p : src) s.refined.points.push_back(p.p);
  for (const auto& p : limit) s.limit_points.push_back(p.p);
  for (int f = 0; f < last.GetNumFaces(); ++f) {
    const auto fv = last.GetFaceVertices(f);
    s.refined.faces.emplace_back(fv.begin(), fv.end());
  }
  return s;
}

}  // namespace qr
