#include "param/param_obj.h"

#include "field/field_io.h"
#include <cstdio>
#include <ostream>

namespace qr {

void write_param_obj(const std::string& path, const TriMesh& mesh, const Parameterization& param) {
  write_atomically(path, [&](std::ostream& out) {
    char line[160];
    int singular = 0;
    for (auto f : mesh.faces()) singular += param.singular[f.idx()];
    out << "# quadremesh parameterization: one vt per face corner, (u, v) in units of h = " << param.edge_length
        << "\n# " << mesh.n_faces() << " faces, " << singular << " singular\n";
    for (auto v : mesh.vertices()) {
      const Vec3& p = mesh.point(v);
      std::snprintf(line, sizeof line, "v %.17g %.17g %.17g\n", p[0], p[1], p[2]);
      out << line;
    }
    for (auto f : mesh.faces())
      for (auto h : mesh.fh_range(f)) {
        const UV& x = param.halfedge_uv[h.idx()];
        std::snprintf(line, sizeof line, "vt %.12g %.12g\n", x.u, x.v);
        out << line;
      }
    int group = -1, corner = 1;
    for (auto f : mesh.faces()) {
      const int g = param.singular[f.idx()] ? 1 : 0;
      if (g != group) out << (g ? "g singular\n" : "g regular\n"), group = g;
      out << 'f';
      for (auto h : mesh.fh_range(f)) out << ' ' << mesh.to_vertex_handle(h).idx() + 1 << '/' << corner++;
      out << '\n';
    }
  });
}

}  // namespace qr
