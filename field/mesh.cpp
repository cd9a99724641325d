// Reading meshes. Every format is first read into a polygon soup (points and faces as lists of
// vertex numbers, in file order), checked, fan-triangulated, and only then built into a TriMesh.
// OpenMesh's own mesh building silently drops faces it cannot add; checking the soup first lets
// every refusal name the vertex or face at fault.
//
// OBJ, ASCII OFF, ASCII PLY and STL are parsed here, because OpenMesh's readers hide exactly what
// we want to report: its OBJ and OFF readers read float coordinates, skip vertices whose
// coordinates do not parse ("nan") and so renumber every later vertex, and drop or rewrite faces
// with repeated indices; its ASCII PLY reader empties every face after a "nan"; its STL reader
// drops facets with repeated corners and welds NaN corners onto arbitrary vertices. Binary PLY
// and binary OFF go through OpenMesh's IOManager into SoupImporter below, which passes points
// (as float) and indices through faithfully.
#include "field/mesh.h"
#include "field/quiet_openmesh.h"

#include <OpenMesh/Core/IO/IOManager.hh>
#include <OpenMesh/Core/IO/importer/BaseImporter.hh>

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <set>
#include <sstream>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace qr {
namespace {

[[noreturn]] void refuse(const std::string& path, const std::string& problem) {
  throw InputError(path + ": " + problem);
}

// "face 3 (vertices 0 1 2)": a face as the user can find it in the file, 0-based (a long polygon
// is cut short, to keep the message one readable line).
std::string describe_face(const PolygonSoup& soup, int f) {
  constexpr int shown = 12;
  std::string s = "face " + std::to_string(f) + " (vertices";
  for (int k = 0; k < std::min(soup.face_size(f), shown); ++k) s += " " + std::to_string(soup.corner(f, k));
  if (soup.face_size(f) > shown) s += " ... (" + std::to_string(soup.face_size(f)) + " in all)";
  return s + ")";
}

std::string describe_point(const Vec3& p) {
  std::ostringstream s;
  s.precision(17);
  s << "(" << p[0] << ", " << p[1] << ", " << p[2] << ")";
  return s.str();
}

// ---------------------------------------------------------------------------------------------
// Text parsing

// The whole file, in a buffer that is not zero-filled first (for a 50 MB OBJ that would double
// the page faults, a good part of the loading time).
class FileBytes {
 public:
  explicit FileBytes(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) refuse(path, std::string("cannot open file: ") + std::strerror(errno));
    in.seekg(0, std::ios::end);
    size_ = static_cast<std::size_t>(in.tellg());
    in.seekg(0);
    data_ = std::make_unique_for_overwrite<char[]>(size_);
    in.read(data_.get(), static_cast<std::streamsize>(size_));
    if (!in) refuse(path, "cannot read file");
  }
  std::string_view view() const { return {data_.get(), size_}; }

 private:
  std::unique_ptr<char[]> data_;
  std::size_t size_ = 0;
};

FileBytes read_text(const std::string& path) {
  FileBytes text(path);
  if (const auto nul = text.view().find('\0'); nul != std::string_view::npos)
    refuse(path, "not a text file (binary data at byte " + std::to_string(nul) + ")");
  return text;
}

bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }

// Walks a text line by line, with '#' comments removed and surrounding blanks trimmed.
class Lines {
 public:
  explicit Lines(std::string_view text) : rest_(text) {}

  bool next(std::string_view& line) {
    while (!rest_.empty()) {
      const std::size_t end = std::min(rest_.find('\n'), rest_.size());
      line = rest_.substr(0, end);
      rest_.remove_prefix(std::min(end + 1, rest_.size()));
      ++number_;
      line = line.substr(0, std::min(line.find('#'), line.size()));
      while (!line.empty() && is_blank(line.front())) line.remove_prefix(1);
      while (!line.empty() && is_blank(line.back())) line.remove_suffix(1);
      if (!line.empty()) return true;
    }
    return false;
  }
  int number() const { return number_; }  // 1-based number of the last line returned

 private:
  std::string_view rest_;
  int number_ = 0;
};

// Next blank-separated token of `line` (empty at the end), removed from `line`. Line breaks count
// as blanks, for formats whose body is a plain stream of numbers (PLY). (A loop, not
// find_first_of: that calls memchr on the set of blanks for every character.)
std::string_view next_token(std::string_view& line) {
  std::size_t first = 0;
  while (first < line.size() && is_blank(line[first])) ++first;
  std::size_t end = first;
  while (end < line.size() && !is_blank(line[end])) ++end;
  const std::string_view token = line.substr(first, end - first);
  line.remove_prefix(end);
  return token;
}

