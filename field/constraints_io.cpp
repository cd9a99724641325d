// Reading design constraints from JSON (format in constraints_io.h and docs/formats.md).
// The parser is strict: every key, type and number is checked, and the message names the file and
// the entry ("c.json: singularities[2].index: ..."), since a silently ignored typo would design a
// different field than the user asked for.
#include "field/constraints_io.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <numeric>
#include <optional>
#include <set>
#include <sstream>

namespace qr {
namespace {

using json = nlohmann::json;

[[noreturn]] void fail(const std::string& where, const std::string& problem) {
  throw InputError(where + ": " + problem);
}

std::string trim(const std::string& s) {
  const auto first = s.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return "";
  const auto last = s.find_last_not_of(" \t\r\n");
  return s.substr(first, last - first + 1);
}

// Whole string as a signed integer (optional leading sign), or nothing.
std::optional<long long> parse_integer(const std::string& s) {
  if (s.empty()) return std::nullopt;
  std::size_t i = (s[0] == '+' || s[0] == '-') ? 1 : 0;
  if (i == s.size() || s.size() - i > 15) return std::nullopt;  // 15 digits cannot overflow k * N
  for (std::size_t j = i; j < s.size(); ++j)
    if (s[j] < '0' || s[j] > '9') return std::nullopt;
  return std::stoll(s);
}

// k such that value == k / N within 1e-9, for numeric indices (0.25 -> 1 with N = 4).
int numerator_of_number(double value, int N, const std::string& shown, const std::string& where) {
  if (!std::isfinite(value)) fail(where, "index " + shown + " is not a finite number");
  const double scaled = value * N;
  if (std::abs(scaled) > 1e9) fail(where, "index " + shown + " is too large");
  const double k = std::round(scaled);
  if (std::abs(scaled - k) > 1e-9)
    fail(where, "index " + shown + " is not a multiple of 1/" + std::to_string(N));
  return static_cast<int>(k);
}

// An index numerator that fits an int with room to sum many of them.
int checked_numerator(long long numerator, const std::string& shown, const std::string& where) {
  if (std::abs(numerator) > 1000000000LL) fail(where, "index " + shown + " is too large");
  return static_cast<int>(numerator);
}

// A JSON value that must be an integer in [0, count): vertex and face numbers.
int element_number(const json& value, int count, const char* what, const std::string& where) {
  if (!value.is_number_integer()) fail(where, std::string("expected an integer ") + what + " number, got " + value.dump());
  const auto number = value.get<long long>();
  if (number < 0 || number >= count)
    fail(where, std::string(what) + " " + std::to_string(number) + " does not exist (the mesh has " +
                    std::to_string(count) + " " + what + "s, numbered from 0)");
  return static_cast<int>(number);
}

// A JSON array of three finite numbers.
Vec3 vector3(const json& value, const std::string& where) {
  if (!value.is_array() || value.size() != 3) fail(where, "expected an array of 3 numbers, got " + value.dump());
  Vec3 v;
  for (int i = 0; i < 3; ++i) {
    if (!value[i].is_number()) fail(where, "expected an array of 3 numbers, got " + value.dump());
    v[i] = value[i].get<double>();
    if (!std::isfinite(v[i])) fail(where, "coordinate " + std::to_string(i) + " is not finite");
  }
  return v;
}

// Rejects anything but an object, and keys outside `allowed` (naming the first unknown one).
void check_keys(const json& object, const std::set<std::string>& allowed, const std::string& where) {
  if (!object.is_object()) fail(where, "expected an object, got " + object.dump());
  for (const auto& item : object.items())
    if (!allowed.count(item.key())) fail(where, "unknown key \"" + item.key() + "\"");
}

// Exactly one of the keys a, b (an entry is located by number or by position, not both).
void require_one_of(const json& object, const char* a, const char* b, const std::string& where) {
  const bool has_a = object.contains(a), has_b = object.contains(b);
  if (has_a == has_b)
    fail(where, std::string(has_a ? "give only one of" : "missing") + " \"" + a + "\" or \"" + b + "\"");
}

const json& required(const json& object, const char* key, const std::string& where) {
  if (!object.contains(key)) fail(where, std::string("missing \"") + key + "\"");
  return object.at(key);
}

const json& array_of(const json& object, const char* key, const std::string& where) {
  const json& value = object.at(key);
  if (!value.is_array()) fail(where + ": " + key, "expected an array, got " + value.dump());
  return value;
}

// Closest-point queries on the surface: an AABB tree over the mesh triangles, built on first use
// (files with only numbered entries never pay for it).
class SurfaceLocator {
 public:
  explicit SurfaceLocator(const TriMesh& mesh) : mesh_(mesh) {}

