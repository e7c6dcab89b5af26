// Geometry-only glTF 2.0 reader for user templates (see mesh_import.hpp): positions and
// triangle indices of every primitive in the default scene, node transforms applied, and
// vertices at identical positions welded (exporters split vertices at UV and normal seams,
// which would open the surface).
#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <nlohmann/json.hpp>

#include "pneuma/baker/io.hpp"
#include "pneuma/baker/mesh_import.hpp"

namespace pneuma::baker {

namespace {

using nlohmann::json;

struct Affine4 {
    double m[16];  // column-major, as glTF stores it
    static Affine4 identity() {
        Affine4 a{};
        a.m[0] = a.m[5] = a.m[10] = a.m[15] = 1;
        return a;
    }
    Affine4 operator*(const Affine4& o) const {
        Affine4 r{};
        for (int c = 0; c < 4; ++c)
            for (int rr = 0; rr < 4; ++rr)
                for (int k = 0; k < 4; ++k) r.m[c * 4 + rr] += m[k * 4 + rr] * o.m[c * 4 + k];
        return r;
    }
    Vec3 apply(const Vec3& p) const {
        return {m[0] * p.x + m[4] * p.y + m[8] * p.z + m[12], m[1] * p.x + m[5] * p.y + m[9] * p.z + m[13],
                m[2] * p.x + m[6] * p.y + m[10] * p.z + m[14]};
    }
};

Affine4 node_matrix(const json& n) {
    Affine4 a = Affine4::identity();
    if (n.contains("matrix") && n["matrix"].is_array() && n["matrix"].size() == 16) {
        for (int i = 0; i < 16; ++i) a.m[i] = n["matrix"][i].get<double>();
        return a;
    }
    double t[3] = {0, 0, 0}, q[4] = {0, 0, 0, 1}, s[3] = {1, 1, 1};
    if (n.contains("translation")) for (int i = 0; i < 3; ++i) t[i] = n["translation"][i].get<double>();
    if (n.contains("rotation")) for (int i = 0; i < 4; ++i) q[i] = n["rotation"][i].get<double>();
    if (n.contains("scale")) for (int i = 0; i < 3; ++i) s[i] = n["scale"][i].get<double>();
    const double x = q[0], y = q[1], z = q[2], w = q[3];
    const double r[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)},
                            {2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)},
                            {2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)}};
    for (int c = 0; c < 3; ++c)
        for (int rr = 0; rr < 3; ++rr) a.m[c * 4 + rr] = r[rr][c] * s[c];
    a.m[12] = t[0];
    a.m[13] = t[1];
    a.m[14] = t[2];
    return a;
}

bool base64_decode(const std::string& in, std::vector<uint8_t>& out) {
    auto val = [](char c) -> int {
        if (c >= 'A' && c <= 'Z') return c - 'A';
        if (c >= 'a' && c <= 'z') return c - 'a' + 26;
        if (c >= '0' && c <= '9') return c - '0' + 52;
        if (c == '+') return 62;
        if (c == '/') return 63;
        return -1;
    };
    uint32_t acc = 0;
    int bits = 0;
    for (char c : in) {
        if (c == '=') break;
        const int v = val(c);
        if (v < 0) {
            if (c == '\n' || c == '\r' || c == ' ') continue;
            return false;
        }
        acc = (acc << 6) | uint32_t(v);
        bits += 6;
        if (bits >= 8) {
            bits -= 8;
            out.push_back(uint8_t(acc >> bits));
        }
    }
    return true;
}

}  // namespace