// The whole token as a number (from_chars also reads "nan" and "inf", which are refused later by
// name rather than here as unreadable).
template <class Number>
bool parse_number(std::string_view token, Number& value) {
  if (!token.empty() && token[0] == '+') token.remove_prefix(1);  // from_chars takes no '+'
  const auto [end, error] = std::from_chars(token.data(), token.data() + token.size(), value);
  return error == std::errc() && end == token.data() + token.size() && !token.empty();
}

bool parse_point(std::string_view& line, Vec3& p) {
  for (int i = 0; i < 3; ++i)
    if (!parse_number(next_token(line), p[i])) return false;
  return true;
}

std::string at_line(const Lines& lines) { return "line " + std::to_string(lines.number()) + ": "; }

// Wavefront OBJ: `v x y z [w | r g b]` and `f i[/t][/n] ...` with 1-based or negative (relative)
// indices; every other statement (vt, vn, g, o, s, usemtl, l, ...) is ignored.
PolygonSoup parse_obj(const std::string& path, std::string_view text) {
  PolygonSoup soup;
  // Room for every line to be a vertex and every line a triangle: reserved address space costs
  // nothing until touched, and saves the copies of growing vectors of millions of elements.
  const auto n_lines = static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')) + 1;
  soup.points.reserve(n_lines);
  soup.face_start.reserve(n_lines + 1);
  soup.indices.reserve(3 * n_lines);
  Lines lines(text);
  std::string_view line;
  while (lines.next(line)) {
    const std::string_view keyword = next_token(line);
    if (keyword == "v") {
      Vec3 p;
      if (!parse_point(line, p)) refuse(path, at_line(lines) + "cannot read the coordinates of vertex " +
                                                  std::to_string(soup.points.size()));
      soup.points.push_back(p);
    } else if (keyword == "f") {
      for (std::string_view token = next_token(line); !token.empty(); token = next_token(line)) {
        long long index = 0;
        if (!parse_number(token.substr(0, std::min(token.find('/'), token.size())), index))
          refuse(path, at_line(lines) + "cannot read face index '" + std::string(token) + "'");
        if (index == 0) refuse(path, at_line(lines) + "face index 0 (OBJ indices start at 1)");
        soup.indices.push_back(index > 0 ? index - 1 : static_cast<long long>(soup.points.size()) + index);
      }
      soup.end_face();
    }
  }
  return soup;
}

// ASCII OFF (also COFF, NOFF, CNOFF, STOFF): header, "V F E", one vertex per line (extra numbers
// such as normals or colours ignored), then faces "n i0 ... i(n-1) [colour]".
PolygonSoup parse_off(const std::string& path, std::string_view text) {
  Lines lines(text);
  std::string_view line;
  if (!lines.next(line)) refuse(path, "empty file");
  const std::string_view header = next_token(line);
  const std::size_t off = header.rfind("OFF");
  if (off == std::string_view::npos || off + 3 != header.size() ||
      header.substr(0, off).find_first_not_of("STCN") != std::string_view::npos)
    refuse(path, "not an OFF file (header '" + std::string(header.substr(0, 40)) + "')");
  if (line.empty() && !lines.next(line)) refuse(path, "file ends before the element counts");
  long long n_vertices = 0, n_faces = 0;
  if (!parse_number(next_token(line), n_vertices) || !parse_number(next_token(line), n_faces) ||
      n_vertices < 0 || n_faces < 0)
    refuse(path, at_line(lines) + "cannot read the vertex and face counts");

  PolygonSoup soup;
  // A vertex line has at least 6 bytes: a huge count in a small file reserves no more than it can hold.
  soup.points.reserve(static_cast<std::size_t>(std::min(n_vertices, static_cast<long long>(text.size() / 6 + 1))));
  for (long long v = 0; v < n_vertices; ++v) {
    if (!lines.next(line))
      refuse(path, "file ends after " + std::to_string(v) + " of " + std::to_string(n_vertices) + " vertices");
    Vec3 p;
    if (!parse_point(line, p)) refuse(path, at_line(lines) + "cannot read the coordinates of vertex " + std::to_string(v));
    soup.points.push_back(p);
  }
  for (long long f = 0; f < n_faces; ++f) {
    if (!lines.next(line))
      refuse(path, "file ends after " + std::to_string(f) + " of " + std::to_string(n_faces) + " faces");
    long long size = 0;
    if (!parse_number(next_token(line), size) || size < 0)
      refuse(path, at_line(lines) + "cannot read the size of face " + std::to_string(f));
    for (long long k = 0; k < size; ++k) {
      long long index = 0;
      if (!parse_number(next_token(line), index))
        refuse(path, at_line(lines) + "cannot read vertex " + std::to_string(k) + " of face " + std::to_string(f));
      soup.indices.push_back(index);
    }
    soup.end_face();
  }
  return soup;
}