  // Face under the closest surface point to p.
  int closest_face(const Vec3& p) { return query(p).second; }

  // Vertex of the closest face nearest to p: the nearest vertex *on the surface* near p, which,
  // unlike a plain nearest-vertex search, cannot jump across a thin gap to another sheet.
  int closest_vertex(const Vec3& p) {
    const int f = query(p).second;
    int best = -1;
    double best_distance = 0;
    for (const auto v : mesh_.fv_range(mesh_.face_handle(f))) {
      const double d = (mesh_.point(v) - p).sqrnorm();
      if (best < 0 || d < best_distance) best = v.idx(), best_distance = d;
    }
    return best;
  }

 private:
  using Kernel = CGAL::Simple_cartesian<double>;
  using Triangle = Kernel::Triangle_3;
  using Primitive = CGAL::AABB_triangle_primitive<Kernel, std::vector<Triangle>::const_iterator>;
  using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;

  std::pair<Vec3, int> query(const Vec3& p) {
    if (!tree_) build();
    const auto [point, primitive] = tree_->closest_point_and_primitive(Kernel::Point_3(p[0], p[1], p[2]));
    return {Vec3(point.x(), point.y(), point.z()), static_cast<int>(primitive - triangles_.cbegin())};
  }

  void build() {
    triangles_.reserve(mesh_.n_faces());
    for (const auto f : mesh_.faces()) {
      Kernel::Point_3 corner[3];
      int i = 0;
      for (const auto v : mesh_.fv_range(f)) {
        const auto& q = mesh_.point(v);
        corner[i++] = Kernel::Point_3(q[0], q[1], q[2]);
      }
      triangles_.emplace_back(corner[0], corner[1], corner[2]);
    }
    tree_ = std::make_unique<Tree>(triangles_.cbegin(), triangles_.cend());
    tree_->accelerate_distance_queries();
  }

