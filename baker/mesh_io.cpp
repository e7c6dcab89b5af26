// PLY reading/writing and OBJ writing.
#include "pneuma/baker/mesh_io.hpp"

#include <cmath>
#include <cstdio>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <sstream>

#include "pneuma/baker/io.hpp"

namespace pneuma::baker {
namespace {

// A value read from a file, for an error message: %g, so 4e84 or nan print short and no cast is needed.
std::string number_text(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return buf;
}

enum class Type { i8, u8, i16, u16, i32, u32, f32, f64, bad };
Type parse_type(const std::string& s) {
    if (s == "char" || s == "int8") return Type::i8;
    if (s == "uchar" || s == "uint8") return Type::u8;
    if (s == "short" || s == "int16") return Type::i16;
    if (s == "ushort" || s == "uint16") return Type::u16;
    if (s == "int" || s == "int32") return Type::i32;
    if (s == "uint" || s == "uint32") return Type::u32;
    if (s == "float" || s == "float32") return Type::f32;
    if (s == "double" || s == "float64") return Type::f64;
    return Type::bad;
}
size_t type_size(Type t) {
    switch (t) {
        case Type::i8: case Type::u8: return 1;
        case Type::i16: case Type::u16: return 2;
        case Type::i32: case Type::u32: case Type::f32: return 4;
        case Type::f64: return 8;
        default: return 0;
    }
}
double read_bin(const uint8_t* p, Type t) {
    switch (t) {
        case Type::i8: return (int8_t)p[0];
        case Type::u8: return p[0];
        case Type::i16: { int16_t v; std::memcpy(&v, p, 2); return v; }
        case Type::u16: { uint16_t v; std::memcpy(&v, p, 2); return v; }
        case Type::i32: { int32_t v; std::memcpy(&v, p, 4); return v; }
        case Type::u32: { uint32_t v; std::memcpy(&v, p, 4); return v; }
        case Type::f32: { float v; std::memcpy(&v, p, 4); return v; }
        case Type::f64: { double v; std::memcpy(&v, p, 8); return v; }
        default: return 0;
    }
}

struct Property {
    std::string name;
    Type type = Type::bad;
    bool list = false;
    Type count_type = Type::bad;
};
struct Element {
    std::string name;
    uint64_t count = 0;
    std::vector<Property> props;
};

}  // namespace

Status read_ply(const std::string& path, PlyMesh& out) {
    out = PlyMesh{};
    AlignedBytes bytes;
    if (Status s = read_file(path, bytes, uint64_t(1) << 31); !s) return s;
    const uint8_t* data = bytes.data();
    const size_t size = bytes.size();
    // Header: lines up to "end_header".
    size_t pos = 0, line_no = 0;
    auto next_line = [&](std::string& line) -> bool {
        if (pos >= size) return false;
        size_t e = pos;
        while (e < size && data[e] != '\n') ++e;
        line.assign((const char*)data + pos, e - pos);
        if (!line.empty() && line.back() == '\r') line.pop_back();
        pos = e < size ? e + 1 : e;
        ++line_no;
        return true;
    };
    std::string line;
    if (!next_line(line) || line != "ply") return Status::error(path + ": not a PLY file (first line must be 'ply')");
    bool binary = false, have_format = false;
    std::vector<Element> elements;
    for (;;) {
        if (!next_line(line)) return Status::error(path + ": PLY header has no end_header");
        std::istringstream ss(line);
        std::string kw;
        ss >> kw;
        if (kw == "end_header") break;
        if (kw == "comment" || kw == "obj_info" || kw.empty()) continue;
        if (kw == "format") {
            std::string f;
            ss >> f;
            if (f == "ascii") binary = false;
            else if (f == "binary_little_endian") binary = true;
            else return Status::error(path + ":" + std::to_string(line_no) + ": PLY format '" + f + "' not supported (ascii or binary_little_endian)");
            have_format = true;
        } else if (kw == "element") {
            Element e;
            std::string count;
            ss >> e.name >> count;
            const char* c = count.c_str();
            char* end = nullptr;
            errno = 0;
            e.count = std::strtoull(c, &end, 10);
            if (!ss || count.empty() || count[0] < '0' || count[0] > '9' || *end || errno)
                return Status::error(path + ":" + std::to_string(line_no) + ": bad element line (expected: element NAME COUNT)");
            if (e.count > (uint64_t(1) << 28))
                return Status::error(path + ":" + std::to_string(line_no) + ": element '" + e.name + "' claims " + count +
                                     " items, above the limit of 2^28 (268435456)");
            elements.push_back(e);
        } else if (kw == "property") {
            if (elements.empty()) return Status::error(path + ":" + std::to_string(line_no) + ": property before any element");
            Property p;
            std::string t;
            ss >> t;
            if (t == "list") {
                std::string ct, it;
                ss >> ct >> it >> p.name;
                p.list = true;
                p.count_type = parse_type(ct);
                p.type = parse_type(it);
                if (p.count_type == Type::bad || p.count_type == Type::f32 || p.count_type == Type::f64) return Status::error(path + ":" + std::to_string(line_no) + ": bad list count type");
            } else {
                p.type = parse_type(t);
                ss >> p.name;
            }
            if (p.type == Type::bad) return Status::error(path + ":" + std::to_string(line_no) + ": unknown property type");
            elements.back().props.push_back(p);
        } else {
            return Status::error(path + ":" + std::to_string(line_no) + ": unknown PLY header keyword '" + kw + "'");
        }
    }
    if (!have_format) return Status::error(path + ": PLY header has no format line");
    // Body.
    std::istringstream text;
    if (!binary) text.str(std::string((const char*)data + pos, size - pos));
    auto value = [&](Type t, double& v) -> bool {
        if (binary) {
            const size_t n = type_size(t);
            if (pos + n > size) return false;
            v = read_bin(data + pos, t);
            pos += n;
            return true;
        }
        return (bool)(text >> v);
    };
    for (const Element& e : elements) {
        const bool is_vertex = e.name == "vertex", is_face = e.name == "face";
        // A header that lies about its counts is refused before anything is read or reserved:
        // every item needs at least this many bytes (binary: the scalar and list-count sizes;
        // ASCII: one character and a separator per value), and an element without properties
        // holds no data at all.
        if (e.count && e.props.empty())
            return Status::error(path + ": element '" + e.name + "' has " + std::to_string(e.count) + " items but no properties");
        if (e.props.empty()) continue;  // count 0
        uint64_t min_item = 0;
        for (const Property& p : e.props) min_item += binary ? type_size(p.list ? p.count_type : p.type) : 2;
        const uint64_t left = size - pos;  // ASCII: the body bytes not yet parsed are an upper bound too
        if (e.count > (left + 1) / min_item)
            return Status::error(path + ": element '" + e.name + "' claims " + std::to_string(e.count) + " items, more than the " +
                                 std::to_string(left) + " bytes left can hold");
        int ix = -1, iy = -1, iz = -1;
        for (size_t k = 0; k < e.props.size(); ++k) {
            if (e.props[k].name == "x") ix = (int)k;
            if (e.props[k].name == "y") iy = (int)k;
            if (e.props[k].name == "z") iz = (int)k;
        }
        if (is_vertex && (ix < 0 || iy < 0 || iz < 0)) return Status::error(path + ": vertex element lacks x, y or z");
        if (is_vertex) out.vertices.reserve(e.count * 3);  // bounded by the check above: at most 6 x the file size
        for (uint64_t i = 0; i < e.count; ++i) {
            float xyz[3] = {0, 0, 0};
            for (size_t k = 0; k < e.props.size(); ++k) {
                const Property& p = e.props[k];
                if (p.list) {
                    double cnt;
                    if (!value(p.count_type, cnt)) return Status::error(path + ": truncated in element '" + e.name + "' " + std::to_string(i));
                    // NaN, fractions and huge ASCII values fail here, before any cast (found by fuzz_ply).
                    if (!(cnt >= 0 && cnt <= 64) || cnt != std::floor(cnt))
                        return Status::error(path + ": element '" + e.name + "' " + std::to_string(i) + " has a list count of " + number_text(cnt) +
                                             " (a whole number 0..64 is expected)");
                    if (is_face && p.name.find("vertex_ind") == 0 && cnt != 3)
                        return Status::error(path + ": face " + std::to_string(i) + " has " + std::to_string((int)cnt) + " vertices; only triangles are supported");
                    for (int q = 0; q < (int)cnt; ++q) {
                        double idx;
                        if (!value(p.type, idx)) return Status::error(path + ": truncated in face " + std::to_string(i));
                        if (is_face && p.name.find("vertex_ind") == 0) {
                            if (!(idx >= 0 && idx < 4294967295.0) || idx != std::floor(idx))
                                return Status::error(path + ": face " + std::to_string(i) + " has the vertex index " + number_text(idx) +
                                                     " (a whole number 0..2^32-2 is expected)");
                            out.triangles.push_back((uint32_t)idx);
                        }
                    }
                } else {
                    double val;
                    if (!value(p.type, val)) return Status::error(path + ": truncated in element '" + e.name + "' " + std::to_string(i));
                    if (is_vertex && (int)k == ix) xyz[0] = (float)val;
                    if (is_vertex && (int)k == iy) xyz[1] = (float)val;
                    if (is_vertex && (int)k == iz) xyz[2] = (float)val;
                }
            }
            if (is_vertex) {
                if (!std::isfinite(xyz[0]) || !std::isfinite(xyz[1]) || !std::isfinite(xyz[2]))
                    return Status::error(path + ": vertex " + std::to_string(i) + " has a non-finite coordinate");
                out.vertices.insert(out.vertices.end(), xyz, xyz + 3);
            }
        }
    }
    for (uint32_t i : out.triangles)
        if (i >= out.vertices.size() / 3) return Status::error(path + ": a face references vertex " + std::to_string(i) + " of " + std::to_string(out.vertices.size() / 3));
    return {};
}

Status write_ply(const std::string& path, const std::vector<float>& v, const std::vector<uint32_t>& t) {
    std::string header = "ply\nformat binary_little_endian 1.0\ncomment pneuma\nelement vertex " + std::to_string(v.size() / 3) +
                         "\nproperty float x\nproperty float y\nproperty float z\n";
    if (!t.empty()) header += "element face " + std::to_string(t.size() / 3) + "\nproperty list uchar int vertex_indices\n";
    header += "end_header\n";
    std::vector<uint8_t> b(header.begin(), header.end());
    const size_t at = b.size();
    b.resize(at + v.size() * 4);
    std::memcpy(b.data() + at, v.data(), v.size() * 4);
    for (size_t f = 0; f < t.size() / 3; ++f) {
        b.push_back(3);
        const size_t p = b.size();
        b.resize(p + 12);
        std::memcpy(b.data() + p, &t[f * 3], 12);
    }
    return write_file_atomic(path, std::span<const uint8_t>(b.data(), b.size()));
}

Status write_obj(const std::string& path, const std::vector<double>& v, const std::vector<uint32_t>& t, const std::string& comment) {
    std::string o;
    o.reserve(v.size() * 12 + t.size() * 8);
    if (!comment.empty()) o += "# " + comment + "\n";
    char line[96];
    for (size_t i = 0; i < v.size() / 3; ++i) {
        std::snprintf(line, sizeof(line), "v %.6f %.6f %.6f\n", v[i * 3], v[i * 3 + 1], v[i * 3 + 2]);
        o += line;
    }
    for (size_t f = 0; f < t.size() / 3; ++f) {
        std::snprintf(line, sizeof(line), "f %u %u %u\n", t[f * 3] + 1, t[f * 3 + 1] + 1, t[f * 3 + 2] + 1);
        o += line;
    }
    return write_file_atomic(path, o);
}

}  // namespace pneuma::baker
