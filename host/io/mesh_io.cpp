// handsynth: mesh files (PLY, OBJ, NPY) and their readers.
#include "host/io/mesh_io.h"

#include "host/util/checked.h"
#include "host/util/error.h"
#include "host/util/file_util.h"

#include <algorithm>
#include <cassert>
#include <charconv>
#include <cstring>
#include <limits>
#include <string_view>
#include <system_error>

// The binary formats are little-endian and we copy floats and ints with memcpy.
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "mesh_io.cpp assumes a little-endian host"
#endif

namespace hs {
namespace {

constexpr size_t kPlyVertexBytes = 6 * sizeof(float) + 1; // x y z nx ny nz part
constexpr size_t kPlyFaceBytes = 1 + 3 * sizeof(int32_t); // count + 3 indices

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw Error(path + ": " + what);
}

std::string plyHeader(size_t vertex_count, size_t triangle_count) {
  return "ply\n"
         "format binary_little_endian 1.0\n"
         "comment handsynth mesh\n"
         "element vertex " +
         std::to_string(vertex_count) +
         "\n"
         "property float x\n"
         "property float y\n"
         "property float z\n"
         "property float nx\n"
         "property float ny\n"
         "property float nz\n"
         "property uchar part\n"
         "element face " +
         std::to_string(triangle_count) +
         "\n"
         "property list uchar int vertex_indices\n"
         "end_header\n";
}

void appendFloat(std::string& out, float value) {
  char buf[32];
  // Shortest representation that reads back to the same float.
  auto [ptr, ec] = std::to_chars(buf, buf + sizeof(buf), value);
  assert(ec == std::errc());
  (void)ec;
  out.append(buf, ptr);
}

void appendUint(std::string& out, size_t value) {
  char buf[24];
  auto [ptr, ec] = std::to_chars(buf, buf + sizeof(buf), value);
  assert(ec == std::errc());
  (void)ec;
  out.append(buf, ptr);
}

// Splits off the next whitespace-separated token of `line`; empty when none is left.
std::string_view nextToken(std::string_view& line) {
  size_t begin = line.find_first_not_of(" \t");
  if (begin == std::string_view::npos) {
    line = {};
    return {};
  }
  size_t end = line.find_first_of(" \t", begin);
  if (end == std::string_view::npos) end = line.size();
  std::string_view token = line.substr(begin, end - begin);
  line.remove_prefix(end);
  return token;
}

bool parseFloat(std::string_view text, float& value) {
  if (text.empty()) return false;
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, value);
  return ec == std::errc() && ptr == end;
}

bool parseLong(std::string_view text, long long& value) {
  if (text.empty()) return false;
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, value);
  return ec == std::errc() && ptr == end;
}

// Resolves a 1-based (or negative, relative) OBJ index against `count` items; -1 if invalid.
long long resolveObjIndex(long long index, size_t count) {
  long long n = static_cast<long long>(count);
  if (index > 0 && index <= n) return index - 1;
  if (index < 0 && -index <= n) return n + index;
  return -1;
}

} // namespace

void writePly(const std::string& path, const MeshView& mesh) {
  // PLY indices are signed 32-bit.
  if (mesh.vertex_count > static_cast<size_t>(std::numeric_limits<int32_t>::max()))
    fail(path, "too many vertices for PLY");
  std::string header = plyHeader(mesh.vertex_count, mesh.triangle_count);
  std::string buffer;
  size_t total =
      header.size() + mesh.vertex_count * kPlyVertexBytes + mesh.triangle_count * kPlyFaceBytes;
  buffer.reserve(total);
  buffer += header;
  size_t offset = buffer.size();
  buffer.resize(total);
  char* out = &buffer[offset];
  for (size_t i = 0; i < mesh.vertex_count; ++i) {
    std::memcpy(out, mesh.positions + 3 * i, 3 * sizeof(float));
    std::memcpy(out + 12, mesh.normals + 3 * i, 3 * sizeof(float));
    out[24] = static_cast<char>(mesh.part_ids[i]);
    out += kPlyVertexBytes;
  }
  for (size_t t = 0; t < mesh.triangle_count; ++t) {
    out[0] = 3;
    for (int k = 0; k < 3; ++k) {
      uint32_t index = mesh.indices[3 * t + k];
      assert(index < mesh.vertex_count);
      int32_t value = static_cast<int32_t>(index);
      std::memcpy(out + 1 + 4 * k, &value, sizeof(value));
    }
    out += kPlyFaceBytes;
  }
  assert(out == buffer.data() + buffer.size());
  AtomicFile file(path);
  file.write(buffer);
  file.commit();
}

