#include "remesh/metrics.h"
#include "param/parallel_chunks.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <optional>

namespace qr {

namespace {

std::vector<Vec3> mesh_points(const TriMesh& mesh) {
  std::vector<Vec3> p;
  for (auto v : mesh.vertices()) p.push_back(mesh.point(v));
  return p;
}

double percentile(std::vector<double> values, double q) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  return values[std::min(values.size() - 1, size_t(q * double(values.size() - 1) + 0.5))];
}

int find(std::vector<int>& parent, int x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

// The caller's tree of `input`, or one built into `own`.
const SurfaceTree& tree_of(const TriMesh& input, const SurfaceTree* input_tree, std::optional<SurfaceTree>& own) {
  return input_tree ? *input_tree : own.emplace(input);
}

// The largest distance of the input's vertices `points` to the quads of `quad_tree`; with `sum`,
// also the sum of all their distances, summed per chunk, the chunks' sums in chunk order (every
// distance queried).
double input_vertices_to_quads(const SurfaceTree& quad_tree, const std::vector<Vec3>& points, double* sum) {
  if (!sum) return quad_tree.max_distance(points);
  std::array<double, chunk_count> max_part{}, sum_part{};
  for_each_chunk(points.size(), [&](int c, std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      const double d = quad_tree.distance(points[i]);
      max_part[c] = std::max(max_part[c], d);
      sum_part[c] += d;
    }
  }, kTreeQueriesSerialBelow);
  double largest = 0;
  *sum = 0;
  for (int c = 0; c < chunk_count; ++c) largest = std::max(largest, max_part[c]), *sum += sum_part[c];
  return largest;
}

// The mean of a sum of the input's vertex distances, in % of `diagonal` (0 without vertices).
double mean_percent(double sum, std::size_t vertices, double diagonal) {
  return diagonal > 0 && vertices > 0 ? 100 * sum / double(vertices) / diagonal : 0;
}

// Valence (or size) -> count as a JSON object keyed by the number.
nlohmann::json counts_json(const std::map<int, int>& c) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [k, n] : c) j[std::to_string(k)] = n;
  return j;
}

}  // namespace

double max_distance_percent(const std::vector<Vec3>& points, const TriMesh& input, const SurfaceTree* input_tree) {
  std::optional<SurfaceTree> own;
  const SurfaceTree& tree = tree_of(input, input_tree, own);
  const double d = tree.max_distance(points);
  const double diag = bbox_diagonal(mesh_points(input));
  return diag > 0 ? 100 * d / diag : 0;
}

double mean_input_to_quads(const QuadMesh& quads, const TriMesh& input) {
  const std::vector<Vec3> points = mesh_points(input);
  double sum = 0;
  if (!quads.faces.empty()) input_vertices_to_quads(SurfaceTree(quads), points, &sum);
  return mean_percent(sum, points.size(), bbox_diagonal(points));
}

bool degenerate_face(const QuadMesh& quads, const std::vector<int>& face, double diagonal) {
  std::vector<int> sorted = face;
  std::sort(sorted.begin(), sorted.end());
  return std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end() ||
         polygon_normal(quads, face).norm() / 2 <= 1e-12 * diagonal * diagonal;
}

bool flipped_face(const QuadMesh& quads, const std::vector<int>& face, const SurfaceTree& surface) {
  int triangle = -1;
  surface.closest_point(polygon_centroid(quads, face), &triangle);
  return triangle >= 0 && OpenMesh::dot(polygon_normal(quads, face), surface.normal(triangle)) < 0;
}

