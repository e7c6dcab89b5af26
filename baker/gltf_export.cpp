// glTF 2.0 / GLB and OBJ output of a character (gltf_export.hpp): the file's node hierarchy and
// skins, its own mesh-space vertex values, breathing morph targets mapped into mesh space, and the
// file's animations with the breathing weights animation (gltf_animations.cpp).
#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <cctype>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "character_internal.hpp"
#include "gltf_animations.hpp"
#include "gltf_materials.hpp"
#include "pneuma/baker/gltf_export.hpp"
#include "pneuma/baker/io.hpp"
#include "tinygltf_include.hpp"

#include <draco/compression/encode.h>
#include <draco/mesh/mesh.h>

namespace pneuma::baker {

using namespace detail;

namespace {

std::string itos(uint64_t v) { return std::to_string(v); }

// One growing buffer; each accessor gets its own 4-byte aligned bufferView.
struct Builder {
    tinygltf::Model& model;
    std::vector<unsigned char>& bytes;

    int view(const void* data, size_t size, int target) {
        while (bytes.size() % 4) bytes.push_back(0);
        tinygltf::BufferView bv;
        bv.buffer = 0;
        bv.byteOffset = bytes.size();
        bv.byteLength = size;
        bv.target = target;
        const auto* p = (const unsigned char*)data;
        bytes.insert(bytes.end(), p, p + size);
        model.bufferViews.push_back(bv);
        return (int)model.bufferViews.size() - 1;
    }
    // Float accessor of `count` elements of `comps` components; min/max when asked.
    int floats(const std::vector<float>& v, int comps, int type, bool minmax, int target) {
        tinygltf::Accessor a;
        a.bufferView = view(v.data(), v.size() * 4, target);
        a.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
        a.count = v.size() / comps;
        a.type = type;
        if (minmax && a.count > 0) {
            a.minValues.assign(comps, INFINITY);
            a.maxValues.assign(comps, -INFINITY);
            for (size_t i = 0; i < a.count; ++i)
                for (int k = 0; k < comps; ++k) {
                    a.minValues[k] = std::min(a.minValues[k], (double)v[i * comps + k]);
                    a.maxValues[k] = std::max(a.maxValues[k], (double)v[i * comps + k]);
                }
        }
        model.accessors.push_back(a);
        return (int)model.accessors.size() - 1;
    }
    int u16(const std::vector<uint16_t>& v, int comps, int type, int target) {
        tinygltf::Accessor a;
        a.bufferView = view(v.data(), v.size() * 2, target);
        a.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT;
        a.count = v.size() / comps;
        a.type = type;
        model.accessors.push_back(a);
        return (int)model.accessors.size() - 1;
    }
    // An accessor whose data lives in a Draco-compressed bufferView (no bufferView of its own).
    int declared(size_t count, int type, int component, const std::vector<float>* minmax_of, int comps) {
        tinygltf::Accessor a;
        a.bufferView = -1;
        a.componentType = component;
        a.count = count;
        a.type = type;
        if (minmax_of && count > 0) {
            a.minValues.assign(comps, INFINITY);
            a.maxValues.assign(comps, -INFINITY);
            for (size_t i = 0; i < count; ++i)
                for (int k = 0; k < comps; ++k) {
                    a.minValues[k] = std::min(a.minValues[k], (double)(*minmax_of)[i * comps + k]);
                    a.maxValues[k] = std::max(a.maxValues[k], (double)(*minmax_of)[i * comps + k]);
                }
        }
        model.accessors.push_back(a);
        return (int)model.accessors.size() - 1;
    }
    int u32(const std::vector<uint32_t>& v) {
        tinygltf::Accessor a;
        a.bufferView = view(v.data(), v.size() * 4, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
        a.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
        a.count = v.size();
        a.type = TINYGLTF_TYPE_SCALAR;
        model.accessors.push_back(a);
        return (int)model.accessors.size() - 1;
    }
};

Mat3 vertex_map(const Character& c, uint32_t v) {
    Mat3 L;
    for (int k = 0; k < 9; ++k) L[k] = c.to_normalised[size_t(v) * 9 + k];
    return L;
}

Vec3 get3(const std::vector<float>& a, uint32_t v) { return {a[size_t(v) * 3], a[size_t(v) * 3 + 1], a[size_t(v) * 3 + 2]}; }

// Unit normal in mesh space for a normalised-frame normal n.
Vec3 normal_to_mesh(const Mat3& L, const Vec3& n) {
    Vec3 m = mul(transpose(L), n);
    const double len = length(m);
    return len > 0 ? Vec3{m[0] / len, m[1] / len, m[2] / len} : Vec3{0, 1, 0};
}

// Encodes one primitive with Draco's sequential method (it keeps the vertex order, so morph
// targets, which stay plain accessors, line up with the decoded vertices). Returns the unique ids
// of the attributes in `ids` (POSITION, NORMAL, TEXCOORD_0, JOINTS_0, WEIGHTS_0; -1 absent).
Status draco_encode(const std::vector<float>& pos, const std::vector<float>& nrm, const std::vector<float>& uv,
                    const std::vector<uint16_t>& joints, const std::vector<float>& weights, const std::vector<uint32_t>& idx,
                    const GltfExportOptions& o, std::vector<uint8_t>& out, int ids[5]) {
    const size_t n = pos.size() / 3;
    draco::Mesh mesh;
    mesh.set_num_points((uint32_t)n);
    for (size_t t = 0; t + 2 < idx.size(); t += 3)
        mesh.AddFace({draco::PointIndex(idx[t]), draco::PointIndex(idx[t + 1]), draco::PointIndex(idx[t + 2])});
    auto add = [&](draco::GeometryAttribute::Type type, draco::DataType dt, int comps, const void* data, size_t elem_bytes) {
        draco::GeometryAttribute ga;
        ga.Init(type, nullptr, (uint8_t)comps, dt, false, (int64_t)elem_bytes, 0);
        const int id = mesh.AddAttribute(ga, true, (uint32_t)n);
        for (size_t i = 0; i < n; ++i)
            mesh.attribute(id)->SetAttributeValue(draco::AttributeValueIndex((uint32_t)i), (const uint8_t*)data + i * elem_bytes);
        return (int)mesh.attribute(id)->unique_id();
    };
    for (int k = 0; k < 5; ++k) ids[k] = -1;
    ids[0] = add(draco::GeometryAttribute::POSITION, draco::DT_FLOAT32, 3, pos.data(), 12);
    if (!nrm.empty()) ids[1] = add(draco::GeometryAttribute::NORMAL, draco::DT_FLOAT32, 3, nrm.data(), 12);
    if (!uv.empty()) ids[2] = add(draco::GeometryAttribute::TEX_COORD, draco::DT_FLOAT32, 2, uv.data(), 8);
    if (!joints.empty()) ids[3] = add(draco::GeometryAttribute::GENERIC, draco::DT_UINT16, 4, joints.data(), 8);
    if (!weights.empty()) ids[4] = add(draco::GeometryAttribute::GENERIC, draco::DT_FLOAT32, 4, weights.data(), 16);
    draco::Encoder enc;
    enc.SetEncodingMethod(draco::MESH_SEQUENTIAL_ENCODING);
    if (o.draco_position_bits > 0) enc.SetAttributeQuantization(draco::GeometryAttribute::POSITION, o.draco_position_bits);
    if (o.draco_normal_bits > 0) enc.SetAttributeQuantization(draco::GeometryAttribute::NORMAL, o.draco_normal_bits);
    if (o.draco_texcoord_bits > 0) enc.SetAttributeQuantization(draco::GeometryAttribute::TEX_COORD, o.draco_texcoord_bits);
    draco::EncoderBuffer buf;
    const draco::Status st = enc.EncodeMeshToBuffer(mesh, &buf);
    if (!st.ok()) return Status::error(std::string("Draco encoding failed: ") + st.error_msg());
    out.assign(buf.data(), buf.data() + buf.size());
    return {};
}

// The scene's inputs agree with the character and each other; `at` names the character.
Status check_scene(const GltfScene& scene, const GltfExportOptions& options, const std::string& at) {
    const Character& c = *scene.character;
    const uint32_t N = c.vertex_count();
    const MorphTargets* mt = scene.targets;
    size_t T = 0;
    for (int bits : {options.draco_position_bits, options.draco_normal_bits, options.draco_texcoord_bits})
        if (bits < 0 || bits > 30) return Status::error(at + ": Draco quantization bits must be 0 (lossless) .. 30");
    if (options.sparse_targets) return Status::error(at + ": sparse morph targets are not implemented yet");
    if (c.to_normalised.size() != size_t(N) * 9 || c.source_positions.size() != size_t(N) * 3 ||
        c.source_normals.size() != size_t(N) * 3)
        return Status::error(at + ": the character lacks its source (mesh-space) values");
    if (scene.positions && scene.positions->size() != size_t(N) * 3)
        return Status::error(at + ": positions has " + itos(scene.positions->size() / 3) + " vertices, the character " + itos(N));
    if (scene.normals && scene.normals->size() != size_t(N) * 3)
        return Status::error(at + ": normals has " + itos(scene.normals->size() / 3) + " vertices, the character " + itos(N));
    if (mt) {
        T = mt->positions.size();
        if (mt->names.size() != T || mt->default_weights.size() != T || (!mt->normals.empty() && mt->normals.size() != T))
            return Status::error(at + ": morph targets: names, positions, normals and default_weights disagree in count");
        for (size_t t = 0; t < T; ++t)
            if (mt->positions[t].size() != size_t(N) * 3 || (!mt->normals.empty() && mt->normals[t].size() != size_t(N) * 3))
                return Status::error(at + ": morph target " + itos(t) + " does not have one delta per vertex");
    }
    if (scene.animation) {
        if (!mt || T == 0) return Status::error(at + ": an animation needs morph targets");
        if (scene.animation->times.empty() || scene.animation->weights.size() != scene.animation->times.size() * T)
            return Status::error(at + ": animation: " + itos(scene.animation->weights.size()) + " weights for " +
                                 itos(scene.animation->times.size()) + " frames of " + itos(T) + " targets");
    }
    return {};
}

// The file's nodes (same indices) and skins as read, and its materials, textures, samplers and
// images unchanged (images into our buffer).
void copy_scene_graph(const Character& c, Builder& b, tinygltf::Model& model) {
    // Nodes as read.
    for (const CharacterNode& n : c.nodes) {
        tinygltf::Node o;
        o.name = n.name;
        o.children = n.children;
        if (n.has_matrix) {
            o.matrix.assign(n.matrix.begin(), n.matrix.end());
        } else {
            if (n.translation != std::array<double, 3>{0, 0, 0}) o.translation.assign(n.translation.begin(), n.translation.end());
            if (n.rotation != std::array<double, 4>{0, 0, 0, 1}) o.rotation.assign(n.rotation.begin(), n.rotation.end());
            if (n.scale != std::array<double, 3>{1, 1, 1}) o.scale.assign(n.scale.begin(), n.scale.end());
        }
        model.nodes.push_back(o);
    }
    for (const CharacterSkin& s : c.skins) {
        tinygltf::Skin o;
        o.name = s.name;
        o.joints = s.joints;
        o.skeleton = s.skeleton;
        std::vector<float> ibm;
        for (const auto& m : s.inverse_bind) ibm.insert(ibm.end(), m.begin(), m.end());
        if (!ibm.empty()) o.inverseBindMatrices = b.floats(ibm, 16, TINYGLTF_TYPE_MAT4, false, 0);
        model.skins.push_back(o);
    }
    // The source's materials, textures, samplers and images, unchanged (images into our buffer).
    if (c.gltf_materials) {
        const GltfMaterialSet& ms = *c.gltf_materials;
        model.materials = ms.materials;
        model.textures = ms.textures;
        model.samplers = ms.samplers;
        for (size_t i = 0; i < ms.images.size(); ++i) {
            tinygltf::Image im = ms.images[i];
            im.image.clear();
            if (i < ms.image_bytes.size() && !ms.image_bytes[i].empty()) {
                im.uri.clear();
                im.bufferView = b.view(ms.image_bytes[i].data(), ms.image_bytes[i].size(), 0);
                im.mimeType = ms.image_mime[i];
            } else {
                im.bufferView = -1;  // an external image that could not be read: its uri as given
            }
            model.images.push_back(std::move(im));
        }
        for (const std::string& e : ms.extensions_used)
            if (std::find(model.extensionsUsed.begin(), model.extensionsUsed.end(), e) == model.extensionsUsed.end())
                model.extensionsUsed.push_back(e);
        for (const std::string& e : ms.extensions_required)
            if (std::find(model.extensionsRequired.begin(), model.extensionsRequired.end(), e) == model.extensionsRequired.end())
                model.extensionsRequired.push_back(e);
    }
}

}  // namespace

Status write_character_gltf(const GltfScene& scene, const GltfExportOptions& options, std::vector<uint8_t>& out,
                            std::vector<std::string>* notes) {
    out.clear();
    if (!scene.character) return Status::error("glTF export: no character");
    const Character& c = *scene.character;
    const std::string at = "glTF export of " + c.source;
    if (Status s = check_scene(scene, options, at); !s) return s;
    const MorphTargets* mt = scene.targets;
    const size_t T = mt ? mt->positions.size() : 0;

    tinygltf::Model model;
    std::vector<unsigned char> bytes;
    Builder b{model, bytes};
    model.asset.version = "2.0";
    model.asset.generator = options.generator;

    copy_scene_graph(c, b, model);
    // OBJ characters have no nodes: one synthetic root node holds the mesh.
    const bool synthetic_root = c.nodes.empty();
    if (synthetic_root) {
        tinygltf::Node o;
        o.name = c.primitives.empty() ? "character" : c.primitives[0].name;
        model.nodes.push_back(o);
    }

    // One mesh per node instance with that node's primitives.
    std::vector<int> node_mesh(model.nodes.size(), -1);
    for (const CharacterPrimitive& cp : c.primitives) {
        const int ni = synthetic_root ? 0 : cp.node;
        if (ni < 0 || ni >= (int)model.nodes.size()) return Status::error(at + ": primitive " + cp.name + " has no node");
        if (node_mesh[ni] < 0) {
            tinygltf::Mesh m;
            m.name = c.nodes.empty() ? cp.name : c.nodes[ni].name;
            if (mt) {
                m.weights.assign(mt->default_weights.begin(), mt->default_weights.end());
                m.extras = tinygltf::Value(tinygltf::Value::Object{
                    {"targetNames", tinygltf::Value([&] {
                         tinygltf::Value::Array a;
                         for (const auto& s : mt->names) a.emplace_back(s);
                         return a;
                     }())}});
            }
            model.meshes.push_back(m);
            node_mesh[ni] = (int)model.meshes.size() - 1;
            model.nodes[ni].mesh = node_mesh[ni];
            if (cp.skin >= 0) model.nodes[ni].skin = cp.skin;
        }
        const uint32_t f = cp.first_vertex, n = cp.vertex_count;
        std::vector<float> pos(size_t(n) * 3), nrm(size_t(n) * 3), uv;
        std::vector<Mat3> inv(n);
        for (uint32_t i = 0; i < n; ++i) {
            const uint32_t v = f + i;
            const Mat3 L = vertex_map(c, v);
            if (!inverse(L, inv[i])) return Status::error(at + ": vertex " + itos(v) + " has a singular transform");
            Vec3 p = get3(c.source_positions, v), nn = get3(c.source_normals, v);
            if (scene.positions) {
                const Vec3 d = mul(inv[i], sub(get3(*scene.positions, v), get3(c.positions, v)));
                p = {p[0] + d[0], p[1] + d[1], p[2] + d[2]};
            }
            if (scene.normals) nn = normal_to_mesh(L, get3(*scene.normals, v));
            for (int k = 0; k < 3; ++k) pos[size_t(i) * 3 + k] = (float)p[k], nrm[size_t(i) * 3 + k] = (float)nn[k];
        }
        tinygltf::Primitive p;
        p.mode = TINYGLTF_MODE_TRIANGLES;
        if (cp.material >= 0 && (size_t)cp.material < model.materials.size()) p.material = cp.material;
        if (options.draco) {
            std::vector<float> duv, dw;
            std::vector<uint16_t> dj;
            if (cp.has_texcoords) duv.assign(c.texcoords.begin() + size_t(f) * 2, c.texcoords.begin() + size_t(f + n) * 2);
            if (cp.has_skin) {
                dj.assign(c.joints.begin() + size_t(f) * 4, c.joints.begin() + size_t(f + n) * 4);
                dw.assign(c.weights.begin() + size_t(f) * 4, c.weights.begin() + size_t(f + n) * 4);
            }
            std::vector<uint32_t> didx(c.indices.begin() + cp.first_index, c.indices.begin() + cp.first_index + cp.index_count);
            for (uint32_t& x : didx) x -= f;
            std::vector<uint8_t> enc;
            int ids[5];
            if (Status s = draco_encode(pos, nrm, duv, dj, dw, didx, options, enc, ids); !s) return Status::error(at + ": " + cp.name + ": " + s.message());
            const int view = b.view(enc.data(), enc.size(), 0);
            tinygltf::Value::Object attrs;
            p.attributes["POSITION"] = b.declared(n, TINYGLTF_TYPE_VEC3, TINYGLTF_COMPONENT_TYPE_FLOAT, &pos, 3);
            attrs["POSITION"] = tinygltf::Value(ids[0]);
            p.attributes["NORMAL"] = b.declared(n, TINYGLTF_TYPE_VEC3, TINYGLTF_COMPONENT_TYPE_FLOAT, nullptr, 3);
            attrs["NORMAL"] = tinygltf::Value(ids[1]);
            if (ids[2] >= 0) {
                p.attributes["TEXCOORD_0"] = b.declared(n, TINYGLTF_TYPE_VEC2, TINYGLTF_COMPONENT_TYPE_FLOAT, nullptr, 2);
                attrs["TEXCOORD_0"] = tinygltf::Value(ids[2]);
            }
            if (ids[3] >= 0) {
                p.attributes["JOINTS_0"] = b.declared(n, TINYGLTF_TYPE_VEC4, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, nullptr, 4);
                attrs["JOINTS_0"] = tinygltf::Value(ids[3]);
                p.attributes["WEIGHTS_0"] = b.declared(n, TINYGLTF_TYPE_VEC4, TINYGLTF_COMPONENT_TYPE_FLOAT, nullptr, 4);
                attrs["WEIGHTS_0"] = tinygltf::Value(ids[4]);
            }
            p.indices = b.declared(didx.size(), TINYGLTF_TYPE_SCALAR, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, nullptr, 1);
            p.extensions["KHR_draco_mesh_compression"] =
                tinygltf::Value(tinygltf::Value::Object{{"bufferView", tinygltf::Value(view)}, {"attributes", tinygltf::Value(attrs)}});
        }
        if (!options.draco) {
        p.attributes["POSITION"] = b.floats(pos, 3, TINYGLTF_TYPE_VEC3, true, TINYGLTF_TARGET_ARRAY_BUFFER);
        p.attributes["NORMAL"] = b.floats(nrm, 3, TINYGLTF_TYPE_VEC3, false, TINYGLTF_TARGET_ARRAY_BUFFER);
        if (cp.has_texcoords) {
            uv.assign(c.texcoords.begin() + size_t(f) * 2, c.texcoords.begin() + size_t(f + n) * 2);
            p.attributes["TEXCOORD_0"] = b.floats(uv, 2, TINYGLTF_TYPE_VEC2, false, TINYGLTF_TARGET_ARRAY_BUFFER);
        }
        if (cp.has_skin) {
            std::vector<uint16_t> j(c.joints.begin() + size_t(f) * 4, c.joints.begin() + size_t(f + n) * 4);
            std::vector<float> w(c.weights.begin() + size_t(f) * 4, c.weights.begin() + size_t(f + n) * 4);
            p.attributes["JOINTS_0"] = b.u16(j, 4, TINYGLTF_TYPE_VEC4, TINYGLTF_TARGET_ARRAY_BUFFER);
            p.attributes["WEIGHTS_0"] = b.floats(w, 4, TINYGLTF_TYPE_VEC4, false, TINYGLTF_TARGET_ARRAY_BUFFER);
        }
        std::vector<uint32_t> idx(c.indices.begin() + cp.first_index, c.indices.begin() + cp.first_index + cp.index_count);
        for (uint32_t& x : idx) x -= f;
        p.indices = b.u32(idx);
        }
        for (size_t t = 0; t < T; ++t) {
            std::vector<float> d(size_t(n) * 3), dn;
            for (uint32_t i = 0; i < n; ++i) {
                const Vec3 dm = mul(inv[i], get3(mt->positions[t], f + i));
                for (int k = 0; k < 3; ++k) d[size_t(i) * 3 + k] = (float)dm[k];
            }
            std::map<std::string, int> target;
            target["POSITION"] = b.floats(d, 3, TINYGLTF_TYPE_VEC3, true, TINYGLTF_TARGET_ARRAY_BUFFER);
            if (!mt->normals.empty()) {
                dn.resize(size_t(n) * 3);
                for (uint32_t i = 0; i < n; ++i) {
                    const uint32_t v = f + i;
                    const Vec3 n0 = get3(scene.normals ? *scene.normals : c.normals, v), dnn = get3(mt->normals[t], v);
                    const Vec3 a = normal_to_mesh(vertex_map(c, v), n0);
                    const Vec3 bb = normal_to_mesh(vertex_map(c, v), {n0[0] + dnn[0], n0[1] + dnn[1], n0[2] + dnn[2]});
                    for (int k = 0; k < 3; ++k) dn[size_t(i) * 3 + k] = (float)(bb[k] - a[k]);
                }
                target["NORMAL"] = b.floats(dn, 3, TINYGLTF_TYPE_VEC3, false, TINYGLTF_TARGET_ARRAY_BUFFER);
            }
            p.targets.push_back(std::move(target));
        }
        model.meshes[node_mesh[ni]].primitives.push_back(std::move(p));
    }

    AnimationWrite aw;
    aw.source = c.gltf_animations.get();
    aw.breathing = scene.animation;
    aw.target_count = T;
    aw.mode = options.breathing_animation;
    if (T > 0)
        for (size_t ni = 0; ni < node_mesh.size(); ++ni)
            if (node_mesh[ni] >= 0) aw.target_nodes.push_back((int)ni);
    if (Status s = write_gltf_animations(aw, [&](const void* d, size_t n) { return b.view(d, n, 0); }, model, notes); !s)
        return Status::error(at + ": " + s.message());

    if (options.draco) {
        model.extensionsUsed.push_back("KHR_draco_mesh_compression");
        model.extensionsRequired.push_back("KHR_draco_mesh_compression");
    }
    tinygltf::Scene sc;
    sc.name = "scene";
    sc.nodes = synthetic_root ? std::vector<int>{0} : c.scene_roots;
    model.scenes.push_back(sc);
    model.defaultScene = 0;

    tinygltf::Buffer buf;
    buf.data = std::move(bytes);
    model.buffers.push_back(std::move(buf));

    tinygltf::TinyGLTF writer;
    std::ostringstream os;
    if (!writer.WriteGltfSceneToStream(&model, os, !options.binary, options.binary))
        return Status::error(at + ": tinygltf failed to serialise the scene");
    const std::string s = os.str();
    out.assign(s.begin(), s.end());
    return {};
}

Status save_character_gltf(const std::string& path, const GltfScene& scene, GltfExportOptions options,
                           std::vector<std::string>* notes) {
    const auto ends = [&](const char* e) {
        const size_t n = std::strlen(e);
        return path.size() >= n && std::equal(path.end() - n, path.end(), e, [](char a, char b) { return std::tolower(a) == b; });
    };
    if (ends(".glb"))
        options.binary = true;
    else if (ends(".gltf"))
        options.binary = false;
    else
        return Status::error(path + ": a glTF output must end in .glb or .gltf");
    std::vector<uint8_t> bytes;
    if (Status s = write_character_gltf(scene, options, bytes, notes); !s) return Status::error(path + ": " + s.message());
    return write_file_atomic(path, bytes);
}

Status save_character_obj(const std::string& path, const Character& c, const std::vector<float>* positions,
                          const std::vector<float>* normals, bool normalised_frame) {
    const uint32_t N = c.vertex_count();
    if ((positions && positions->size() != size_t(N) * 3) || (normals && normals->size() != size_t(N) * 3))
        return Status::error(path + ": positions/normals do not have one entry per character vertex");
    const std::vector<float>& P = positions ? *positions : c.positions;
    const std::vector<float>& Nn = normals ? *normals : c.normals;
    Mat3 Rt = transpose(Mat3(c.frame.rotation));
    std::string s = "# " + std::string("pneuma-bake: ") + c.source + "\n";
    char line[160];
    for (const CharacterPrimitive& cp : c.primitives) {
        s += "o " + cp.name + "\n";
        for (uint32_t v = cp.first_vertex; v < cp.first_vertex + cp.vertex_count; ++v) {
            Vec3 p = get3(P, v), n = get3(Nn, v);
            if (!normalised_frame) p = c.frame.unapply(p), n = mul(Rt, n);
            std::snprintf(line, sizeof line, "v %.9g %.9g %.9g\nvn %.6g %.6g %.6g\n", p[0], p[1], p[2], n[0], n[1], n[2]);
            s += line;
        }
    }
    for (const CharacterPrimitive& cp : c.primitives)
        for (uint32_t i = cp.first_index; i + 2 < cp.first_index + cp.index_count; i += 3) {
            const uint32_t a = c.indices[i] + 1, b = c.indices[i + 1] + 1, d = c.indices[i + 2] + 1;
            std::snprintf(line, sizeof line, "f %u//%u %u//%u %u//%u\n", a, a, b, b, d, d);
            s += line;
        }
    return write_file_atomic(path, s);
}

}  // namespace pneuma::baker