Status read_gltf_mesh(const std::string& path, TriMesh& out) {
    AlignedBytes file;
    if (Status s = read_file(path, file, uint64_t(1) << 31); !s) return s;
    const uint8_t* d = file.data();
    const size_t n = file.size();
    json doc;
    std::vector<std::vector<uint8_t>> buffers;
    std::vector<uint8_t> glb_bin;
    try {
        if (n >= 12 && std::memcmp(d, "glTF", 4) == 0) {
            uint32_t version, length;
            std::memcpy(&version, d + 4, 4);
            std::memcpy(&length, d + 8, 4);
            if (version != 2) return Status::error(path + ": GLB version " + std::to_string(version) + " (expected 2)");
            if (length > n) return Status::error(path + ": truncated GLB (header says " + std::to_string(length) + " bytes)");
            size_t at = 12;
            while (at + 8 <= length) {
                uint32_t clen, ctype;
                std::memcpy(&clen, d + at, 4);
                std::memcpy(&ctype, d + at + 4, 4);
                if (at + 8 + clen > length) return Status::error(path + ": truncated GLB chunk");
                if (ctype == 0x4E4F534A) doc = json::parse(d + at + 8, d + at + 8 + clen);
                else if (ctype == 0x004E4942) glb_bin.assign(d + at + 8, d + at + 8 + clen);
                at += 8 + ((clen + 3) & ~3u);
            }
            if (doc.is_null()) return Status::error(path + ": GLB without a JSON chunk");
        } else {
            doc = json::parse(d, d + n);
        }
        const std::string dir = path.find_last_of('/') == std::string::npos ? "" : path.substr(0, path.find_last_of('/') + 1);
        // Buffers: only buffer 0 of a GLB may be the BIN chunk (glTF 2.0, 4.4.3.2), and all
        // buffers together are at most 2 GiB (a file naming one external file many times would
        // otherwise load it many times).
        uint64_t buffer_bytes = 0;
        for (const json& b : doc.value("buffers", json::array())) {
            std::vector<uint8_t> bytes;
            if (!b.contains("uri")) {
                if (!buffers.empty() || glb_bin.empty())
                    return Status::error(path + ": buffers[" + std::to_string(buffers.size()) + "] has no uri (only buffer 0 of a GLB may use the BIN chunk)");
                bytes = glb_bin;
            } else {
                const std::string uri = b["uri"];
                const size_t comma = uri.find(',');
                if (uri.rfind("data:", 0) == 0 && comma != std::string::npos) {
                    if (!base64_decode(uri.substr(comma + 1), bytes)) return Status::error(path + ": bad base64 buffer");
                } else {
                    AlignedBytes ext;
                    if (Status s = read_file(dir + uri, ext, uint64_t(1) << 31); !s) return s;
                    bytes.assign(ext.data(), ext.data() + ext.size());
                }
            }
            buffer_bytes += bytes.size();
            if (buffer_bytes > (uint64_t(1) << 31)) return Status::error(path + ": buffers add up to more than 2 GiB");
            buffers.push_back(std::move(bytes));
        }
        const json& views = doc.value("bufferViews", json::array());
        const json& accessors = doc.value("accessors", json::array());
        // Element `i` of accessor `a` as doubles (count = components).
        auto read_accessor = [&](size_t a, int want_components, std::vector<double>& vals) -> Status {
            if (a >= accessors.size()) return Status::error(path + ": accessor " + std::to_string(a) + " out of range");
            const json& acc = accessors[a];
            const int ct = acc.at("componentType");
            const size_t count = acc.at("count");
            const std::string type = acc.at("type");
            const int comps = type == "SCALAR" ? 1 : type == "VEC3" ? 3 : type == "VEC2" ? 2 : type == "VEC4" ? 4 : 0;
            if (comps != want_components) return Status::error(path + ": accessor " + std::to_string(a) + " has type " + type);
            const int csize = ct == 5126 || ct == 5125 ? 4 : ct == 5123 || ct == 5122 ? 2 : ct == 5121 || ct == 5120 ? 1 : 0;
            if (csize == 0) return Status::error(path + ": accessor " + std::to_string(a) + ": componentType " + std::to_string(ct) + " not supported");
            if (!acc.contains("bufferView")) return Status::error(path + ": accessor " + std::to_string(a) + " has no bufferView (sparse accessors are not supported)");
            const json& view = views.at(acc["bufferView"].get<size_t>());
            const size_t buf = view.at("buffer");
            if (buf >= buffers.size()) return Status::error(path + ": bufferView names buffer " + std::to_string(buf) + ", which is missing");
            if (count > buffers[buf].size()) return Status::error(path + ": accessor " + std::to_string(a) + " count exceeds its buffer");
            // Every sum and product below is checked against the buffer's size first (JSON numbers
            // reach 2^64: unchecked, offset + count * stride wraps around and reads out of bounds).
            const size_t buf_size = buffers[buf].size();
            const size_t view_offset = view.value("byteOffset", size_t(0)), view_length = view.at("byteLength").get<size_t>();
            const size_t acc_offset = acc.value("byteOffset", size_t(0));
            const size_t stride = view.value("byteStride", size_t(comps * csize));
            if (view_offset > buf_size || view_length > buf_size - view_offset)
                return Status::error(path + ": bufferView of accessor " + std::to_string(a) + ": byteOffset + byteLength past its buffer");
            if (stride < size_t(comps * csize) || stride > 252)
                return Status::error(path + ": bufferView of accessor " + std::to_string(a) + ": byteStride " + std::to_string(stride) +
                                     " (element size " + std::to_string(comps * csize) + " .. 252)");
            const size_t view_end = view_offset + view_length;
            const size_t offset = view_offset + std::min(acc_offset, view_length);
            if (acc_offset > view_length ||
                (count > 0 && (count - 1 > (view_end - offset) / stride || offset + (count - 1) * stride + comps * csize > view_end)))
                return Status::error(path + ": accessor " + std::to_string(a) + " reads past its buffer");
            vals.resize(count * comps);
            const uint8_t* base = buffers[buf].data() + offset;
            for (size_t i = 0; i < count; ++i)
                for (int c = 0; c < comps; ++c) {
                    const uint8_t* p = base + i * stride + c * csize;
                    double v = 0;
                    if (ct == 5126) { float f; std::memcpy(&f, p, 4); v = f; }
                    else if (ct == 5125) { uint32_t u; std::memcpy(&u, p, 4); v = u; }
                    else if (ct == 5123) { uint16_t u; std::memcpy(&u, p, 2); v = u; }
                    else if (ct == 5122) { int16_t u; std::memcpy(&u, p, 2); v = u; }
                    else if (ct == 5121) v = p[0];
                    else v = (int8_t)p[0];
                    vals[i * comps + c] = v;
                }
            return {};
        };
        const json& nodes = doc.value("nodes", json::array());
        const json& meshes = doc.value("meshes", json::array());
        std::vector<size_t> roots;
        const json& scenes = doc.value("scenes", json::array());
        if (!scenes.empty()) {
            const size_t si = doc.value("scene", size_t(0));
            for (const json& r : scenes.at(si).value("nodes", json::array())) roots.push_back(r);
        } else {
            std::vector<bool> child(nodes.size(), false);
            for (const json& nd : nodes)
                for (const json& c : nd.value("children", json::array())) child.at(c.get<size_t>()) = true;
            for (size_t i = 0; i < nodes.size(); ++i)
                if (!child[i]) roots.push_back(i);
        }
        out.positions.clear();
        out.triangles.clear();
        std::map<std::array<double, 3>, uint32_t> weld;
        std::vector<std::pair<size_t, Affine4>> stack;
        for (size_t r : roots) stack.push_back({r, Affine4::identity()});
        size_t guard = 0;
        while (!stack.empty()) {
            if (++guard > 100000) return Status::error(path + ": node hierarchy too deep or cyclic");
            auto [ni, parent] = stack.back();
            stack.pop_back();
            const json& nd = nodes.at(ni);
            const Affine4 world = parent * node_matrix(nd);
            for (const json& c : nd.value("children", json::array())) stack.push_back({c.get<size_t>(), world});
            if (!nd.contains("mesh")) continue;
            for (const json& prim : meshes.at(nd["mesh"].get<size_t>()).at("primitives")) {
                if (prim.value("mode", 4) != 4) continue;  // triangles only
                if (prim.contains("extensions") && prim["extensions"].contains("KHR_draco_mesh_compression"))
                    return Status::error(path + ": Draco-compressed primitives are not supported for templates; export without compression");
                std::vector<double> pos, idx;
                if (Status s = read_accessor(prim.at("attributes").at("POSITION"), 3, pos); !s) return s;
                const size_t nvp = pos.size() / 3;
                if (prim.contains("indices")) {
                    if (Status s = read_accessor(prim["indices"], 1, idx); !s) return s;
                } else {
                    idx.resize(nvp);
                    for (size_t i = 0; i < nvp; ++i) idx[i] = double(i);
                }
                std::vector<uint32_t> map(nvp);
                for (size_t i = 0; i < nvp; ++i) {
                    const Vec3 p = world.apply({pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]});
                    auto [it, inserted] = weld.insert({{p.x, p.y, p.z}, (uint32_t)out.positions.size()});
                    if (inserted) out.positions.push_back(p);
                    map[i] = it->second;
                }
                for (size_t t = 0; t + 2 < idx.size(); t += 3) {
                    Triangle tri;
                    for (int k = 0; k < 3; ++k) {
                        const size_t v = (size_t)idx[t + k];
                        if (v >= nvp) return Status::error(path + ": index " + std::to_string(v) + " beyond the primitive's " + std::to_string(nvp) + " vertices");
                        tri[k] = map[v];
                    }
                    if (tri[0] != tri[1] && tri[1] != tri[2] && tri[0] != tri[2]) out.triangles.push_back(tri);
                }
            }
        }
    } catch (const json::exception& e) {
        return Status::error(path + ": " + e.what());
    } catch (const std::out_of_range& e) {
        return Status::error(path + ": index out of range in the glTF document");
    }
    if (out.triangles.empty()) return Status::error(path + ": no triangle meshes in the scene");
    return {};
}

}  // namespace pneuma::baker