// STL is a triangle soup: corners with identical coordinates become one vertex, numbered in order
// of first appearance (-0 and 0 are the same; NaN corners stay apart, to be refused by name).
class Welder {
 public:
  explicit Welder(PolygonSoup& soup) : soup_(soup) {}
  void add_corner(Vec3 p) {
    for (int i = 0; i < 3; ++i) p[i] += 0.0;  // -0 -> +0
    std::array<std::uint64_t, 3> key;
    std::memcpy(key.data(), p.data(), sizeof key);
    const bool nan = std::isnan(p[0]) || std::isnan(p[1]) || std::isnan(p[2]);
    auto [it, inserted] = number_.try_emplace(key, static_cast<int>(soup_.points.size()));
    if (inserted || nan) soup_.points.push_back(p);
    soup_.indices.push_back(inserted || nan ? static_cast<long long>(soup_.points.size()) - 1 : it->second);
    if (++corners_ % 3 == 0) soup_.end_face();
  }

 private:
  struct Hash {
    std::size_t operator()(const std::array<std::uint64_t, 3>& k) const {
      return std::hash<std::uint64_t>()(k[0] ^ (k[1] * 0x9E3779B97F4A7C15ull) ^ (k[2] * 0xC2B2AE3D27D4EB4Full));
    }
  };
  PolygonSoup& soup_;
  std::unordered_map<std::array<std::uint64_t, 3>, int, Hash> number_;  // looked up, never iterated
  long long corners_ = 0;
};

// Binary STL: 80-byte header, uint32 triangle count, then per triangle a normal and three corners
// (12 little-endian float32) and a 2-byte attribute. Otherwise ASCII: "vertex x y z" lines.
PolygonSoup parse_stl(const std::string& path) {
  const FileBytes file(path);
  const std::string_view bytes = file.view();
  PolygonSoup soup;
  Welder welder(soup);
  std::uint32_t count = 0;
  if (bytes.size() >= 84) std::memcpy(&count, bytes.data() + 80, 4);
  if (bytes.size() >= 84 && bytes.size() == 84 + 50ull * count) {
    for (std::uint32_t t = 0; t < count; ++t)
      for (int k = 0; k < 3; ++k) {
        float p[3];
        std::memcpy(p, bytes.data() + 84 + 50ull * t + 12 * (k + 1), sizeof p);
        welder.add_corner(Vec3(p[0], p[1], p[2]));
      }
    return soup;
  }
  if (bytes.compare(0, 5, "solid") != 0 || bytes.find('\0') != std::string_view::npos)
    refuse(path, "not an STL file (neither ASCII 'solid' nor binary with a matching triangle count)");
  Lines lines(bytes);
  std::string_view line;
  while (lines.next(line)) {
    if (next_token(line) != "vertex") continue;
    Vec3 p;
    if (!parse_point(line, p)) refuse(path, at_line(lines) + "cannot read the coordinates of a vertex");
    welder.add_corner(p);
  }
  if (soup.indices.size() % 3 != 0) refuse(path, "a facet does not have 3 vertices");
  return soup;
}

