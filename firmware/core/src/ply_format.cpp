#include "ply_format.h"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <optional>
#include <sstream>
#include <vector>

namespace touchshell::ply {
namespace {

enum class Type { int8, uint8, int16, uint16, int32, uint32, float32, float64 };

std::optional<Type> type_named(std::string_view name) {
  struct Named { std::string_view name; Type type; };
  static constexpr Named kNames[] = {
      {"char", Type::int8},      {"int8", Type::int8},       {"uchar", Type::uint8},
      {"uint8", Type::uint8},    {"short", Type::int16},     {"int16", Type::int16},
      {"ushort", Type::uint16},  {"uint16", Type::uint16},   {"int", Type::int32},
      {"int32", Type::int32},    {"uint", Type::uint32},     {"uint32", Type::uint32},
      {"float", Type::float32},  {"float32", Type::float32}, {"double", Type::float64},
      {"float64", Type::float64}};
  for (const auto& n : kNames) {
    if (n.name == name) return n.type;
  }
  return std::nullopt;
}

size_t size_of(Type t) {
  switch (t) {
    case Type::int8: case Type::uint8: return 1;
    case Type::int16: case Type::uint16: return 2;
    case Type::int32: case Type::uint32: case Type::float32: return 4;
    case Type::float64: return 8;
  }
  return 0;
}

struct Property {
  std::string name;
  Type type = Type::float32;
  bool is_list = false;
  Type count_type = Type::uint8;
};

struct Element {
  std::string name;
  size_t count = 0;
  std::vector<Property> properties;
};

enum class Format { ascii, binary_little_endian, binary_big_endian };

// Reads values from the body in the file's format.
class Reader {
 public:
  Reader(std::string_view body, Format format) : body_(body), format_(format) {}

  // Throws std::runtime_error with a short reason at the end of data or on a bad token.
  double read(Type type) {
    if (format_ == Format::ascii) return read_ascii(type);
    const size_t n = size_of(type);
    if (pos_ + n > body_.size()) throw std::runtime_error("the file ends early");
    unsigned char raw[8];
    std::memcpy(raw, body_.data() + pos_, n);
    pos_ += n;
    const bool file_little = format_ == Format::binary_little_endian;
    if (file_little != (std::endian::native == std::endian::little)) std::reverse(raw, raw + n);
    switch (type) {
      case Type::int8: { int8_t v; std::memcpy(&v, raw, 1); return v; }
      case Type::uint8: return raw[0];
      case Type::int16: { int16_t v; std::memcpy(&v, raw, 2); return v; }
      case Type::uint16: { uint16_t v; std::memcpy(&v, raw, 2); return v; }
      case Type::int32: { int32_t v; std::memcpy(&v, raw, 4); return v; }
      case Type::uint32: { uint32_t v; std::memcpy(&v, raw, 4); return v; }
      case Type::float32: { float v; std::memcpy(&v, raw, 4); return v; }
      case Type::float64: { double v; std::memcpy(&v, raw, 8); return v; }
    }
    return 0;
  }

 private:
  double read_ascii(Type type) {
    while (pos_ < body_.size() && std::isspace(static_cast<unsigned char>(body_[pos_]))) ++pos_;
    if (pos_ >= body_.size()) throw std::runtime_error("the file ends early");
    const char* begin = body_.data() + pos_;
    const char* end = body_.data() + body_.size();
    double value = 0;
    std::from_chars_result r;
    if (type == Type::float32 || type == Type::float64) {
      r = std::from_chars(begin, end, value);
    } else {
      int64_t i = 0;
      r = std::from_chars(begin, end, i);
      value = static_cast<double>(i);
    }
    if (r.ec != std::errc() || (r.ptr < end && !std::isspace(static_cast<unsigned char>(*r.ptr)))) {
      const char* stop = begin;
      while (stop < end && !std::isspace(static_cast<unsigned char>(*stop)) && stop - begin < 20) ++stop;
      throw std::runtime_error(fmt::format("'{}' is not a number", std::string_view(begin, stop - begin)));
    }
    pos_ = static_cast<size_t>(r.ptr - body_.data());
    return value;
  }