void writeObj(const std::string& path, const MeshView& mesh) {
  std::string buffer;
  // Rough guess (shortest floats are at most ~15 chars); avoids most regrowth.
  buffer.reserve(64 + mesh.vertex_count * 2 * 48 + mesh.triangle_count * 40);
  buffer += "# handsynth mesh\n";
  auto appendLines = [&](const char* tag, const float* values) {
    for (size_t i = 0; i < mesh.vertex_count; ++i) {
      buffer += tag;
      for (int k = 0; k < 3; ++k) {
        buffer += ' ';
        appendFloat(buffer, values[3 * i + size_t(k)]);
      }
      buffer += '\n';
    }
  };
  appendLines("v", mesh.positions);
  appendLines("vn", mesh.normals);
  for (size_t t = 0; t < mesh.triangle_count; ++t) {
    buffer += 'f';
    for (int k = 0; k < 3; ++k) {
      size_t index = static_cast<size_t>(mesh.indices[3 * t + k]) + 1;
      buffer += ' ';
      appendUint(buffer, index);
      buffer += "//";
      appendUint(buffer, index);
    }
    buffer += '\n';
  }
  AtomicFile file(path);
  file.write(buffer);
  file.commit();
}

MeshData readPly(const std::string& path) {
  std::string contents = readFile(path);
  std::string_view rest(contents);
  size_t line_number = 0;
  // Next header line, skipping comments; fails if the header ends without end_header.
  auto nextLine = [&]() -> std::string_view {
    for (;;) {
      size_t end = rest.find('\n');
      if (end == std::string_view::npos) fail(path, "PLY header has no end_header");
      std::string_view line = rest.substr(0, end);
      rest.remove_prefix(end + 1);
      ++line_number;
      if (line_number > 1 && (line.substr(0, 8) == "comment " || line == "comment" ||
                              line.substr(0, 9) == "obj_info "))
        continue;
      return line;
    }
  };
  auto expectLine = [&](std::string_view wanted) {
    std::string_view line = nextLine();
    if (line != wanted)
      fail(path, "unsupported PLY header line " + std::to_string(line_number) + " '" +
                     std::string(line) + "' (expected '" + std::string(wanted) + "')");
  };
  auto elementCount = [&](std::string_view prefix) {
    std::string_view line = nextLine();
    size_t count = 0;
    if (line.substr(0, prefix.size()) != prefix || !parseSize(line.substr(prefix.size()), count))
      fail(path, "unsupported PLY header line " + std::to_string(line_number) + " '" +
                     std::string(line) + "' (expected '" + std::string(prefix) + "<count>')");
    return count;
  };

  if (rest.substr(0, 4) != "ply\n") fail(path, "not a PLY file (bad magic)");
  expectLine("ply");
  expectLine("format binary_little_endian 1.0");
  size_t vertex_count = elementCount("element vertex ");
  for (const char* name : {"x", "y", "z", "nx", "ny", "nz"})
    expectLine(std::string("property float ") + name);
  expectLine("property uchar part");
  size_t face_count = elementCount("element face ");
  expectLine("property list uchar int vertex_indices");
  expectLine("end_header");

  size_t header_size = contents.size() - rest.size();
  size_t vertex_bytes = 0, face_bytes = 0;
  if (!mulSize(vertex_count, kPlyVertexBytes, vertex_bytes) ||
      !mulSize(face_count, kPlyFaceBytes, face_bytes) ||
      vertex_bytes > std::numeric_limits<size_t>::max() - face_bytes)
    fail(path, "PLY element counts too large");
  size_t expected = vertex_bytes + face_bytes;
  if (rest.size() != expected)
    fail(path, "PLY body is " + std::to_string(rest.size()) + " bytes, expected " +
                   std::to_string(expected) + " (" + std::to_string(vertex_count) + " vertices, " +
                   std::to_string(face_count) + " faces)" +
                   (rest.size() < expected ? ": truncated" : ": trailing data"));
  if (vertex_count > static_cast<size_t>(std::numeric_limits<int32_t>::max()))
    fail(path, "too many PLY vertices");

  MeshData mesh;
  mesh.positions.resize(3 * vertex_count);
  mesh.normals.resize(3 * vertex_count);
  mesh.part_ids.resize(vertex_count);
  mesh.indices.resize(3 * face_count);
  const char* in = contents.data() + header_size;
  for (size_t i = 0; i < vertex_count; ++i) {
    std::memcpy(&mesh.positions[3 * i], in, 3 * sizeof(float));
    std::memcpy(&mesh.normals[3 * i], in + 12, 3 * sizeof(float));
    mesh.part_ids[i] = static_cast<uint8_t>(in[24]);
    in += kPlyVertexBytes;
  }
  for (size_t t = 0; t < face_count; ++t) {
    if (static_cast<unsigned char>(in[0]) != 3)
      fail(path, "PLY face " + std::to_string(t) + " has " +
                     std::to_string(static_cast<unsigned char>(in[0])) +
                     " vertices (only triangles are supported)");
    for (int k = 0; k < 3; ++k) {
      int32_t value;
      std::memcpy(&value, in + 1 + 4 * k, sizeof(value));
      if (value < 0 || static_cast<size_t>(value) >= vertex_count)
        fail(path, "PLY face " + std::to_string(t) + " has vertex index " + std::to_string(value) +
                       " out of range [0, " + std::to_string(vertex_count) + ")");
      mesh.indices[3 * t + k] = static_cast<uint32_t>(value);
    }
    in += kPlyFaceBytes;
  }
  return mesh;
}