// ASCII PLY: the header's elements in order; x, y, z of `vertex` and the `vertex_indices` (or
// `vertex_index`) list of `face` are kept, every other property and element is skipped.
PolygonSoup parse_ascii_ply(const std::string& path, std::string_view text) {
  struct Property {
    std::string name;
    bool list = false;
  };
  struct Element {
    std::string name;
    long long count = 0;
    std::vector<Property> properties;
  };
  std::vector<Element> elements;
  Lines lines(text);
  std::string_view line;
  while (true) {
    if (!lines.next(line)) refuse(path, "PLY header has no end_header");
    const std::string_view keyword = next_token(line);
    if (keyword == "end_header") break;
    if (keyword == "element") {
      Element e;
      e.name = next_token(line);
      if (!parse_number(next_token(line), e.count) || e.count < 0)
        refuse(path, at_line(lines) + "cannot read the count of element '" + e.name + "'");
      elements.push_back(e);
    } else if (keyword == "property") {
      if (elements.empty()) refuse(path, at_line(lines) + "property before any element");
      Property p;
      std::string_view token = next_token(line);
      if (token == "list") {
        p.list = true;
        next_token(line);  // count type
        next_token(line);  // item type
      }
      p.name = next_token(line);
      elements.back().properties.push_back(p);
    }
  }
  // An element without properties takes no numbers: reading its count (up to 2^63) of them would hang.
  for (const Element& e : elements)
    if (e.count > 0 && e.properties.empty()) refuse(path, "PLY element '" + e.name + "' has no properties");
  // The body: numbers separated by blanks and line breaks, element after element.
  std::string_view body = text.substr(std::min(text.find('\n', text.find("end_header")), text.size()));
  auto number = [&](const std::string& what) {
    double value = 0;
    if (!parse_number(next_token(body), value))
      refuse(path, "cannot read " + what + " (file ends early, or not a number)");
    return value;
  };
  // List sizes and vertex numbers must be whole numbers that fit (casting anything else is
  // undefined); a list size also must not be negative.
  auto integer = [&](const std::string& what, double least) {
    const double value = number(what);
    if (!(value >= least && value < 0x1p62) || value != std::floor(value)) {
      std::ostringstream shown;
      shown << value;
      refuse(path, "cannot read " + what + " (" + shown.str() + " is not " +
                       (least == 0 ? "a list size)" : "a vertex number)"));
    }
    return static_cast<long long>(value);
  };
  PolygonSoup soup;
  for (const Element& e : elements)
    for (long long i = 0; i < e.count; ++i) {
      const std::string what = e.name + " " + std::to_string(i);
      Vec3 p(0, 0, 0);
      for (const Property& property : e.properties) {
        if (!property.list) {
          const double value = number(what);
          const int axis = property.name == "x" ? 0 : property.name == "y" ? 1 : property.name == "z" ? 2 : -1;
          if (e.name == "vertex" && axis >= 0) p[axis] = value;
          continue;
        }
        const long long size = integer("the list size of " + what, 0);
        const bool corners = e.name == "face" && (property.name == "vertex_indices" || property.name == "vertex_index");
        for (long long k = 0; k < size; ++k) {
          if (corners) {
            soup.indices.push_back(integer(what, -0x1p62));
          } else {
            number(what);
          }
        }
        if (corners) soup.end_face();
      }
      if (e.name == "vertex") soup.points.push_back(p);
    }
  return soup;
}

// ---------------------------------------------------------------------------------------------
// OpenMesh readers (binary PLY, binary OFF)

// Captures what a reader reports: points and faces, nothing else.
class SoupImporter : public OpenMesh::IO::BaseImporter {
 public:
  explicit SoupImporter(PolygonSoup& soup) : soup_(soup) {}

  OpenMesh::VertexHandle add_vertex(const OpenMesh::Vec3f& p) override { return add_vertex(Vec3(p)); }
  OpenMesh::VertexHandle add_vertex(const OpenMesh::Vec3d& p) override {
    soup_.points.push_back(p);
    return OpenMesh::VertexHandle(static_cast<int>(soup_.points.size()) - 1);
  }
  OpenMesh::VertexHandle add_vertex() override { return add_vertex(Vec3(0, 0, 0)); }
  void set_point(OpenMesh::VertexHandle v, const OpenMesh::Vec3f& p) override {
    if (v.idx() >= 0 && v.idx() < static_cast<int>(soup_.points.size())) soup_.points[v.idx()] = Vec3(p);
  }
  OpenMesh::FaceHandle add_face(const VHandles& vertices) override {
    for (auto v : vertices) soup_.indices.push_back(v.idx());
    soup_.end_face();
    return OpenMesh::FaceHandle(soup_.n_faces() - 1);
  }
  std::size_t n_vertices() const override { return soup_.points.size(); }
  std::size_t n_faces() const override { return static_cast<std::size_t>(soup_.n_faces()); }
  std::size_t n_edges() const override { return 0; }

