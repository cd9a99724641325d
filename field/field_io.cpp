// Field output: atomic writes, Directional's .rawfield, OBJ glyphs, index strings.
#include "field/field_io.h"

#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <sstream>

namespace qr {
namespace {

namespace fs = std::filesystem;

// Why `path` cannot be created, in words (for "cannot write <path>: <reason>").
std::string write_failure_reason(const std::string& path, int error) {
  const fs::path parent = fs::path(path).parent_path();
  std::error_code ec;
  if (!parent.empty() && !fs::is_directory(parent, ec)) return "directory does not exist";
  if (fs::is_directory(path, ec)) return "it is a directory";
  if (error == EACCES || error == EPERM || error == EROFS) return "permission denied";
  return error ? std::strerror(error) : "write failed";
}

// The shortest text that reads back as exactly x (std::to_chars): like %.17g it round-trips and
// gives the same bytes on every run, without %.17g's noise digits (0.29117100000000001).
std::string number(double x) {
  char buffer[32];
  const auto end = std::to_chars(buffer, buffer + sizeof buffer, x + 0.0).ptr;  // + 0.0 turns -0 into 0
  return std::string(buffer, end);
}

double mean_edge_length(const TriMesh& mesh, OpenMesh::FaceHandle f) {
  double sum = 0;
  int count = 0;
  for (const auto h : mesh.fh_range(f)) sum += mesh.calc_edge_length(h), ++count;
  return sum / count;
}

double mean_edge_length(const TriMesh& mesh, OpenMesh::VertexHandle v) {
  double sum = 0;
  int count = 0;
  for (const auto h : mesh.voh_range(v)) sum += mesh.calc_edge_length(h), ++count;
  return count ? sum / count : 0;
}

}  // namespace

void write_atomically(const std::string& path, const std::function<void(std::ostream&)>& write) {
  const std::string temporary = path + ".tmp-" + std::to_string(::getpid());
  auto give_up = [&](int error) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw InputError("cannot write " + path + ": " + write_failure_reason(path, error));
  };
  std::ofstream out;
  errno = 0;
  out.open(temporary, std::ios::binary | std::ios::trunc);
  if (!out) give_up(errno);
  try {
    write(out);
  } catch (...) {
    out.close();
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw;
  }
  errno = 0;
  out.flush();
  if (!out) give_up(errno);
  out.close();
  if (!out) give_up(errno);
  std::error_code ec;
  fs::rename(temporary, path, ec);
  if (ec) give_up(ec.value());
}

void write_rawfield(const std::string& path, const Frames& frames, const DirectionField& field) {
  write_atomically(path, [&](std::ostream& out) {
    const int F = static_cast<int>(field.theta.size());
    out << field.N << ' ' << F << '\n';
    for (int f = 0; f < F; ++f) {
      std::string line;
      for (const Vec3& u : face_directions(frames, field, f))
        for (int i = 0; i < 3; ++i) line += (line.empty() ? "" : " ") + number(u[i]);
      out << line << '\n';
    }
  });
}

std::vector<double> read_rawfield(const std::string& path, const Frames& frames, int* N_out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open the field file");
  auto fail = [&](int line, const std::string& problem) {
    throw InputError(path + ": line " + std::to_string(line) + ": " + problem);
  };
  // Every whitespace-separated token of a line, as finite doubles.
  auto numbers = [&](const std::string& text, int line) {
    std::vector<double> values;
    std::istringstream tokens(text);
    std::string token;
    while (tokens >> token) {
      char* end = nullptr;
      const double value = std::strtod(token.c_str(), &end);
      if (end != token.c_str() + token.size()) fail(line, "\"" + token + "\" is not a number");
      if (!std::isfinite(value)) fail(line, "\"" + token + "\" is not finite");
      values.push_back(value);
    }
    return values;
  };

  const int F = static_cast<int>(frames.normal.size());
  std::string text;
  if (!std::getline(in, text)) throw InputError(path + ": empty field file");
  const auto header = numbers(text, 1);
  if (header.size() != 2 || header[0] != std::floor(header[0]) || header[1] != std::floor(header[1]))
    fail(1, "expected the header \"N F\"");
  const int N = static_cast<int>(header[0]);
  if (N < 1 || N > 12) fail(1, "N = " + number(header[0]) + " is not in 1..12");
  if (header[1] != F) fail(1, "the file has " + number(header[1]) + " faces, the mesh " + std::to_string(F));

  std::vector<double> theta;
  theta.reserve(F);
  int line = 1;
  while (std::getline(in, text)) {
    ++line;
    const auto values = numbers(text, line);
    if (values.empty()) continue;  // blank lines (a trailing newline) carry nothing
    if (static_cast<int>(theta.size()) == F) fail(line, "more than " + std::to_string(F) + " face lines");
    if (static_cast<int>(values.size()) != 3 * N)
      fail(line, "expected " + std::to_string(3 * N) + " numbers, found " + std::to_string(values.size()));
    const Vec3 representative(values[0], values[1], values[2]);
    if (representative.norm() == 0) fail(line, "the first vector is zero");
    theta.push_back(angle_in_face(frames, static_cast<int>(theta.size()), representative));
  }
  if (in.bad()) throw InputError(path + ": cannot read the field file");
  if (static_cast<int>(theta.size()) != F)
    throw InputError(path + ": " + std::to_string(theta.size()) + " face lines, the header says " + std::to_string(F));
  if (N_out) *N_out = N;
  return theta;
}

void write_glyphs(const std::string& path, const TriMesh& mesh, const Frames& frames, const DirectionField& field) {
  write_atomically(path, [&](std::ostream& out) {
    int next_vertex = 1;  // OBJ numbers vertices from 1 across objects
    auto vertex = [&](const Vec3& p) {
      out << "v " << number(p[0]) << ' ' << number(p[1]) << ' ' << number(p[2]) << '\n';
      return next_vertex++;
    };
    out << "# quadremesh N-symmetry field glyphs: N = " << field.N << ", " << mesh.n_faces() << " faces\n";
    out << "o field\n";
    for (const auto f : mesh.faces()) {
      const Vec3 centroid = mesh.calc_face_centroid(f);
      const double length = 0.4 * mean_edge_length(mesh, f);
      const int center = vertex(centroid);
      for (const Vec3& u : face_directions(frames, field, f.idx())) {
        const int tip = vertex(centroid + length * u);  // the "v" line must precede the "l" line
        out << "l " << center << ' ' << tip << '\n';
      }
    }
    // A singularity is a small axis-aligned 3D cross at its vertex, one object per singularity so
    // viewers list them by name.
    for (const Singularity& s : singularities(mesh, frames, field)) {
      const auto v = mesh.vertex_handle(s.vertex);
      const Vec3 p = mesh.point(v);
      const double half = 0.5 * mean_edge_length(mesh, v);
      out << "o singularity_v" << s.vertex << '_' << (s.numerator > 0 ? "+" : "") << index_string(s.numerator, field.N)
          << '\n';
      for (int axis = 0; axis < 3; ++axis) {
        Vec3 offset(0, 0, 0);
        offset[axis] = half;
        const int a = vertex(p - offset), b = vertex(p + offset);
        out << "l " << a << ' ' << b << '\n';
      }
    }
  });
}

std::string index_string(int numerator, int N) {
  if (numerator == 0) return "0";
  const int divisor = std::gcd(numerator, N);
  const int k = numerator / divisor, M = N / divisor;
  return M == 1 ? std::to_string(k) : std::to_string(k) + "/" + std::to_string(M);
}

}  // namespace qr