MeshData readObj(const std::string& path) {
  std::string contents = readFile(path);
  MeshData mesh;
  std::string_view rest(contents);
  size_t line_number = 0;
  while (!rest.empty()) {
    size_t end = rest.find('\n');
    std::string_view line = rest.substr(0, end);
    rest.remove_prefix(end == std::string_view::npos ? rest.size() : end + 1);
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    auto bad = [&](const std::string& what) {
      fail(path, "line " + std::to_string(line_number) + ": " + what);
    };

    std::string_view keyword = nextToken(line);
    if (keyword.empty() || keyword[0] == '#') continue;
    if (keyword == "v" || keyword == "vn") {
      std::vector<float>& out = keyword == "v" ? mesh.positions : mesh.normals;
      for (int k = 0; k < 3; ++k) {
        float value;
        std::string_view token = nextToken(line);
        if (!parseFloat(token, value))
          bad("bad number '" + std::string(token) + "' in '" + std::string(keyword) + "' line");
        out.push_back(value);
      }
      // A fourth 'w' component on v lines is legal OBJ but not something we can keep.
      if (!nextToken(line).empty()) bad("expected 3 numbers after '" + std::string(keyword) + "'");
    } else if (keyword == "f") {
      size_t vertex_total = mesh.positions.size() / 3, normal_total = mesh.normals.size() / 3;
      for (int k = 0; k < 3; ++k) {
        std::string_view token = nextToken(line);
        if (token.empty()) bad("face has fewer than 3 vertices (only triangles are supported)");
        // a//c or a/b/c; the normal index must name the same vertex as the position index.
        size_t slash1 = token.find('/');
        size_t slash2 = slash1 == std::string_view::npos ? slash1 : token.find('/', slash1 + 1);
        if (slash2 == std::string_view::npos)
          bad("face vertex '" + std::string(token) + "' has no normal index (expected a//a)");
        std::string_view texture = token.substr(slash1 + 1, slash2 - slash1 - 1);
        long long v_raw = 0, n_raw = 0, t_raw = 0;
        if (!parseLong(token.substr(0, slash1), v_raw) ||
            !parseLong(token.substr(slash2 + 1), n_raw) ||
            (!texture.empty() && !parseLong(texture, t_raw)))
          bad("bad face vertex '" + std::string(token) + "'");
        long long v = resolveObjIndex(v_raw, vertex_total);
        long long n = resolveObjIndex(n_raw, normal_total);
        if (v < 0) bad("vertex index " + std::to_string(v_raw) + " out of range");
        if (n < 0) bad("normal index " + std::to_string(n_raw) + " out of range");
        if (v != n)
          bad("face vertex '" + std::string(token) +
              "' uses a normal index different from its vertex index");
        mesh.indices.push_back(static_cast<uint32_t>(v));
      }
      if (!nextToken(line).empty())
        bad("face has more than 3 vertices (only triangles are supported)");
    } else if (keyword == "vt" || keyword == "o" || keyword == "g" || keyword == "s" ||
               keyword == "mtllib" || keyword == "usemtl") {
      continue; // harmless, nothing in MeshData to keep them in
    } else {
      bad("unsupported OBJ statement '" + std::string(keyword) + "'");
    }
  }
  if (mesh.positions.size() != mesh.normals.size())
    fail(path, std::to_string(mesh.positions.size() / 3) + " vertices but " +
                   std::to_string(mesh.normals.size() / 3) +
                   " normals (expected one normal per vertex)");
  return mesh;
}

} // namespace hs