  // Everything else a reader may report (edges, normals, colours, texture coordinates) is dropped.
  OpenMesh::HalfedgeHandle add_edge(OpenMesh::VertexHandle, OpenMesh::VertexHandle) override { return OpenMesh::HalfedgeHandle(); }
  OpenMesh::FaceHandle add_face(OpenMesh::HalfedgeHandle) override { return OpenMesh::FaceHandle(); }
  void add_face_texcoords(OpenMesh::FaceHandle, OpenMesh::VertexHandle, const std::vector<OpenMesh::Vec2f>&) override {}
  void add_face_texcoords(OpenMesh::FaceHandle, OpenMesh::VertexHandle, const std::vector<OpenMesh::Vec3f>&) override {}
  void set_face_texindex(OpenMesh::FaceHandle, int) override {}
  void set_halfedge(OpenMesh::VertexHandle, OpenMesh::HalfedgeHandle) override {}
  void set_normal(OpenMesh::VertexHandle, const OpenMesh::Vec3f&) override {}
  void set_normal(OpenMesh::VertexHandle, const OpenMesh::Vec3d&) override {}
  void set_color(OpenMesh::VertexHandle, const OpenMesh::Vec3uc&) override {}
  void set_color(OpenMesh::VertexHandle, const OpenMesh::Vec4uc&) override {}
  void set_color(OpenMesh::VertexHandle, const OpenMesh::Vec3f&) override {}
  void set_color(OpenMesh::VertexHandle, const OpenMesh::Vec4f&) override {}
  void set_texcoord(OpenMesh::VertexHandle, const OpenMesh::Vec2f&) override {}
  void set_status(OpenMesh::VertexHandle, const OpenMesh::Attributes::StatusInfo&) override {}
  void set_next(OpenMesh::HalfedgeHandle, OpenMesh::HalfedgeHandle) override {}
  void set_face(OpenMesh::HalfedgeHandle, OpenMesh::FaceHandle) override {}
  void request_face_texcoords2D() override {}
  void set_texcoord(OpenMesh::HalfedgeHandle, const OpenMesh::Vec2f&) override {}
  void set_texcoord(OpenMesh::VertexHandle, const OpenMesh::Vec3f&) override {}
  void set_texcoord(OpenMesh::HalfedgeHandle, const OpenMesh::Vec3f&) override {}
  void set_status(OpenMesh::HalfedgeHandle, const OpenMesh::Attributes::StatusInfo&) override {}
  void set_color(OpenMesh::EdgeHandle, const OpenMesh::Vec3uc&) override {}
  void set_color(OpenMesh::EdgeHandle, const OpenMesh::Vec4uc&) override {}
  void set_color(OpenMesh::EdgeHandle, const OpenMesh::Vec3f&) override {}
  void set_color(OpenMesh::EdgeHandle, const OpenMesh::Vec4f&) override {}
  void set_status(OpenMesh::EdgeHandle, const OpenMesh::Attributes::StatusInfo&) override {}
  void set_normal(OpenMesh::FaceHandle, const OpenMesh::Vec3f&) override {}
  void set_normal(OpenMesh::FaceHandle, const OpenMesh::Vec3d&) override {}
  void set_color(OpenMesh::FaceHandle, const OpenMesh::Vec3uc&) override {}
  void set_color(OpenMesh::FaceHandle, const OpenMesh::Vec4uc&) override {}
  void set_color(OpenMesh::FaceHandle, const OpenMesh::Vec3f&) override {}
  void set_color(OpenMesh::FaceHandle, const OpenMesh::Vec4f&) override {}
  void set_status(OpenMesh::FaceHandle, const OpenMesh::Attributes::StatusInfo&) override {}
  void add_texture_information(int, std::string) override {}

 private:
  PolygonSoup& soup_;
};

PolygonSoup read_with_openmesh(const std::string& path, const std::string& format) {
  PolygonSoup soup;
  SoupImporter importer(soup);
  OpenMesh::IO::Options options;
  bool read = false;
  {
    QuietOpenMesh quiet;
    read = OpenMesh::IO::IOManager().read(path, importer, options);
  }
  if (!read) refuse(path, "cannot read as " + format + " (malformed or truncated file)");
  return soup;
}

// OpenMesh's binary PLY reader trusts the header: it loops forever when end_header is missing and
// corrupts its heap on an unknown property type (both found by fuzzing). So only a well-formed
// header reaches it: "ply", a binary format line, then comment, obj_info, element and property
// lines (known types, element counts that are numbers) up to end_header.
void check_binary_ply_header(const std::string& path, std::string_view magic, std::string_view format_line,
                             std::istream& rest) {
  auto is = [](std::string_view line, std::initializer_list<std::string_view> tokens) {
    for (std::string_view token : tokens)
      if (next_token(line) != token) return false;
    return next_token(line).empty();
  };
  if (!is(magic, {"ply"})) refuse(path, "cannot read as PLY (the first line is not 'ply')");
  if (!is(format_line, {"format", "binary_little_endian", "1.0"}) && !is(format_line, {"format", "binary_big_endian", "1.0"}))
    refuse(path, "cannot read as PLY (line 2 is not 'format ascii|binary_little_endian|binary_big_endian 1.0')");
  static const std::set<std::string_view> types = {"char",  "uchar",  "short",   "ushort",  "int",     "uint",
                                                   "float", "double", "int8",    "uint8",   "int16",   "uint16",
                                                   "int32", "uint32", "float32", "float64"};
  bool element = false;
  int number = 2;
  for (std::string text; std::getline(rest, text);) {
    std::string_view line = text;
    const std::string problem = "cannot read as PLY (header line " + std::to_string(++number) + ": ";
    const std::string_view keyword = next_token(line);
    if (keyword == "end_header" && next_token(line).empty()) return;
    if (keyword == "comment" || keyword == "obj_info") continue;
    if (keyword == "element") {
      long long count = 0;
      if (next_token(line).empty() || !parse_number(next_token(line), count) || count < 0 || !next_token(line).empty())
        refuse(path, problem + "not 'element NAME COUNT')");
      element = true;
    } else if (keyword == "property") {
      if (!element) refuse(path, problem + "a property before any element)");
      std::string_view type = next_token(line);
      if (type == "list" && !types.count(next_token(line))) refuse(path, problem + "unknown list size type)");
      if (type == "list") type = next_token(line);
      if (!types.count(type) || next_token(line).empty() || !next_token(line).empty())
        refuse(path, problem + "not 'property TYPE NAME' with a known TYPE)");
    } else {
      refuse(path, problem + "unknown keyword)");
    }
  }
  refuse(path, "PLY header has no end_header");
}