  std::string_view body_;
  Format format_;
  size_t pos_ = 0;
};

struct Header {
  Format format = Format::ascii;
  std::vector<Element> elements;
  size_t body_offset = 0;
};

Result<Header> parse_header(std::string_view bytes, const std::string& name) {
  Header header;
  size_t pos = 0;
  int line_number = 0;
  bool saw_format = false;
  auto error = [&](const std::string& what) {
    return make_error(fmt::format("{}: header line {}: {}", name, line_number, what));
  };
  for (;;) {
    const size_t eol = bytes.find('\n', pos);
    if (eol == std::string_view::npos) {
      return make_error(fmt::format("{}: not a PLY file (no end_header)", name));
    }
    std::string line(bytes.substr(pos, eol - pos));
    if (!line.empty() && line.back() == '\r') line.pop_back();
    pos = eol + 1;
    ++line_number;
    std::istringstream words(line);
    std::string keyword;
    words >> keyword;
    if (line_number == 1) {
      if (keyword != "ply") return make_error(fmt::format("{}: not a PLY file (no 'ply' magic)", name));
      continue;
    }
    if (keyword == "end_header") break;
    if (keyword == "comment" || keyword == "obj_info" || keyword.empty()) continue;
    if (keyword == "format") {
      std::string format, version;
      words >> format >> version;
      if (format == "ascii") header.format = Format::ascii;
      else if (format == "binary_little_endian") header.format = Format::binary_little_endian;
      else if (format == "binary_big_endian") header.format = Format::binary_big_endian;
      else return error(fmt::format("unknown format '{}'", format));
      saw_format = true;
    } else if (keyword == "element") {
      Element e;
      long long count = -1;
      words >> e.name >> count;
      if (words.fail() || e.name.empty() || count < 0) return error("expected 'element NAME COUNT'");
      e.count = static_cast<size_t>(count);
      header.elements.push_back(std::move(e));
    } else if (keyword == "property") {
      if (header.elements.empty()) return error("property before any element");
      Property p;
      std::string type;
      words >> type;
      if (type == "list") {
        std::string count_type, item_type;
        words >> count_type >> item_type >> p.name;
        auto ct = type_named(count_type), it = type_named(item_type);
        if (!ct || !it) return error(fmt::format("unknown list types '{} {}'", count_type, item_type));
        p.is_list = true;
        p.count_type = *ct;
        p.type = *it;
      } else {
        words >> p.name;
        auto t = type_named(type);
        if (!t) return error(fmt::format("unknown type '{}'", type));
        p.type = *t;
      }
      if (p.name.empty()) return error("property without a name");
      header.elements.back().properties.push_back(std::move(p));
    } else {
      return error(fmt::format("unknown keyword '{}'", keyword));
    }
  }
  if (!saw_format) return make_error(fmt::format("{}: header has no format line", name));
  header.body_offset = pos;
  return header;
}

// Appends the triangles of one strip: alternate triangles are flipped so that all keep the
// strip's winding; repeated indices (used to join strips) make degenerate triangles, which
// are left out.
void unroll_strip(const std::vector<int64_t>& strip, std::vector<Triangle>& out) {
  size_t run_start = 0;
  for (size_t i = 0; i <= strip.size(); ++i) {
    if (i < strip.size() && strip[i] >= 0) continue;
    for (size_t k = run_start + 2; k < i; ++k) {
      const auto a = static_cast<uint32_t>(strip[k - 2]), b = static_cast<uint32_t>(strip[k - 1]),
                 c = static_cast<uint32_t>(strip[k]);
      if (a == b || b == c || a == c) continue;
      out.push_back((k - run_start) % 2 == 0 ? Triangle{a, b, c} : Triangle{b, a, c});
    }
    run_start = i + 1;
  }
}

}  // namespace

Result<TriangleMesh> parse(std::string_view bytes, const std::string& name) {
  auto header = parse_header(bytes, name);
  if (!header) return header.error();
  Reader reader(bytes.substr(header->body_offset), header->format);
  TriangleMesh mesh;
  bool saw_vertices = false;
  for (const Element& element : header->elements) {
    int x = -1, y = -1, z = -1, indices = -1;
    for (size_t i = 0; i < element.properties.size(); ++i) {
      const Property& p = element.properties[i];
      const int index = static_cast<int>(i);
      if (element.name == "vertex" && !p.is_list) {
        if (p.name == "x") x = index;
        if (p.name == "y") y = index;
        if (p.name == "z") z = index;
      }
      if ((element.name == "face" || element.name == "tristrips") && p.is_list &&
          (p.name == "vertex_indices" || p.name == "vertex_index")) {
        indices = index;
      }
    }
    if (element.name == "vertex") {
      if (x < 0 || y < 0 || z < 0) {
        return make_error(fmt::format("{}: the vertex element lacks x, y or z", name));
      }
      saw_vertices = true;
      // Each record takes at least one byte: this caps what a lying count can allocate.
      mesh.positions.reserve(std::min(element.count, bytes.size()));
    }
    // Records without properties take no bytes: nothing to read however many there are.
    if (element.properties.empty()) continue;
    // Every record with a property takes at least a byte: a larger count is a lie.
    if (element.count > bytes.size()) {
      return make_error(fmt::format("{}: element {} claims {} records, more than the file's {} bytes", name,
                                    element.name, element.count, bytes.size()));
    }
    std::vector<double> values(element.properties.size());
    std::vector<int64_t> list;
    for (size_t record = 0; record < element.count; ++record) {
      try {
        for (size_t i = 0; i < element.properties.size(); ++i) {
          const Property& p = element.properties[i];
          if (!p.is_list) {
            values[i] = reader.read(p.type);
            continue;
          }
          const double count = reader.read(p.count_type);
          if (count < 0 || count > 1e7) throw std::runtime_error("implausible list length");
          const bool keep = static_cast<int>(i) == indices;
          if (keep) list.clear();
          for (size_t k = 0; k < static_cast<size_t>(count); ++k) {
            const double v = reader.read(p.type);
            if (!keep) continue;
            // -1 restarts a strip; anything else must be a vertex number.
            if (!(v == std::floor(v) && v >= -1 && v <= static_cast<double>(UINT32_MAX) - 1)) {
              throw std::runtime_error(fmt::format("vertex index {} is not a whole number in range", v));
            }
            list.push_back(static_cast<int64_t>(v));
          }
        }
      } catch (const std::runtime_error& e) {
        return make_error(fmt::format("{}: {} {} of {}: {}", name, element.name, record, element.count, e.what()));
      }
      if (element.name == "vertex") {
        mesh.positions.emplace_back(values[x], values[y], values[z]);
      } else if (indices >= 0 && element.name == "face") {
        for (int64_t v : list) {
          if (v < 0) return make_error(fmt::format("{}: face {} has a negative index", name, record));
        }
        for (size_t k = 2; k < list.size(); ++k) {
          mesh.triangles.push_back({static_cast<uint32_t>(list[0]), static_cast<uint32_t>(list[k - 1]),
                                    static_cast<uint32_t>(list[k])});
        }
      } else if (indices >= 0 && element.name == "tristrips") {
        unroll_strip(list, mesh.triangles);
      }
    }
  }
  if (!saw_vertices) return make_error(fmt::format("{}: no vertex element", name));
  return mesh;
}

std::string serialise(const TriangleMesh& mesh, bool binary) {
  const bool normals = mesh.normals.size() == mesh.positions.size() && !mesh.normals.empty();
  std::string out = fmt::format("ply\nformat {} 1.0\ncomment written by touchshell\n",
                                binary ? "binary_little_endian" : "ascii");
  out += fmt::format("element vertex {}\nproperty float x\nproperty float y\nproperty float z\n",
                     mesh.positions.size());
  if (normals) out += "property float nx\nproperty float ny\nproperty float nz\n";
  out += fmt::format("element face {}\nproperty list uchar int vertex_indices\nend_header\n",
                     mesh.triangles.size());
  static_assert(std::endian::native == std::endian::little, "the binary writer assumes a little-endian host");
  auto put = [&out](const auto& value) {
    out.append(reinterpret_cast<const char*>(&value), sizeof value);
  };
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    const auto& p = mesh.positions[i];
    if (binary) {
      put(p.x()), put(p.y()), put(p.z());
      if (normals) put(mesh.normals[i].x()), put(mesh.normals[i].y()), put(mesh.normals[i].z());
    } else {
      // 9 significant digits round-trip any float exactly.
      out += fmt::format("{:.9g} {:.9g} {:.9g}", p.x(), p.y(), p.z());
      if (normals) {
        out += fmt::format(" {:.9g} {:.9g} {:.9g}", mesh.normals[i].x(), mesh.normals[i].y(), mesh.normals[i].z());
      }
      out += '\n';
    }
  }
  for (const Triangle& t : mesh.triangles) {
    if (binary) {
      put(uint8_t{3});
      for (uint32_t v : t) put(static_cast<int32_t>(v));
    } else {
      out += fmt::format("3 {} {} {}\n", t[0], t[1], t[2]);
    }
  }
  return out;
}

}  // namespace touchshell::ply