QuadMetrics quad_metrics(const QuadMesh& quads, const TriMesh* input, const SurfaceTree* input_tree_given,
                         bool with_mean, const SurfaceComponents* input_parts) {
  QuadMetrics m;
  m.vertices = int(quads.points.size());
  m.faces = int(quads.faces.size());
  // Directed edges: (a, b) -> count; an undirected edge is a border when only one direction exists.
  std::map<std::pair<int, int>, int> directed;
  std::vector<int> parent(quads.points.size());
  std::iota(parent.begin(), parent.end(), 0);
  const double diag = bbox_diagonal(quads.points);
  std::vector<double> angles;
  for (const auto& face : quads.faces) {
    ++m.faces_by_size[int(face.size())];
    for (size_t i = 0; i < face.size(); ++i) {
      const int a = face[i], b = face[(i + 1) % face.size()], c = face[(i + 2) % face.size()];
      ++directed[{a, b}];
      parent[find(parent, a)] = find(parent, b);
      const Vec3 u = quads.points[a] - quads.points[b], w = quads.points[c] - quads.points[b];
      if (u.norm() > 0 && w.norm() > 0)
        angles.push_back(std::acos(std::clamp(OpenMesh::dot(u, w) / (u.norm() * w.norm()), -1.0, 1.0)) * 180 / M_PI);
    }
    m.degenerate_faces += degenerate_face(quads, face, diag);
  }
  std::vector<int> valence(quads.points.size(), 0);
  std::vector<bool> on_border(quads.points.size(), false);
  std::map<int, int> border_next;  // border vertex -> next along its border (for counting loops)
  for (const auto& [e, n] : directed) {
    const auto [a, b] = e;
    if (n > 1) ++m.nonmanifold_edges;
    const auto twin = directed.find({b, a});
    const bool border = twin == directed.end();
    if (twin != directed.end() && a > b) continue;  // count interior edges once
    ++m.edges;
    ++valence[a];
    ++valence[b];
    if (border) {
      on_border[a] = on_border[b] = true;
      border_next[b] = a;  // the border runs opposite to the face's edge
    }
  }
  std::vector<bool> used(quads.points.size(), false);
  for (const auto& face : quads.faces)
    for (int v : face) used[v] = true;
  for (size_t v = 0; v < quads.points.size(); ++v) {
    if (!used[v]) continue;
    if (on_border[v]) {
      ++m.border_valence[valence[v]];
      if (valence[v] != 3 && valence[v] != 2) ++m.irregular_border;
    } else {
      ++m.interior_valence[valence[v]];
      if (valence[v] != 4) ++m.irregular_interior;
    }
  }
  std::map<int, bool> seen;
  for (const auto& [a, b] : border_next) {
    if (seen[a]) continue;
    ++m.borders;
    for (int x = a; !seen[x]; x = border_next.count(x) ? border_next[x] : a) seen[x] = true;
  }
  std::vector<bool> root(quads.points.size(), false);
  for (size_t v = 0; v < quads.points.size(); ++v)
    if (used[v] && !root[find(parent, int(v))]) {
      root[find(parent, int(v))] = true;
      ++m.components;
    }
  m.euler = int(std::count(used.begin(), used.end(), true)) - m.edges + m.faces;
  m.genus = (2 * m.components - m.euler - m.borders) / 2;
  m.angle_p01 = percentile(angles, 0.01);
  m.angle_p99 = percentile(angles, 0.99);
  if (!angles.empty()) {
    m.angle_min = *std::min_element(angles.begin(), angles.end());
    m.angle_max = *std::max_element(angles.begin(), angles.end());
  }
  if (!input) return m;

  std::optional<SurfaceTree> own;
  const SurfaceTree& input_tree = tree_of(*input, input_tree_given, own);
  const std::vector<Vec3> input_points = mesh_points(*input);
  m.diagonal = bbox_diagonal(input_points);
  // Quads -> input from their vertices, edge midpoints and face centres. Whether a quad faces away
  // from the input (a query at its centre) runs in chunks on the cores, counted per chunk.
  std::vector<Vec3> samples = quads.points;
  for (const auto& [e, n] : directed) samples.push_back((quads.points[e.first] + quads.points[e.second]) / 2);
  for (const auto& face : quads.faces) samples.push_back(polygon_centroid(quads, face));
  std::optional<SurfaceComponents> own_parts;
  const std::vector<const SurfaceTree*> judged =
      face_surfaces(quads, input_tree, input_parts ? *input_parts : own_parts.emplace(surface_components(*input)));
  std::array<int, chunk_count> flipped_part{};
  for_each_chunk(quads.faces.size(), [&](int c, std::size_t begin, std::size_t end) {
    for (std::size_t f = begin; f < end; ++f) flipped_part[c] += flipped_face(quads, quads.faces[f], *judged[f]);
  }, kTreeQueriesSerialBelow);
  for (const int n : flipped_part) m.flipped_faces += n;
  // Maxima do not depend on the order; SurfaceTree::max_distance skips the queries that cannot
  // change them (a third of the retry's time on skull at 5000 quads, before).
  const double to_input = input_tree.max_distance(samples);
  // Input -> quads from the input's vertices (with_mean: their distances all queried) and face
  // centroids (their maximum only).
  double to_quads = 0, sum_to_quads = 0;
  if (!quads.faces.empty()) {
    const SurfaceTree quad_tree(quads);
    to_quads = input_vertices_to_quads(quad_tree, input_points, with_mean ? &sum_to_quads : nullptr);
    std::vector<Vec3> centroids;
    centroids.reserve(input->n_faces());
    for (std::size_t f = 0; f < input->n_faces(); ++f)
      centroids.push_back(input->calc_face_centroid(OpenMesh::FaceHandle(static_cast<int>(f))));
    to_quads = std::max(to_quads, quad_tree.max_distance(centroids));
  }
  if (with_mean) m.mean_input_to_quads = mean_percent(sum_to_quads, input_points.size(), m.diagonal);
  m.quads_to_input = m.diagonal > 0 ? 100 * to_input / m.diagonal : 0;
  m.input_to_quads = m.diagonal > 0 ? 100 * to_quads / m.diagonal : 0;
  return m;
}

nlohmann::json border_corner_check(const QuadMetrics& m, const std::vector<Singularity>& corners) {
  std::map<int, int> expected, found;
  for (const auto& c : corners) ++expected[3 - c.numerator];
  for (const auto& [valence, n] : m.border_valence)
    if (valence != 3) found[valence] = n;
  int excess = 0, missing = 0;
  for (const auto& [valence, n] : found) excess += std::max(0, n - (expected.count(valence) ? expected.at(valence) : 0));
  for (const auto& [valence, n] : expected) missing += std::max(0, n - (found.count(valence) ? found.at(valence) : 0));
  return {{"corners", corners.size()}, {"expected", counts_json(expected)}, {"found", counts_json(found)},
          {"excess", excess}, {"missing", missing}};
}

nlohmann::json to_json(const QuadMetrics& m) {
  return {{"vertices", m.vertices}, {"edges", m.edges}, {"faces", m.faces},
          {"faces_by_size", counts_json(m.faces_by_size)}, {"interior_valence", counts_json(m.interior_valence)},
          {"border_valence", counts_json(m.border_valence)}, {"irregular_interior", m.irregular_interior},
          {"irregular_border", m.irregular_border}, {"euler", m.euler}, {"genus", m.genus},
          {"borders", m.borders}, {"components", m.components}, {"nonmanifold_edges", m.nonmanifold_edges},
          {"corner_angle_deg", {{"p01", m.angle_p01}, {"p99", m.angle_p99}, {"min", m.angle_min}, {"max", m.angle_max}}},
          {"degenerate_faces", m.degenerate_faces}, {"flipped_faces", m.flipped_faces},
          {"hausdorff_percent_of_diagonal", {{"quads_to_input", m.quads_to_input}, {"input_to_quads", m.input_to_quads}}}};
}

}  // namespace qr