// ---------------------------------------------------------------------------------------------
// Dispatch by extension

std::string lowercase_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

PolygonSoup read_soup(const std::string& path) {
  std::error_code error;
  const auto status = std::filesystem::status(path, error);
  if (!std::filesystem::exists(status)) refuse(path, "no such file");
  if (std::filesystem::is_directory(status)) refuse(path, "is a directory, not a mesh file");
  const std::string ext = lowercase_extension(path);
  if (ext == ".obj") return parse_obj(path, read_text(path).view());
  if (ext == ".off") {
    std::ifstream in(path, std::ios::binary);
    std::string header;
    std::getline(in, header);
    if (header.find("BINARY") != std::string::npos) return read_with_openmesh(path, "binary OFF");
    return parse_off(path, read_text(path).view());
  }
  if (ext == ".ply") {
    std::ifstream in(path, std::ios::binary);
    std::string magic, format_line;
    std::getline(in, magic);
    std::getline(in, format_line);
    if (magic.rfind("ply", 0) == 0 && format_line.rfind("format ascii", 0) == 0)
      return parse_ascii_ply(path, read_text(path).view());
    check_binary_ply_header(path, magic, format_line, in);
    return read_with_openmesh(path, "PLY");
  }
  if (ext == ".stl") return parse_stl(path);
  refuse(path, "unknown mesh format '" + ext + "' (expected .obj, .off, .ply or .stl)");
}

// ---------------------------------------------------------------------------------------------
// Checks

void check_points(const std::string& path, const PolygonSoup& soup) {
  for (std::size_t v = 0; v < soup.points.size(); ++v) {
    const Vec3& p = soup.points[v];
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
      refuse(path, "vertex " + std::to_string(v) + " has a non-finite coordinate " + describe_point(p));
  }
}

// Each face has >= 3 vertices, all existing and distinct.
void check_face_indices(const std::string& path, const PolygonSoup& soup) {
  const long long n = static_cast<long long>(soup.points.size());
  std::vector<int> seen(soup.points.size(), -1);  // face that last used each vertex
  for (int f = 0; f < soup.n_faces(); ++f) {
    if (soup.face_size(f) < 3)
      refuse(path, describe_face(soup, f) + " has " + std::to_string(soup.face_size(f)) +
                       " vertices; a face needs at least 3");
    for (int k = 0; k < soup.face_size(f); ++k) {
      const long long v = soup.corner(f, k);
      if (v < 0 || v >= n)
        refuse(path, describe_face(soup, f) + " refers to vertex " + std::to_string(v) +
                         (n ? ", but vertices are 0.." + std::to_string(n - 1) : ", but there are no vertices"));
      if (seen[v] == f) refuse(path, describe_face(soup, f) + " uses vertex " + std::to_string(v) + " twice");
      seen[v] = f;
    }
  }
}

// Fan triangulation (v0, vk, vk+1) of every face, in file order.
struct Triangles {
  std::vector<std::array<int, 3>> corners;
  std::vector<int> face;  // file face of each triangle
};

Triangles triangulate(const PolygonSoup& soup) {
  Triangles t;
  t.corners.reserve(soup.indices.size() - 2 * static_cast<std::size_t>(soup.n_faces()));
  t.face.reserve(t.corners.capacity());
  for (int f = 0; f < soup.n_faces(); ++f)
    for (int k = 1; k + 1 < soup.face_size(f); ++k) {
      t.corners.push_back({static_cast<int>(soup.corner(f, 0)), static_cast<int>(soup.corner(f, k)),
                           static_cast<int>(soup.corner(f, k + 1))});
      t.face.push_back(f);
    }
  return t;
}

