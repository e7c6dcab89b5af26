// glTF 2.0 (.gltf / .glb) import through tinygltf, KHR_draco_mesh_compression included.
//
// tinygltf parses the JSON and loads buffers; everything it does not check is checked here
// before use: every accessor is read through one bounds-checked reader (counts against the
// buffer sizes, which tinygltf already checked against the file), the node hierarchy is
// checked for cycles, and the Draco extension is validated *before* tinygltf sees it, because
// tinygltf 2.7's Draco path indexes bufferViews, buffers, accessors and decoded attributes
// without checking them.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>

#include <draco/compression/decode.h>
#include <draco/core/decoder_buffer.h>

#include <unistd.h>

#include "tinygltf_include.hpp"
#include "character_internal.hpp"
#include "gltf_animations.hpp"
#include "gltf_materials.hpp"
#include "pneuma/baker/render.hpp"
#include "pneuma/baker/io.hpp"

namespace pneuma::baker::detail {
namespace {

using nlohmann::json;

std::string itos(uint64_t v) { return std::to_string(v); }

// ---- file system callbacks: bounded reads, no shell expansion --------------------------------

struct FsContext {
    std::string base_dir;
    uint64_t max_bytes;
};

bool fs_exists(const std::string& path, void* user) {
    const auto* ctx = static_cast<const FsContext*>(user);
    if (ctx->base_dir.empty()) return false;
    return ::access(path.c_str(), R_OK) == 0;
}
std::string fs_expand(const std::string& path, void*) { return path; }  // tinygltf's default runs wordexp
bool fs_read(std::vector<unsigned char>* out, std::string* err, const std::string& path, void* user) {
    const auto* ctx = static_cast<const FsContext*>(user);
    if (ctx->base_dir.empty()) {
        if (err) *err += "external file '" + path + "' refused: no base directory (bytes given in memory)\n";
        return false;
    }
    AlignedBytes b;
    Status s = read_file(path, b, ctx->max_bytes);
    if (!s) {
        if (err) *err += s.message() + "\n";
        return false;
    }
    out->assign(b.data(), b.data() + b.size());
    return true;
}
bool fs_write(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
    if (err) *err += "writing is not allowed while importing\n";
    return false;
}
// Images are never decoded: their encoded bytes (from a bufferView or a data URI) are kept per
// image index for the glTF writer, which carries them to the output (gltf_materials.hpp).
bool keep_image(tinygltf::Image*, const int index, std::string*, std::string*, int, int, const unsigned char* bytes, int size,
                void* user) {
    auto* kept = static_cast<std::vector<std::vector<uint8_t>>*>(user);
    if (index < 0 || size < 0) return true;
    if ((size_t)index >= kept->size()) kept->resize((size_t)index + 1);
    (*kept)[(size_t)index].assign(bytes, bytes + size);
    return true;
}

bool material_extension(const std::string& e) {
    return (e.rfind("KHR_materials_", 0) == 0 && e != "KHR_materials_variants") || e.rfind("KHR_texture_", 0) == 0 ||
           e.rfind("EXT_texture_", 0) == 0;
}

// ---- GLB chunks -------------------------------------------------------------------------------

struct GlbChunks {
    std::span<const uint8_t> json, bin;
};

uint32_t rd32(const uint8_t* p) {
    uint32_t v;
    std::memcpy(&v, p, 4);
    return v;
}

Status split_glb(std::span<const uint8_t> b, const std::string& name, GlbChunks& out) {
    if (b.size() < 20) return Status::error(name + ": GLB header: file is " + itos(b.size()) + " bytes, needs at least 20");
    if (rd32(b.data() + 4) != 2)
        return Status::error(name + ": GLB header: version " + itos(rd32(b.data() + 4)) + ", only glTF 2.0 is supported");
    const uint64_t length = rd32(b.data() + 8);
    if (length > b.size())
        return Status::error(name + ": GLB header: length " + itos(length) + " is larger than the file (" + itos(b.size()) +
                             " bytes): truncated");
    const uint64_t jlen = rd32(b.data() + 12);
    if (rd32(b.data() + 16) != 0x4E4F534Au) return Status::error(name + ": GLB: first chunk is not JSON");
    if (20 + jlen > length || jlen == 0)
        return Status::error(name + ": GLB: JSON chunk length " + itos(jlen) + " runs past the end of the file");
    out.json = b.subspan(20, jlen);
    uint64_t at = 20 + jlen;
    at = (at + 3) & ~uint64_t(3);
    if (at + 8 <= length) {
        const uint64_t blen = rd32(b.data() + at);
        if (rd32(b.data() + at + 4) == 0x004E4942u) {
            if (at + 8 + blen > length)
                return Status::error(name + ": GLB: BIN chunk length " + itos(blen) + " runs past the end of the file");
            out.bin = b.subspan(at + 8, blen);
        }
    }
    return {};
}

std::string base64_decode(const std::string& in, bool& ok) {
    static const auto table = [] {
        std::array<int8_t, 256> t;
        t.fill(-1);
        const char* a = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        for (int i = 0; i < 64; ++i) t[(uint8_t)a[i]] = (int8_t)i;
        return t;
    }();
    std::string out;
    out.reserve(in.size() / 4 * 3);
    uint32_t acc = 0;
    int bits = 0;
    ok = true;
    for (char ch : in) {
        if (ch == '=') break;
        const int v = table[(uint8_t)ch];
        if (v < 0) {
            ok = false;
            return {};
        }
        acc = (acc << 6) | (uint32_t)v;
        bits += 6;
        if (bits >= 8) {
            bits -= 8;
            out.push_back((char)((acc >> bits) & 0xFF));
        }
    }
    return out;
}

// ---- Draco pre-validation ---------------------------------------------------------------------

int64_t jint(const json& o, const char* key, int64_t fallback) {
    auto it = o.find(key);
    if (it == o.end() || !it->is_number_integer()) return fallback;
    return it->get<int64_t>();
}

bool valid_component_type(int64_t t) {
    return t == 5120 || t == 5121 || t == 5122 || t == 5123 || t == 5125 || t == 5126;
}

// Checks every index tinygltf's Draco decoder would follow, and decodes each compressed view
// once to check that the attributes it names exist and the index type can hold the points.
Status prevalidate_draco(const json& doc, const GlbChunks* glb, const std::string& name, const std::string& base_dir,
                         const ImportOptions& options) {
    if (!doc.is_object()) return Status::error(name + ": the glTF JSON is not an object");
    auto meshes = doc.find("meshes");
    if (meshes == doc.end() || !meshes->is_array()) return {};
    const json empty = json::array();
    const json& views = doc.contains("bufferViews") && doc["bufferViews"].is_array() ? doc["bufferViews"] : empty;
    const json& buffers = doc.contains("buffers") && doc["buffers"].is_array() ? doc["buffers"] : empty;
    const json& accessors = doc.contains("accessors") && doc["accessors"].is_array() ? doc["accessors"] : empty;
    std::map<int64_t, std::string> buffer_cache;
    for (size_t mi = 0; mi < meshes->size(); ++mi) {
        const json& mesh = (*meshes)[mi];
        if (!mesh.is_object() || !mesh.contains("primitives") || !mesh["primitives"].is_array()) continue;
        for (size_t pi = 0; pi < mesh["primitives"].size(); ++pi) {
            const json& prim = mesh["primitives"][pi];
            if (!prim.is_object() || !prim.contains("extensions") || !prim["extensions"].is_object()) continue;
            auto ext_it = prim["extensions"].find("KHR_draco_mesh_compression");
            if (ext_it == prim["extensions"].end()) continue;
            const std::string where = name + ": meshes[" + itos(mi) + "].primitives[" + itos(pi) +
                                      "].extensions.KHR_draco_mesh_compression";
            const json& ext = *ext_it;
            if (!ext.is_object()) return Status::error(where + ": not an object");
            const int64_t bv = jint(ext, "bufferView", -1);
            if (bv < 0 || (size_t)bv >= views.size())
                return Status::error(where + ".bufferView: " + itos(bv) + " is not one of the " + itos(views.size()) +
                                     " bufferViews");
            if (!ext.contains("attributes") || !ext["attributes"].is_object() || ext["attributes"].empty())
                return Status::error(where + ".attributes: missing or empty");
            const json& view = views[bv];
            const int64_t buf = view.is_object() ? jint(view, "buffer", -1) : -1;
            if (buf < 0 || (size_t)buf >= buffers.size())
                return Status::error(name + ": bufferViews[" + itos(bv) + "].buffer: not one of the " +
                                     itos(buffers.size()) + " buffers");
            const int64_t off = jint(view, "byteOffset", 0), len = jint(view, "byteLength", -1);
            if (off < 0 || len <= 0) return Status::error(name + ": bufferViews[" + itos(bv) + "]: bad byteOffset/byteLength");
            const json& attrs = prim.contains("attributes") && prim["attributes"].is_object() ? prim["attributes"] : empty;
            for (auto& [attr, uid] : ext["attributes"].items()) {
                if (!uid.is_number_integer() || uid.get<int64_t>() < 0)
                    return Status::error(where + ".attributes." + attr + ": not a non-negative integer");
                if (!attrs.is_object() || !attrs.contains(attr))
                    return Status::error(where + ".attributes." + attr + ": the primitive has no such attribute");
                const json& a = attrs[attr];
                if (!a.is_number_integer() || a.get<int64_t>() < 0 || (size_t)a.get<int64_t>() >= accessors.size())
                    return Status::error(name + ": meshes[" + itos(mi) + "].primitives[" + itos(pi) + "].attributes." +
                                         attr + ": accessor index out of range");
                const json& acc = accessors[a.get<int64_t>()];
                if (!acc.is_object() || !valid_component_type(jint(acc, "componentType", -1)))
                    return Status::error(name + ": accessors[" + itos(a.get<int64_t>()) + "].componentType: invalid");
                const int64_t count = jint(acc, "count", -1);
                if (count <= 0 || (uint64_t)count > options.max_vertices)
                    return Status::error(name + ": accessors[" + itos(a.get<int64_t>()) + "].count: " + itos(count) +
                                         " is outside 1.." + itos(options.max_vertices));
            }
            int64_t index_type = 0;
            if (prim.contains("indices")) {
                const int64_t ia = jint(prim, "indices", -1);
                if (ia < 0 || (size_t)ia >= accessors.size())
                    return Status::error(name + ": meshes[" + itos(mi) + "].primitives[" + itos(pi) +
                                         "].indices: accessor index out of range");
                index_type = accessors[ia].is_object() ? jint(accessors[ia], "componentType", -1) : -1;
                if (index_type != 5121 && index_type != 5123 && index_type != 5125)
                    return Status::error(name + ": accessors[" + itos(ia) + "].componentType: " + itos(index_type) +
                                         " is not an index type");
            }
            // The compressed bytes.
            auto cached = buffer_cache.find(buf);
            if (cached == buffer_cache.end()) {
                const json& b = buffers[buf];
                std::string data;
                const std::string uri = b.is_object() && b.contains("uri") && b["uri"].is_string() ? b["uri"].get<std::string>() : "";
                if (uri.empty()) {
                    if (!glb || buf != 0) return Status::error(name + ": buffers[" + itos(buf) + "]: no uri and no GLB BIN chunk");
                    data.assign((const char*)glb->bin.data(), glb->bin.size());
                } else if (uri.rfind("data:", 0) == 0) {
                    const size_t comma = uri.find(";base64,");
                    if (comma == std::string::npos)
                        return Status::error(name + ": buffers[" + itos(buf) + "].uri: only base64 data URIs are supported");
                    bool ok;
                    data = base64_decode(uri.substr(comma + 8), ok);
                    if (!ok) return Status::error(name + ": buffers[" + itos(buf) + "].uri: invalid base64");
                } else {
                    if (base_dir.empty())
                        return Status::error(name + ": buffers[" + itos(buf) + "].uri '" + uri +
                                             "': external buffer refused (no base directory)");
                    AlignedBytes fb;
                    Status s = read_file(base_dir + "/" + uri, fb, options.max_file_bytes);
                    if (!s) return Status::error(name + ": buffers[" + itos(buf) + "]: " + s.message());
                    data.assign((const char*)fb.data(), fb.size());
                }
                cached = buffer_cache.emplace(buf, std::move(data)).first;
            }
            const std::string& data = cached->second;
            if ((uint64_t)off + (uint64_t)len > data.size())
                return Status::error(name + ": bufferViews[" + itos(bv) + "]: bytes " + itos(off) + ".." + itos(off + len) +
                                     " lie outside buffer " + itos(buf) + " (" + itos(data.size()) + " bytes)");
            draco::DecoderBuffer db;
            db.Init(data.data() + off, (size_t)len);
            draco::Decoder decoder;
            auto decoded = decoder.DecodeMeshFromBuffer(&db);
            if (!decoded.ok())
                return Status::error(where + ": Draco decoding failed: " + decoded.status().error_msg_string());
            const std::unique_ptr<draco::Mesh>& mesh_d = decoded.value();
            if (mesh_d->num_faces() == 0) return Status::error(where + ": the Draco mesh has no triangles");
            if (mesh_d->num_points() > options.max_vertices)
                return Status::error(where + ": the Draco mesh has " + itos(mesh_d->num_points()) + " points, above the limit of " +
                                     itos(options.max_vertices));
            const uint64_t index_max = index_type == 5121 ? 0xFFu : index_type == 5123 ? 0xFFFFu : 0xFFFFFFFFu;
            if (index_type && mesh_d->num_points() - 1 > index_max)
                return Status::error(where + ": " + itos(mesh_d->num_points()) +
                                     " points do not fit the index accessor's component type");
            for (auto& [attr, uid] : ext["attributes"].items()) {
                const draco::PointAttribute* pa = mesh_d->GetAttributeByUniqueId((uint32_t)uid.get<int64_t>());
                if (!pa) return Status::error(where + ".attributes." + attr + ": the Draco data has no attribute with id " + uid.dump());
                if (pa->num_components() < 1 || pa->num_components() > 4)
                    return Status::error(where + ".attributes." + attr + ": " + itos(pa->num_components()) +
                                         " components (1..4 supported)");
            }
        }
    }
    return {};
}

// ---- bounds-checked accessor reader ------------------------------------------------------------

int component_count(int type) {
    switch (type) {
        case TINYGLTF_TYPE_SCALAR: return 1;
        case TINYGLTF_TYPE_VEC2: return 2;
        case TINYGLTF_TYPE_VEC3: return 3;
        case TINYGLTF_TYPE_VEC4: return 4;
        case TINYGLTF_TYPE_MAT4: return 16;
        default: return 0;
    }
}
int component_size(int ct) {
    switch (ct) {
        case TINYGLTF_COMPONENT_TYPE_BYTE:
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
        case TINYGLTF_COMPONENT_TYPE_SHORT:
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
        case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
        default: return 0;
    }
}

double read_component(const uint8_t* p, int ct, bool normalized) {
    switch (ct) {
        case TINYGLTF_COMPONENT_TYPE_BYTE: {
            int8_t v;
            std::memcpy(&v, p, 1);
            return normalized ? std::max(v / 127.0, -1.0) : v;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return normalized ? p[0] / 255.0 : p[0];
        case TINYGLTF_COMPONENT_TYPE_SHORT: {
            int16_t v;
            std::memcpy(&v, p, 2);
            return normalized ? std::max(v / 32767.0, -1.0) : v;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
            uint16_t v;
            std::memcpy(&v, p, 2);
            return normalized ? v / 65535.0 : v;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
            uint32_t v;
            std::memcpy(&v, p, 4);
            return v;
        }
        default: {
            float v;
            std::memcpy(&v, p, 4);
            return v;
        }
    }
}

struct Reader {
    const tinygltf::Model& model;
    const std::string& name;
    const ImportOptions& options;

    // The bytes of bufferView `bv` after bounds checks.
    Status view_bytes(int bv, const std::string& what, std::span<const uint8_t>& out, size_t& stride) const {
        if (bv < 0 || (size_t)bv >= model.bufferViews.size())
            return Status::error(what + ": bufferView " + std::to_string(bv) + " is not one of the " +
                                 itos(model.bufferViews.size()) + " bufferViews");
        const tinygltf::BufferView& v = model.bufferViews[bv];
        if (v.buffer < 0 || (size_t)v.buffer >= model.buffers.size())
            return Status::error(name + ": bufferViews[" + std::to_string(bv) + "].buffer: out of range");
        const auto& data = model.buffers[v.buffer].data;
        if (v.byteOffset > data.size() || v.byteLength > data.size() - v.byteOffset)
            return Status::error(name + ": bufferViews[" + std::to_string(bv) + "]: bytes " + itos(v.byteOffset) + ".." +
                                 itos(uint64_t(v.byteOffset) + v.byteLength) + " lie outside buffer " +
                                 std::to_string(v.buffer) + " (" + itos(data.size()) + " bytes)");
        out = std::span<const uint8_t>(data.data() + v.byteOffset, v.byteLength);
        stride = v.byteStride;
        return {};
    }

    // Reads accessor `index` as `comps` doubles per element. `what` names it in errors.
    Status read(int index, int comps, bool integer, const std::string& what, std::vector<double>& out,
                uint64_t max_count) const {
        if (index < 0 || (size_t)index >= model.accessors.size())
            return Status::error(what + ": accessor " + std::to_string(index) + " is not one of the " +
                                 itos(model.accessors.size()) + " accessors");
        const tinygltf::Accessor& a = model.accessors[index];
        const std::string at = what + " (accessors[" + std::to_string(index) + "])";
        if (component_count(a.type) != comps)
            return Status::error(at + ".type: expected " + std::to_string(comps) + " components");
        const int cs = component_size(a.componentType);
        if (!cs) return Status::error(at + ".componentType: " + std::to_string(a.componentType) + " is not valid");
        // Indices and joint indices are unsigned (glTF 2.0 3.7.2.1, 3.7.3.3): a signed type would
        // give negative indices.
        if (integer && ((a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
                         a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
                         a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT) ||
                        a.normalized))
            return Status::error(at + ".componentType: " + std::to_string(a.componentType) +
                                 " is not an unsigned integer type (5121, 5123 or 5125)");
        if (a.count == 0) return Status::error(at + ".count: 0");
        if (a.count > max_count)
            return Status::error(at + ".count: " + itos(a.count) + " is above the limit of " + itos(max_count));
        const size_t elem = size_t(cs) * comps;
        if (a.bufferView < 0 && !a.sparse.isSparse)
            return Status::error(at + ": no bufferView, the data is missing (for KHR_draco_mesh_compression: the Draco "
                                      "data could not be decoded into this accessor)");
        // Bound the allocation by the bytes that back it.
        if (a.bufferView >= 0) {
            std::span<const uint8_t> bytes;
            size_t stride = 0;
            if (Status s = view_bytes(a.bufferView, at, bytes, stride); !s) return s;
            if (stride == 0) stride = elem;
            if (stride < elem) return Status::error(at + ": byteStride " + itos(stride) + " is below the element size " + itos(elem));
            if (a.count > bytes.size() || a.byteOffset > bytes.size() ||
                uint64_t(a.byteOffset) + uint64_t(a.count - 1) * stride + elem > bytes.size())
                return Status::error(at + ": count " + itos(a.count) + " x " + itos(stride) + " bytes from byteOffset " +
                                     itos(a.byteOffset) + " runs past bufferViews[" + std::to_string(a.bufferView) + "] (" +
                                     itos(bytes.size()) + " bytes)");
            if (a.byteOffset % cs) return Status::error(at + ".byteOffset: not a multiple of the component size");
            out.resize(a.count * comps);
            for (size_t i = 0; i < a.count; ++i) {
                const uint8_t* p = bytes.data() + a.byteOffset + i * stride;
                for (int c = 0; c < comps; ++c) out[i * comps + c] = read_component(p + c * cs, a.componentType, a.normalized);
            }
        } else {
            // Sparse without a base view: zeros, then the sparse values. Bound by the sparse
            // data, which has to be in the file.
            if (a.count > options.max_vertices * uint64_t(64))
                return Status::error(at + ".count: " + itos(a.count) + " is not plausible");
            out.assign(a.count * comps, 0.0);
        }
        if (a.sparse.isSparse) {
            const int sc = a.sparse.count;
            if (sc <= 0 || (size_t)sc > a.count) return Status::error(at + ".sparse.count: " + std::to_string(sc) + " out of range");
            std::span<const uint8_t> ib, vb;
            size_t st;
            if (Status s = view_bytes(a.sparse.indices.bufferView, at + ".sparse.indices", ib, st); !s) return s;
            if (Status s = view_bytes(a.sparse.values.bufferView, at + ".sparse.values", vb, st); !s) return s;
            const int ics = component_size(a.sparse.indices.componentType);
            if (a.sparse.indices.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
                a.sparse.indices.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
                a.sparse.indices.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
                return Status::error(at + ".sparse.indices.componentType: not an unsigned integer type");
            const uint64_t ioff = (uint64_t)a.sparse.indices.byteOffset, voff = (uint64_t)a.sparse.values.byteOffset;
            if (ioff + uint64_t(sc) * ics > ib.size() || voff + uint64_t(sc) * elem > vb.size())
                return Status::error(at + ".sparse: indices or values run past their bufferView");
            for (int k = 0; k < sc; ++k) {
                const uint64_t idx = (uint64_t)read_component(ib.data() + ioff + uint64_t(k) * ics, a.sparse.indices.componentType, false);
                if (idx >= a.count) return Status::error(at + ".sparse.indices[" + std::to_string(k) + "]: " + itos(idx) + " >= count");
                for (int c = 0; c < comps; ++c)
                    out[idx * comps + c] = read_component(vb.data() + voff + uint64_t(k) * elem + c * cs, a.componentType, a.normalized);
            }
        }
        for (size_t i = 0; i < out.size(); ++i)
            if (!std::isfinite(out[i]))
                return Status::error(at + ": element " + itos(i / comps) + " component " + itos(i % comps) + " is not finite");
        return {};
    }
};

bool supported_required_extension(const std::string& e) {
    return e == "KHR_draco_mesh_compression" || e == "KHR_mesh_quantization" || e.rfind("KHR_materials_", 0) == 0 ||
           e.rfind("KHR_texture_", 0) == 0 || e == "KHR_lights_punctual";
}

}  // namespace

Status import_gltf(std::span<const uint8_t> bytes, const std::string& name, const std::string& base_dir, bool binary,
                   const ImportOptions& options, Character& out) {
    // 1. Our own checks on the raw JSON (Draco references), before tinygltf follows them.
    GlbChunks glb;
    std::span<const uint8_t> json_bytes = bytes;
    if (binary) {
        if (Status s = split_glb(bytes, name, glb); !s) return s;
        json_bytes = glb.json;
    }
    {
        json doc = json::parse(json_bytes.begin(), json_bytes.end(), nullptr, false);
        if (doc.is_discarded()) return Status::error(name + ": the glTF JSON does not parse");
        if (Status s = prevalidate_draco(doc, binary ? &glb : nullptr, name, base_dir, options); !s) return s;
    }

    // 2. tinygltf.
    tinygltf::Model model;
    std::vector<std::vector<uint8_t>> image_bytes;
    {
        tinygltf::TinyGLTF loader;
        FsContext ctx{base_dir, options.max_file_bytes};
        tinygltf::FsCallbacks fs{&fs_exists, &fs_expand, &fs_read, &fs_write, &ctx};
        loader.SetFsCallbacks(fs);
        loader.SetImageLoader(&keep_image, &image_bytes);
        std::string err, warn;
        bool ok = false;
        try {
            if (binary)
                ok = loader.LoadBinaryFromMemory(&model, &err, &warn, bytes.data(), (unsigned int)bytes.size(), base_dir);
            else
                ok = loader.LoadASCIIFromString(&model, &err, &warn, (const char*)bytes.data(), (unsigned int)bytes.size(),
                                                base_dir);
        } catch (const std::bad_alloc&) {
            return Status::error(name + ": out of memory while parsing");
        } catch (const std::exception& e) {
            return Status::error(name + ": glTF parsing failed: " + e.what());
        }
        if (!ok) {
            while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
            return Status::error(name + ": not a valid glTF 2.0 file: " + (err.empty() ? "tinygltf refused it" : err));
        }
        if (!warn.empty()) out.warnings.push_back("tinygltf: " + warn);
    }
    for (const std::string& e : model.extensionsRequired)
        if (!supported_required_extension(e))
            return Status::error(name + ": extensionsRequired: '" + e + "' is not supported, the geometry cannot be read");

    const Reader rd{model, name, options};

    // Materials, textures, samplers and images, for the glTF writer.
    if (!model.materials.empty() || !model.images.empty()) {
        auto set = std::make_shared<GltfMaterialSet>();
        set->materials = model.materials;
        set->textures = model.textures;
        set->samplers = model.samplers;
        set->images = model.images;
        image_bytes.resize(model.images.size());
        set->image_bytes = std::move(image_bytes);
        set->image_mime.resize(model.images.size());
        for (size_t i = 0; i < model.images.size(); ++i) {
            tinygltf::Image& im = set->images[i];
            std::vector<uint8_t>& data = set->image_bytes[i];
            // External image (kept as a uri by tinygltf): read it next to the file when allowed.
            if (data.empty() && !im.uri.empty() && !base_dir.empty() && im.uri.find("://") == std::string::npos) {
                AlignedBytes b;
                if (read_file(base_dir + "/" + im.uri, b, options.max_file_bytes)) data.assign(b.data(), b.data() + b.size());
            }
            std::string mime = image_mime_of(data);
            if (mime.empty()) mime = im.mimeType;
            if (!data.empty() && mime.empty()) {
                out.warnings.push_back("images[" + itos(i) + "]: unknown image type, written as a uri '" + im.uri + "'");
                data.clear();
            }
            if (data.empty() && im.uri.empty()) {
                out.warnings.push_back("images[" + itos(i) + "]: no image bytes; the output has a 1x1 grey PNG in its place");
                data = encode_png(Image(1, 1, {0.5f, 0.5f, 0.5f}));
                mime = "image/png";
            } else if (data.empty()) {
                out.warnings.push_back("images[" + itos(i) + "]: '" + im.uri + "' could not be read; the output refers to it by uri");
            }
            set->image_mime[i] = data.empty() ? std::string() : mime;
            im.image.clear();
            im.bufferView = -1;
            if (!data.empty()) im.uri.clear();
        }
        for (const std::string& e : model.extensionsUsed)
            if (material_extension(e)) set->extensions_used.push_back(e);
        for (const std::string& e : model.extensionsRequired)
            if (material_extension(e)) set->extensions_required.push_back(e);
        out.gltf_materials = std::move(set);
    }

    // 3. Nodes and hierarchy.
    out.nodes.resize(model.nodes.size());
    for (size_t i = 0; i < model.nodes.size(); ++i) {
        const tinygltf::Node& n = model.nodes[i];
        CharacterNode& c = out.nodes[i];
        c.name = n.name;
        c.children = n.children;
        if (n.matrix.size() == 16) {
            c.has_matrix = true;
            for (int k = 0; k < 16; ++k) c.matrix[k] = n.matrix[k];
        } else if (!n.matrix.empty()) {
            return Status::error(name + ": nodes[" + itos(i) + "].matrix: needs 16 numbers");
        }
        // glTF 2.0 5.25: translation and scale are 3 numbers, rotation 4; absent keeps the identity.
        auto trs = [&](const std::vector<double>& from, auto& to, const char* field) -> Status {
            if (from.empty()) return {};
            if (from.size() != to.size())
                return Status::error(name + ": nodes[" + itos(i) + "]." + field + ": needs " + itos(to.size()) + " numbers, has " + itos(from.size()));
            std::copy(from.begin(), from.end(), to.begin());
            return {};
        };
        if (Status s = trs(n.translation, c.translation, "translation"); !s) return s;
        if (Status s = trs(n.rotation, c.rotation, "rotation"); !s) return s;
        if (Status s = trs(n.scale, c.scale, "scale"); !s) return s;
        for (double v : c.matrix) if (!std::isfinite(v)) return Status::error(name + ": nodes[" + itos(i) + "].matrix: not finite");
        for (double v : c.translation) if (!std::isfinite(v)) return Status::error(name + ": nodes[" + itos(i) + "].translation: not finite");
        for (double v : c.rotation) if (!std::isfinite(v)) return Status::error(name + ": nodes[" + itos(i) + "].rotation: not finite");
        for (double v : c.scale) if (!std::isfinite(v)) return Status::error(name + ": nodes[" + itos(i) + "].scale: not finite");
    }
    if (Status s = resolve_hierarchy(out.nodes, name); !s) return s;

    // The file's animations, for the glTF writer (what cannot be kept is a warning, not an error:
    // the geometry and skeleton are what the bake needs).
    if (!model.animations.empty()) {
        auto set = std::make_shared<GltfAnimationSet>();
        read_gltf_animations(model, out.nodes, *set);
        for (const std::string& n : set->notes) out.warnings.push_back(name + ": " + n);
        out.gltf_animations = std::move(set);
    }

    // Scene roots.
    const int scene = model.defaultScene >= 0 ? model.defaultScene : (model.scenes.empty() ? -1 : 0);
    if (scene >= (int)model.scenes.size()) return Status::error(name + ": scene: " + std::to_string(scene) + " does not exist");
    if (scene >= 0) {
        for (int r : model.scenes[scene].nodes) {
            if (r < 0 || (size_t)r >= out.nodes.size())
                return Status::error(name + ": scenes[" + std::to_string(scene) + "].nodes: " + std::to_string(r) + " out of range");
            if (out.nodes[r].parent >= 0)
                return Status::error(name + ": scenes[" + std::to_string(scene) + "].nodes: node " + std::to_string(r) + " is not a root");
            out.scene_roots.push_back(r);
        }
    } else {
        for (size_t i = 0; i < out.nodes.size(); ++i)
            if (out.nodes[i].parent < 0) out.scene_roots.push_back((int)i);
    }

    // 4. Skins.
    for (size_t si = 0; si < model.skins.size(); ++si) {
        const tinygltf::Skin& s = model.skins[si];
        CharacterSkin cs;
        cs.name = s.name.empty() ? "skin" + itos(si) : s.name;
        const std::string at = name + ": skins[" + itos(si) + "]";
        if (s.joints.empty()) return Status::error(at + ".joints: empty");
        for (int j : s.joints)
            if (j < 0 || (size_t)j >= out.nodes.size()) return Status::error(at + ".joints: node " + std::to_string(j) + " out of range");
        if (s.skeleton >= (int)out.nodes.size()) return Status::error(at + ".skeleton: out of range");
        cs.joints = s.joints;
        cs.skeleton = s.skeleton;
        cs.inverse_bind.assign(s.joints.size(), {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1});
        if (s.inverseBindMatrices >= 0) {
            std::vector<double> m;
            if (Status st = rd.read(s.inverseBindMatrices, 16, false, at + ".inverseBindMatrices", m, options.max_vertices); !st)
                return st;
            if (m.size() / 16 < s.joints.size())
                return Status::error(at + ".inverseBindMatrices: " + itos(m.size() / 16) + " matrices for " +
                                     itos(s.joints.size()) + " joints");
            for (size_t j = 0; j < s.joints.size(); ++j)
                for (int k = 0; k < 16; ++k) cs.inverse_bind[j][k] = (float)m[j * 16 + k];
        }
        out.skins.push_back(std::move(cs));
    }

    // VRM humanoid bones: VRM 0.x {"humanoid": {"humanBones": [{"bone", "node"}]}},
    // VRM 1.0 {"humanoid": {"humanBones": {"<bone>": {"node"}}}}.
    for (const char* key : {"VRMC_vrm", "VRM"}) {
        auto it = model.extensions.find(key);
        if (it == model.extensions.end() || !it->second.IsObject() || !it->second.Has("humanoid")) continue;
        const tinygltf::Value& hb = it->second.Get("humanoid").Get("humanBones");
        auto add = [&](const std::string& bone, const tinygltf::Value& node) {
            if (!node.IsInt()) return;
            const int ni = node.GetNumberAsInt();
            if (ni >= 0 && (size_t)ni < out.nodes.size()) out.vrm_bones.emplace_back(bone, ni);
        };
        if (hb.IsArray()) {
            for (size_t i = 0; i < hb.ArrayLen(); ++i) {
                const tinygltf::Value& e = hb.Get((int)i);
                if (e.IsObject() && e.Get("bone").IsString()) add(e.Get("bone").Get<std::string>(), e.Get("node"));
            }
        } else if (hb.IsObject()) {
            for (const std::string& k : hb.Keys()) add(k, hb.Get(k).Get("node"));
        }
        if (!out.vrm_bones.empty()) break;
    }

    // 5. Mesh instances in depth-first scene order.
    std::vector<int> order;
    {
        std::vector<int> stack(out.scene_roots.rbegin(), out.scene_roots.rend());
        while (!stack.empty()) {
            const int n = stack.back();
            stack.pop_back();
            order.push_back(n);
            const auto& ch = out.nodes[n].children;
            for (auto it = ch.rbegin(); it != ch.rend(); ++it) stack.push_back(*it);
        }
    }
    bool warned_targets = false;
    uint64_t total_vertices = 0, total_corners = 0;
    for (int ni : order) {
        const tinygltf::Node& node = model.nodes[ni];
        if (node.mesh < 0) continue;
        if ((size_t)node.mesh >= model.meshes.size()) return Status::error(name + ": nodes[" + itos(ni) + "].mesh: out of range");
        if (node.skin >= (int)model.skins.size()) return Status::error(name + ": nodes[" + itos(ni) + "].skin: out of range");
        const tinygltf::Mesh& mesh = model.meshes[node.mesh];
        for (size_t pi = 0; pi < mesh.primitives.size(); ++pi) {
            const tinygltf::Primitive& p = mesh.primitives[pi];
            const std::string mname = mesh.name.empty() ? "mesh" + itos(node.mesh) : mesh.name;
            const std::string at = name + ": meshes[" + itos(node.mesh) + "] '" + mname + "' primitives[" + itos(pi) + "]";
            if (p.mode != TINYGLTF_MODE_TRIANGLES && p.mode != TINYGLTF_MODE_TRIANGLE_STRIP && p.mode != TINYGLTF_MODE_TRIANGLE_FAN) {
                out.warnings.push_back(at + ": mode " + std::to_string(p.mode) + " (points or lines) skipped");
                continue;
            }
            if (!p.targets.empty() && !warned_targets) {
                out.warnings.push_back(at + ": the file's own morph targets are not carried over");
                warned_targets = true;
            }
            auto attr = [&](const char* key) {
                auto it = p.attributes.find(key);
                return it == p.attributes.end() ? -1 : it->second;
            };
            if (attr("POSITION") < 0) return Status::error(at + ".attributes: no POSITION");
            std::vector<double> pos, nrm, uv, jnt, wgt, idx;
            if (Status s = rd.read(attr("POSITION"), 3, false, at + ".attributes.POSITION", pos, options.max_vertices); !s) return s;
            const size_t n = pos.size() / 3;
            if (total_vertices + n > options.max_vertices)
                return Status::error(at + ": the character has more than " + itos(options.max_vertices) + " vertices");
            auto same_count = [&](const std::vector<double>& v, int comps, const char* key) -> Status {
                if (v.size() / comps != n)
                    return Status::error(at + ".attributes." + key + ": " + itos(v.size() / comps) + " elements, POSITION has " + itos(n));
                return {};
            };
            if (attr("NORMAL") >= 0) {
                if (Status s = rd.read(attr("NORMAL"), 3, false, at + ".attributes.NORMAL", nrm, options.max_vertices); !s) return s;
                if (Status s = same_count(nrm, 3, "NORMAL"); !s) return s;
            }
            if (attr("TEXCOORD_0") >= 0) {
                if (Status s = rd.read(attr("TEXCOORD_0"), 2, false, at + ".attributes.TEXCOORD_0", uv, options.max_vertices); !s) return s;
                if (Status s = same_count(uv, 2, "TEXCOORD_0"); !s) return s;
            }
            const bool skinned = node.skin >= 0 && attr("JOINTS_0") >= 0 && attr("WEIGHTS_0") >= 0;
            if (node.skin >= 0 && !skinned) out.warnings.push_back(at + ": node has a skin but the primitive has no JOINTS_0/WEIGHTS_0");
            if (skinned) {
                if (Status s = rd.read(attr("JOINTS_0"), 4, true, at + ".attributes.JOINTS_0", jnt, options.max_vertices); !s) return s;
                if (Status s = rd.read(attr("WEIGHTS_0"), 4, false, at + ".attributes.WEIGHTS_0", wgt, options.max_vertices); !s) return s;
                if (Status s = same_count(jnt, 4, "JOINTS_0"); !s) return s;
                if (Status s = same_count(wgt, 4, "WEIGHTS_0"); !s) return s;
                if (attr("JOINTS_1") >= 0)
                    out.warnings.push_back(at + ": JOINTS_1/WEIGHTS_1 ignored (only 4 influences per vertex are kept)");
            }
            // Triangles.
            std::vector<uint32_t> tri;
            if (p.indices >= 0) {
                if (Status s = rd.read(p.indices, 1, true, at + ".indices", idx, options.max_triangles * uint64_t(3)); !s) return s;
            } else {
                idx.resize(n);
                for (size_t i = 0; i < n; ++i) idx[i] = (double)i;
            }
            for (size_t i = 0; i < idx.size(); ++i)
                if (idx[i] >= (double)n)
                    return Status::error(at + ".indices[" + itos(i) + "]: " + itos((uint64_t)idx[i]) + " is out of range (" + itos(n) +
                                         " vertices)");
            if (p.mode == TINYGLTF_MODE_TRIANGLES) {
                if (idx.size() % 3) return Status::error(at + ".indices: " + itos(idx.size()) + " is not a multiple of 3");
                for (double v : idx) tri.push_back((uint32_t)v);
            } else if (idx.size() >= 3) {
                for (size_t i = 2; i < idx.size(); ++i) {
                    uint32_t a, b, c;
                    if (p.mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
                        a = (uint32_t)idx[i - 2], b = (uint32_t)idx[i - 1], c = (uint32_t)idx[i];
                        if (i % 2) std::swap(a, b);
                    } else {
                        a = (uint32_t)idx[0], b = (uint32_t)idx[i - 1], c = (uint32_t)idx[i];
                    }
                    tri.insert(tri.end(), {a, b, c});
                }
            }
            if (tri.empty()) return Status::error(at + ": no triangles");
            if (total_corners + tri.size() > uint64_t(options.max_triangles) * 3)
                return Status::error(at + ": the character has more than " + itos(options.max_triangles) + " triangles");

            // Mesh space -> file frame.
            CharacterPrimitive cp;
            cp.name = mname + "/" + itos(pi);
            cp.node = ni, cp.mesh = node.mesh, cp.primitive = (int)pi, cp.material = p.material;
            cp.skin = skinned ? node.skin : -1;
            cp.has_normals = !nrm.empty(), cp.has_texcoords = !uv.empty(), cp.has_skin = skinned;
            cp.first_vertex = (uint32_t)total_vertices, cp.vertex_count = (uint32_t)n;
            cp.first_index = (uint32_t)total_corners, cp.index_count = (uint32_t)tri.size();
            for (uint32_t& t : tri) t += cp.first_vertex;
            out.indices.insert(out.indices.end(), tri.begin(), tri.end());

            const Mat4 node_world = out.nodes[ni].world;
            std::vector<Mat4> joint_mats;
            if (skinned) {
                const CharacterSkin& sk = out.skins[node.skin];
                for (size_t j = 0; j < sk.joints.size(); ++j) {
                    Mat4 ibm;
                    for (int k = 0; k < 16; ++k) ibm[k] = sk.inverse_bind[j][k];
                    joint_mats.push_back(mul(out.nodes[sk.joints[j]].world, ibm));
                }
            }
            for (size_t i = 0; i < n; ++i) {
                Mat4 m = node_world;
                float jw[4] = {0, 0, 0, 0};
                uint16_t jj[4] = {0, 0, 0, 0};
                if (skinned) {
                    double sum = 0;
                    for (int k = 0; k < 4; ++k) {
                        const double w = wgt[i * 4 + k];
                        if (w < 0) return Status::error(at + ".attributes.WEIGHTS_0: vertex " + itos(i) + " has a negative weight");
                        sum += w;
                    }
                    if (!(sum > 1e-8)) return Status::error(at + ".attributes.WEIGHTS_0: vertex " + itos(i) + " has all weights 0");
                    m = {};
                    for (int k = 0; k < 4; ++k) {
                        const double w = wgt[i * 4 + k] / sum;
                        if (w == 0) continue;
                        const double j = jnt[i * 4 + k];
                        if (j >= (double)joint_mats.size())
                            return Status::error(at + ".attributes.JOINTS_0: vertex " + itos(i) + " uses joint " + itos((uint64_t)j) +
                                                 " but skin '" + out.skins[node.skin].name + "' has " + itos(joint_mats.size()) + " joints");
                        for (int e = 0; e < 16; ++e) m[e] += w * joint_mats[(size_t)j][e];
                        jw[k] = (float)w;
                        jj[k] = (uint16_t)j;
                    }
                }
                const Vec3 p0{pos[i * 3], pos[i * 3 + 1], pos[i * 3 + 2]};
                const Vec3 pw = transform_point(m, p0);
                const Mat3 L = linear_part(m);
                Vec3 nw{0, 1, 0}, n0{0, 1, 0};
                if (!nrm.empty()) {
                    n0 = {nrm[i * 3], nrm[i * 3 + 1], nrm[i * 3 + 2]};
                    Mat3 inv;
                    inverse(L, inv);
                    nw = mul(transpose(inv), n0);
                    const double len = length(nw);
                    nw = len > 0 ? Vec3{nw[0] / len, nw[1] / len, nw[2] / len} : Vec3{0, 1, 0};
                }
                for (int k = 0; k < 3; ++k) {
                    out.positions.push_back((float)pw[k]);
                    out.normals.push_back((float)nw[k]);
                    out.source_positions.push_back((float)p0[k]);
                    out.source_normals.push_back((float)n0[k]);
                }
                for (int k = 0; k < 9; ++k) out.to_normalised.push_back((float)L[k]);
                out.texcoords.push_back(uv.empty() ? 0.f : (float)uv[i * 2]);
                out.texcoords.push_back(uv.empty() ? 0.f : (float)uv[i * 2 + 1]);
                for (int k = 0; k < 4; ++k) {
                    out.joints.push_back(jj[k]);
                    out.weights.push_back(jw[k]);
                }
            }
            total_vertices += n;
            total_corners += tri.size();
            out.primitives.push_back(std::move(cp));
        }
    }
    if (out.primitives.empty()) return Status::error(name + ": no triangle mesh in the scene (no node with a triangle primitive)");
    // Normals the file did not give: area weighted, in the file frame, and their source values
    // mapped back into mesh space so a writer can emit them.
    for (const CharacterPrimitive& cp : out.primitives) {
        if (cp.has_normals) continue;
        compute_normals(out.positions, std::span<const uint32_t>(out.indices).subspan(cp.first_index, cp.index_count),
                        cp.first_vertex, cp.vertex_count, out.normals);
        for (uint32_t v = cp.first_vertex; v < cp.first_vertex + cp.vertex_count; ++v) {
            Mat3 L;
            for (int k = 0; k < 9; ++k) L[k] = out.to_normalised[size_t(v) * 9 + k];
            const Vec3 nw{out.normals[v * 3], out.normals[v * 3 + 1], out.normals[v * 3 + 2]};
            Vec3 n0 = mul(transpose(L), nw);
            const double len = length(n0);
            if (len > 0) n0 = {n0[0] / len, n0[1] / len, n0[2] / len};
            for (int k = 0; k < 3; ++k) out.source_normals[size_t(v) * 3 + k] = (float)n0[k];
        }
    }
    return {};
}

std::string image_mime_of(const std::vector<uint8_t>& b) {
    auto starts = [&](std::initializer_list<uint8_t> sig, size_t at = 0) {
        if (b.size() < at + sig.size()) return false;
        size_t i = at;
        for (uint8_t x : sig)
            if (b[i++] != x) return false;
        return true;
    };
    if (starts({0x89, 'P', 'N', 'G', 0x0d, 0x0a, 0x1a, 0x0a})) return "image/png";
    if (starts({0xff, 0xd8, 0xff})) return "image/jpeg";
    if (starts({'R', 'I', 'F', 'F'}) && starts({'W', 'E', 'B', 'P'}, 8)) return "image/webp";
    if (starts({0xab, 'K', 'T', 'X', ' ', '2', '0', 0xbb})) return "image/ktx2";
    return "";
}

}  // namespace pneuma::baker::detail