  const TriMesh& mesh_;
  std::vector<Triangle> triangles_;  // face i of the mesh is triangle i
  std::unique_ptr<Tree> tree_;
};

int read_N(const json& root, int N_default, bool N_forced, const std::string& source) {
  auto check = [&](long long N, const std::string& where) {
    if (N < 1 || N > 12) fail(where, "N = " + std::to_string(N) + " is not in 1..12");
    return static_cast<int>(N);
  };
  const bool in_file = root.contains("N");
  if (in_file && !root["N"].is_number_integer()) fail(source + ": N", "expected an integer, got " + root["N"].dump());
  if (!in_file || N_forced) return check(N_default, source + ": N (from the command line)");
  return check(root["N"].get<long long>(), source + ": N");
}

int read_index(const json& value, int N, const std::string& where) {
  if (value.is_string()) return parse_index(value.get<std::string>(), N, where);
  if (value.is_number()) return numerator_of_number(value.get<double>(), N, value.dump(), where);
  fail(where, "expected a fraction string like \"1/4\" or a number, got " + value.dump());
}

}  // namespace

int parse_index(const std::string& text, int N, const std::string& where) {
  const std::string s = trim(text);
  const std::string shown = "\"" + text + "\"";
  const auto slash = s.find('/');
  if (slash == std::string::npos) {
    if (const auto k = parse_integer(s)) return checked_numerator(*k * N, shown, where);
    // A decimal ("0.25"): the whole string must be a number.
    std::size_t used = 0;
    double value = 0;
    try {
      value = std::stod(s, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (s.empty() || used != s.size()) fail(where, "index " + shown + " is not a fraction like \"1/4\" or a number");
    return numerator_of_number(value, N, shown, where);
  }
  const std::string denominator = trim(s.substr(slash + 1));
  const auto k = parse_integer(trim(s.substr(0, slash)));
  const auto M = parse_integer(denominator);
  if (!k || !M || *M <= 0 || denominator[0] == '+')
    fail(where, "index " + shown + " is not a fraction like \"1/4\"");
  // k / M == j / N  <=>  j = k N / M, which must be an integer.
  if ((*k * N) % *M != 0) fail(where, "index " + shown + " is not a multiple of 1/" + std::to_string(N));
  return checked_numerator(*k * N / *M, shown, where);
}

DesignConstraints parse_constraints(const std::string& json_text, const std::string& source,
                                    const TriMesh& mesh, int N_default, bool N_forced) {
  json root;
  try {
    root = json::parse(json_text);
  } catch (const json::exception& e) {
    // e.what() is "[json.exception.parse_error.101] parse error at line L, column C: ..."; keep
    // the part after the tag. Numbers too large for a double ("1e999") are out_of_range errors.
    std::string detail = e.what();
    if (const auto tag_end = detail.find("] "); tag_end != std::string::npos) detail = detail.substr(tag_end + 2);
    const auto* parse_error = dynamic_cast<const json::parse_error*>(&e);
    fail(source, "malformed JSON" + (parse_error ? " at byte " + std::to_string(parse_error->byte) : "") + ": " + detail);
  }
  check_keys(root, {"N", "singularities", "directions", "remainder_vertex", "remainder_vertices"}, source);

  DesignConstraints constraints;
  constraints.N = read_N(root, N_default, N_forced, source);
  const int N = constraints.N;
  const int n_vertices = static_cast<int>(mesh.n_vertices());
  const int n_faces = static_cast<int>(mesh.n_faces());
  SurfaceLocator locator(mesh);

  std::map<int, std::string> singular_vertex_entry;  // vertex -> entry that set it
  if (root.contains("singularities")) {
    const json& list = array_of(root, "singularities", source);
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string where = source + ": singularities[" + std::to_string(i) + "]";
      const json& entry = list[i];
      check_keys(entry, {"vertex", "position", "index"}, where);
      require_one_of(entry, "vertex", "position", where);
      Singularity s;
      if (entry.contains("vertex"))
        s.vertex = element_number(entry["vertex"], n_vertices, "vertex", where + ".vertex");
      else
        s.vertex = locator.closest_vertex(vector3(entry["position"], where + ".position"));
      s.numerator = read_index(required(entry, "index", where), N, where + ".index");
      const auto [it, inserted] = singular_vertex_entry.emplace(s.vertex, where);
      if (!inserted)
        fail(where, "vertex " + std::to_string(s.vertex) + " already has a singularity (from " +
                        it->second.substr(source.size() + 2) + ")");
      constraints.singularities.push_back(s);
    }
  }

  if (root.contains("directions")) {
    const json& list = array_of(root, "directions", source);
    std::map<int, std::size_t> face_entry;  // face -> entry that constrained it
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string where = source + ": directions[" + std::to_string(i) + "]";
      const json& entry = list[i];
      check_keys(entry, {"face", "position", "direction"}, where);
      require_one_of(entry, "face", "position", where);
      DirectionConstraint d;
      if (entry.contains("face"))
        d.face = element_number(entry["face"], n_faces, "face", where + ".face");
      else
        d.face = locator.closest_face(vector3(entry["position"], where + ".position"));
      d.direction = vector3(required(entry, "direction", where), where + ".direction");
      const double length = d.direction.norm();
      if (length == 0) fail(where + ".direction", "the direction is the zero vector");
      // A direction along the face normal has no tangential part to constrain to.
      const auto fh = mesh.face_handle(d.face);
      const Vec3 normal = mesh.calc_face_normal(fh);
      const Vec3 tangent = d.direction - (d.direction | normal) * normal;
      if (tangent.norm() <= 1e-9 * length)
        fail(where + ".direction", "the direction is normal to face " + std::to_string(d.face));
      const auto [it, inserted] = face_entry.emplace(d.face, i);
      if (!inserted)
        fail(where, "face " + std::to_string(d.face) + " is already constrained by directions[" +
                        std::to_string(it->second) + "]");
      constraints.directions.push_back(d);
    }
  }

  std::set<int> remainder;
  auto add_remainder = [&](const json& value, const std::string& where) {
    const int v = element_number(value, n_vertices, "vertex", where);
    if (singular_vertex_entry.count(v))
      fail(where, "vertex " + std::to_string(v) + " has a prescribed singularity and cannot take the remainder");
    if (!remainder.insert(v).second) fail(where, "vertex " + std::to_string(v) + " is listed twice");
    constraints.remainder_vertices.push_back(v);
  };
  if (root.contains("remainder_vertex")) add_remainder(root["remainder_vertex"], source + ": remainder_vertex");
  if (root.contains("remainder_vertices")) {
    const json& list = array_of(root, "remainder_vertices", source);
    for (std::size_t i = 0; i < list.size(); ++i)
      add_remainder(list[i], source + ": remainder_vertices[" + std::to_string(i) + "]");
  }
  return constraints;
}

std::vector<int> closest_surface_vertices(const TriMesh& mesh, const std::vector<Vec3>& points) {
  SurfaceLocator locator(mesh);
  std::vector<int> vertices;
  vertices.reserve(points.size());
  for (const Vec3& p : points) vertices.push_back(locator.closest_vertex(p));
  return vertices;
}

DesignConstraints read_constraints(const std::string& path, const TriMesh& mesh, int N_default, bool N_forced) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError(path + ": is a directory, not a constraints file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open the constraints file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw InputError(path + ": cannot read the constraints file");
  return parse_constraints(text.str(), path, mesh, N_default, N_forced);
}

}  // namespace qr