// A face is of zero area when its area is at most 1e-12 times the squared diagonal of the bounding
// box of the used vertices: relative, so a whole mesh at the 1e-30 scale is fine, but a 1e-30-sized
// triangle in a unit-sized mesh is refused (its frame and edge weights would be noise).
void check_areas(const std::string& path, const PolygonSoup& soup, const Triangles& triangles) {
  Vec3 lo(HUGE_VAL, HUGE_VAL, HUGE_VAL), hi = -lo;
  for (const auto& t : triangles.corners)
    for (int v : t) {
      lo.minimize(soup.points[v]);
      hi.maximize(soup.points[v]);
    }
  const double tolerance = 2e-12 * (hi - lo).sqrnorm();  // on twice the area
  for (std::size_t i = 0; i < triangles.corners.size(); ++i) {
    const auto& t = triangles.corners[i];
    const Vec3 &a = soup.points[t[0]], &b = soup.points[t[1]], &c = soup.points[t[2]];
    if (cross(b - a, c - a).norm() <= tolerance) {
      const int f = triangles.face[i];
      std::string problem = describe_face(soup, f) + " has zero area";
      if (soup.face_size(f) > 3)
        problem += " (its triangle " + std::to_string(t[0]) + " " + std::to_string(t[1]) + " " +
                   std::to_string(t[2]) + ")";
      refuse(path, problem + "; LoadOptions::allow_zero_area keeps such faces");
    }
  }
}

// Halfedge h = 3 t + k of triangle t goes from corner k to corner k + 1.
int from(const Triangles& t, int h) { return t.corners[h / 3][h % 3]; }
int to(const Triangles& t, int h) { return t.corners[h / 3][(h % 3 + 1) % 3]; }
int prev(int h) { return h - h % 3 + (h % 3 + 2) % 3; }

// Halfedges grouped by a vertex (compressed rows, halfedges ascending within each row).
struct Rows {
  std::vector<int> start, halfedges;
  template <class Key>
  Rows(int n_vertices, int n_halfedges, Key key) : start(n_vertices + 1, 0), halfedges(n_halfedges) {
    for (int h = 0; h < n_halfedges; ++h) ++start[key(h) + 1];
    for (int v = 0; v < n_vertices; ++v) start[v + 1] += start[v];
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (int h = 0; h < n_halfedges; ++h) halfedges[fill[key(h)]++] = h;
  }
};

// Every edge has at most two faces, and two faces on an edge use it in opposite directions.
// Returns the opposite of every halfedge (-1 on borders). Linear time: halfedges are bucketed by
// their start and end vertex, and each vertex's outgoing halfedges are matched with a stamp array.
std::vector<int> check_edges(const std::string& path, const PolygonSoup& soup, const Triangles& t,
                             const Rows& out) {
  const int n_vertices = static_cast<int>(soup.points.size());
  const int n_halfedges = static_cast<int>(3 * t.corners.size());
  const Rows in(n_vertices, n_halfedges, [&](int h) { return to(t, h); });
  std::vector<int> opposite(n_halfedges, -1);
  std::vector<int> stamp(n_vertices, -1), first(n_vertices, -1);  // per target of the current vertex
  int bad = n_halfedges, bad_first = -1;  // the earliest halfedge repeating an earlier one
  for (int u = 0; u < n_vertices; ++u) {
    for (int i = out.start[u]; i < out.start[u + 1]; ++i) {
      const int h = out.halfedges[i], w = to(t, h);
      if (stamp[w] == u) {
        if (h < bad) bad = h, bad_first = first[w];
      } else {
        stamp[w] = u;
        first[w] = h;
      }
    }
    for (int i = in.start[u]; i < in.start[u + 1]; ++i) {  // g = w -> u meets u -> w
      const int g = in.halfedges[i], w = from(t, g);
      if (stamp[w] == u && opposite[first[w]] < 0 && opposite[g] < 0) {
        opposite[g] = first[w];
        opposite[first[w]] = g;
      }
    }
  }
  if (bad == n_halfedges) return opposite;

  const int u = from(t, bad), w = to(t, bad);
  int faces_on_edge = 0;
  for (int i = out.start[u]; i < out.start[u + 1]; ++i) faces_on_edge += to(t, out.halfedges[i]) == w;
  for (int i = in.start[u]; i < in.start[u + 1]; ++i) faces_on_edge += from(t, in.halfedges[i]) == w;
  const int f = t.face[bad / 3], g = t.face[bad_first / 3];
  const std::string edge = std::to_string(u) + "-" + std::to_string(w);
  auto sorted = [&](int triangle) {
    auto c = t.corners[triangle];
    std::sort(c.begin(), c.end());
    return c;
  };
  if (faces_on_edge > 2)
    refuse(path, "non-manifold edge " + edge + " (" + std::to_string(faces_on_edge) + " faces): " +
                     describe_face(soup, f) + " uses it like face " + std::to_string(g));
  if (sorted(bad / 3) == sorted(bad_first / 3))
    refuse(path, describe_face(soup, f) + " duplicates face " + std::to_string(g));
  refuse(path, "inconsistent orientation: " + describe_face(soup, f) + " and face " + std::to_string(g) +
                   " both use edge " + edge + " in the same direction");
}

// The faces around every vertex form a single fan (no bow-tie or pinched vertex). Rotating about
// u, the next outgoing halfedge after h is opposite(prev(h)); an open fan starts at an outgoing
// border halfedge. Linear time: every halfedge is walked once.
void check_vertices(const std::string& path, const PolygonSoup& soup, const Triangles& t, const Rows& out,
                    const std::vector<int>& opposite) {
  const int n_vertices = static_cast<int>(soup.points.size());
  std::vector<bool> walked(opposite.size(), false);
  auto walk = [&](int h) {
    for (; h >= 0 && !walked[h]; h = opposite[prev(h)]) walked[h] = true;
  };
  for (int u = 0; u < n_vertices; ++u) {
    int fans = 0;
    for (int i = out.start[u]; i < out.start[u + 1]; ++i)  // open fans first, from their start
      if (const int h = out.halfedges[i]; opposite[h] < 0) ++fans, walk(h);
    for (int i = out.start[u]; i < out.start[u + 1]; ++i)  // then closed ones
      if (const int h = out.halfedges[i]; !walked[h]) ++fans, walk(h);
    if (fans > 1)
      refuse(path, "non-manifold vertex " + std::to_string(u) + ": its faces form " + std::to_string(fans) +
                       " separate fans (a bow-tie or pinched vertex), e.g. face " +
                       std::to_string(t.face[out.halfedges[out.start[u]] / 3]));
  }
}

TriMesh build_mesh(const std::string& path, const PolygonSoup& soup, const Triangles& triangles) {
  TriMesh mesh;
  mesh.reserve(soup.points.size(), 3 * triangles.corners.size() / 2, triangles.corners.size());
  for (const Vec3& p : soup.points) mesh.add_vertex(p);
  QuietOpenMesh quiet;
  for (std::size_t i = 0; i < triangles.corners.size(); ++i) {
    const auto& c = triangles.corners[i];
    // Cannot fail after the checks above; kept so that a gap in them is reported, not hidden.
    if (!mesh.add_face(mesh.vertex_handle(c[0]), mesh.vertex_handle(c[1]), mesh.vertex_handle(c[2])).is_valid())
      refuse(path, describe_face(soup, triangles.face[i]) + " cannot be added to the mesh");
  }
  return mesh;
}

}  // namespace

PolygonSoup read_polygon_soup(const std::string& path) { return read_soup(path); }

double mean_edge_length(const TriMesh& mesh) {
  double sum = 0;
  for (const auto e : mesh.edges()) sum += mesh.calc_edge_length(e);
  return mesh.n_edges() > 0 ? sum / static_cast<double>(mesh.n_edges()) : 0;
}

TriMesh load_mesh(const std::string& path, const LoadOptions& options) {
  return mesh_from_soup(path, read_soup(path), options);
}

TriMesh mesh_from_soup(const std::string& path, const PolygonSoup& soup, const LoadOptions& options) {
  if (soup.n_faces() == 0)
    refuse(path, "empty mesh: no faces (" + std::to_string(soup.points.size()) + " vertices)");
  if (static_cast<std::size_t>(soup.n_faces()) > options.max_faces)
    refuse(path, std::to_string(soup.n_faces()) + " faces is more than the limit of " +
                     std::to_string(options.max_faces) + " faces");
  check_points(path, soup);
  check_face_indices(path, soup);
  const Triangles triangles = triangulate(soup);
  if (!options.allow_zero_area) check_areas(path, soup, triangles);
  const Rows outgoing(static_cast<int>(soup.points.size()), static_cast<int>(3 * triangles.corners.size()),
                      [&](int h) { return from(triangles, h); });
  const std::vector<int> opposite = check_edges(path, soup, triangles, outgoing);
  check_vertices(path, soup, triangles, outgoing, opposite);
  return build_mesh(path, soup, triangles);
}

}  // namespace qr
