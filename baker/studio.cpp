// `pneuma-bake studio` (studio.hpp): checks that asset, character and clip belong together and
// writes the page folder with the map from the asset's flattened vertices onto the glTF's
// primitives (docs/characters.md, "Vertex order").
#include "pneuma/baker/studio.hpp"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "character_internal.hpp"
#include "pneuma/baker/gltf_export.hpp"
#include "pneuma/baker/io.hpp"
#include "pneuma/clip.h"
#include "pneuma/pneuma.h"

namespace pneuma::baker {

const char* const kStudioPageFiles[] = {"index.html", "studio.css", "studio.js", "timeline.js", "trajectory.js",
                                        "character_view.js", "pneuma.mjs", "pneuma_runtime.js", "pneuma_runtime.wasm",
                                        "clip_tools.mjs", "clip_tools.js", "clip_tools.wasm", nullptr};

namespace {

namespace fs = std::filesystem;

std::string lower_ext(const std::string& path) {
    std::string e = fs::path(path).extension().string();
    for (char& c : e) c = (char)std::tolower((unsigned char)c);
    return e;
}

// Per affected slot, 18 floats: the 3x3 map (column-major) of a position delta from the
// normalised frame into the primitive's mesh space (the inverse of Character::to_normalised),
// then the map of a normal delta, L^T / |L^T n| (the glTF writer's normal_to_mesh, linearised
// about the vertex's own normal n, so bind normal + mapped delta is the deformed normal's direction).
Status vertex_maps(const Character& ch, const std::vector<uint32_t>& affected, const std::string& name, std::vector<float>& out) {
    using namespace detail;
    out.clear();
    out.reserve(affected.size() * 18);
    for (uint32_t v : affected) {
        Mat3 L, inv;
        for (int k = 0; k < 9; ++k) L[k] = ch.to_normalised[size_t(v) * 9 + k];
        if (!inverse(L, inv)) return Status::error(name + ": vertex " + std::to_string(v) + " has a singular mesh transform");
        const Mat3 Lt = transpose(L);
        const Vec3 n{ch.normals[size_t(v) * 3], ch.normals[size_t(v) * 3 + 1], ch.normals[size_t(v) * 3 + 2]};
        const double c = length(mul(Lt, n));
        for (double x : inv) out.push_back((float)x);
        for (double x : Lt) out.push_back((float)(c > 0 ? x / c : 0.0));
    }
    return {};
}

// The JSON of a .gltf, or of a .glb's first chunk (the GLB header and chunk layout of glTF 2.0).
Status gltf_json(const std::string& path, nlohmann::json& out) {
    AlignedBytes b;
    if (Status s = read_file(path, b); !s) return s;
    std::string text((const char*)b.data(), b.size());
    if (b.size() >= 20 && std::memcmp(b.data(), "glTF", 4) == 0) {
        uint32_t length = 0;
        std::memcpy(&length, b.data() + 12, 4);
        if (std::memcmp(b.data() + 16, "JSON", 4) != 0 || length > b.size() - 20) return Status::error(path + ": no JSON chunk in the GLB");
        text.assign((const char*)b.data() + 20, length);
    }
    out = nlohmann::json::parse(text, nullptr, false);
    if (out.is_discarded() || !out.is_object()) return Status::error(path + ": not valid glTF JSON");
    return {};
}

// The page's glTF loader has no Draco decoder: such characters are refused here, not in the browser.
Status check_gltf_extensions(const std::string& path, const nlohmann::json& j) {
    for (const char* list : {"extensionsUsed", "extensionsRequired"})
        if (j.contains(list) && j[list].is_array())
            for (const auto& e : j[list])
                if (e == "KHR_draco_mesh_compression")
                    return Status::error(path + " uses KHR_draco_mesh_compression, which the studio page cannot decode: "
                                                "give it the uncompressed character (the bake reads either)");
    return {};
}

// A .gltf's own files (buffers and images by relative URI), to copy beside it.
Status gltf_side_files(const std::string& path, const nlohmann::json& j, std::vector<std::string>& out) {
    for (const char* list : {"buffers", "images"})
        if (j.contains(list) && j[list].is_array())
            for (const auto& e : j[list])
                if (e.contains("uri") && e["uri"].is_string()) {
                    const std::string uri = e["uri"].get<std::string>();
                    if (uri.rfind("data:", 0) == 0) continue;
                    if (uri.find("..") != std::string::npos || uri.find("://") != std::string::npos || fs::path(uri).is_absolute())
                        return Status::error(path + ": " + list + " uri '" + uri +
                                             "' points outside the file's folder; pack the character into a .glb for the studio");
                    out.push_back(uri);
                }
    return {};
}

Status copy_file(const std::string& from, const std::string& to) {
    AlignedBytes b;
    if (Status s = read_file(from, b); !s) return s;
    std::error_code ec;
    fs::create_directories(fs::path(to).parent_path(), ec);
    return write_file_atomic(to, b.span());
}

nlohmann::json primitives_json(const Character& ch) {
    nlohmann::json list = nlohmann::json::array();
    for (const CharacterPrimitive& p : ch.primitives)
        list.push_back({{"name", p.name}, {"node", p.node}, {"mesh", p.mesh}, {"primitive", p.primitive},
                        {"first_vertex", p.first_vertex}, {"vertex_count", p.vertex_count}, {"skinned", p.has_skin},
                        {"has_normals", p.has_normals}});
    return list;
}

}  // namespace

Status write_studio(const StudioOptions& o, StudioResult& result) {
    result = StudioResult{};
    if (o.asset.empty() || o.character.empty() || o.out.empty()) return Status::error("studio: needs an asset, a character and an output folder");
    for (int i = 0; kStudioPageFiles[i]; ++i)
        if (!fs::is_regular_file(fs::path(o.page_dir) / kStudioPageFiles[i]))
            return Status::error("studio: the page is not built: no " + (fs::path(o.page_dir) / kStudioPageFiles[i]).string() +
                                 " (configure the build with -DPNEUMA_BUILD_WASM=ON, which needs emscripten, and build it; "
                                 "or set PNEUMA_STUDIO_DIR to a folder holding the built page)");
    const std::string ext = lower_ext(o.character);
    AlignedBytes asset;
    if (Status s = read_file(o.asset, asset); !s) return Status::error("studio: " + s.message());
    pn_baked baked;
    if (const pn_result r = pn_baked_load(asset.data(), asset.size(), &baked); r != PN_OK)
        return Status::error("studio: " + o.asset + ": not a valid baked asset (.pnb): " + pn_result_message(r));
    Character ch;
    if (Status s = import_character(o.character, o.import, ch); !s) return Status::error("studio: " + s.message());
    // The page loads glTF: any other character (OBJ) goes as a GLB from the baker's own writer,
    // read back here so that the map below names the written file's nodes and primitives.
    std::vector<uint8_t> converted;
    if (ch.format == CharacterFormat::Obj) {
        GltfScene scene;
        scene.character = &ch;
        if (Status s = write_character_gltf(scene, GltfExportOptions{}, converted); !s) return Status::error("studio: " + o.character + ": " + s.message());
        Character back;
        if (Status s = import_character_from_memory(converted, "character.glb", "", o.import, back); !s)
            return Status::error("studio: " + o.character + " as GLB: " + s.message());
        ch = std::move(back);
    }
    if (ch.vertex_count() != pn_baked_vertex_count(&baked))
        return Status::error("studio: " + o.asset + " has " + std::to_string(pn_baked_vertex_count(&baked)) + " vertices but " +
                             o.character + " has " + std::to_string(ch.vertex_count()) +
                             ": give the character the asset was baked from");
    AlignedBytes clip_bytes;
    if (!o.clip.empty()) {
        if (Status s = read_file(o.clip, clip_bytes); !s) return Status::error("studio: " + s.message());
        pn_clip clip;
        if (const pn_result r = pn_clip_load(clip_bytes.data(), clip_bytes.size(), &clip); r != PN_OK)
            return Status::error("studio: " + o.clip + ": not a valid breath clip (.pnc): " + pn_result_message(r));
    }
    std::vector<std::string> side;
    if (converted.empty()) {
        nlohmann::json j;
        if (Status s = gltf_json(o.character, j); !s) return Status::error("studio: " + s.message());
        if (Status s = check_gltf_extensions(o.character, j); !s) return Status::error("studio: " + s.message());
        if (ext == ".gltf")
            if (Status s = gltf_side_files(o.character, j, side); !s) return Status::error("studio: " + s.message());
    }

    std::vector<uint32_t> affected(pn_baked_affected_count(&baked));
    pn_baked_affected_indices(&baked, affected.data(), (uint32_t)affected.size());
    std::vector<float> maps;
    if (Status s = vertex_maps(ch, affected, o.character, maps); !s) return Status::error("studio: " + s.message());

    std::error_code ec;
    fs::create_directories(o.out, ec);
    if (ec) return Status::error("studio: cannot create '" + o.out + "': " + ec.message());
    auto wrote = [&](const std::string& rel) { result.written.push_back(rel); };
    const std::string character_name = converted.empty() ? "character" + ext : "character.glb";
    for (int i = 0; kStudioPageFiles[i]; ++i) {
        const std::string f = kStudioPageFiles[i];
        if (f == "index.html") continue;  // written below with the path of three.js
        if (Status s = copy_file((fs::path(o.page_dir) / f).string(), o.out + "/" + f); !s) return Status::error("studio: " + s.message());
        wrote(f);
    }
    {
        AlignedBytes page;
        if (Status s = read_file((fs::path(o.page_dir) / "index.html").string(), page); !s) return Status::error("studio: " + s.message());
        std::string html((const char*)page.data(), page.size());
        for (size_t at; (at = html.find("{{THREE}}")) != std::string::npos;) html.replace(at, 9, o.three_path);
        if (Status s = write_file_atomic(o.out + "/index.html", html); !s) return Status::error("studio: " + s.message());
        wrote("index.html");
    }
    if (Status s = write_file_atomic(o.out + "/asset.pnb", asset.span()); !s) return Status::error("studio: " + s.message());
    wrote("asset.pnb");
    if (Status s = converted.empty() ? copy_file(o.character, o.out + "/" + character_name)
                                     : write_file_atomic(o.out + "/" + character_name, std::span<const uint8_t>(converted));
        !s)
        return Status::error("studio: " + s.message());
    wrote(character_name);
    for (const std::string& f : side) {
        if (Status s = copy_file((fs::path(o.character).parent_path() / f).string(), o.out + "/" + f); !s)
            return Status::error("studio: " + s.message());
        wrote(f);
    }
    if (!o.clip.empty()) {
        if (Status s = write_file_atomic(o.out + "/clip.pnc", clip_bytes.span()); !s) return Status::error("studio: " + s.message());
        wrote("clip.pnc");
    }
    if (Status s = write_file_atomic(o.out + "/studio_maps.bin",
                                     std::span<const uint8_t>((const uint8_t*)maps.data(), maps.size() * sizeof(float)));
        !s)
        return Status::error("studio: " + s.message());
    wrote("studio_maps.bin");

    nlohmann::ordered_json joints = nlohmann::ordered_json::array();
    for (uint32_t j = 0; j < pn_baked_joint_count(&baked); ++j) {
        const std::string name = pn_baked_joint_name(&baked, j);
        int node = -1;
        for (size_t n = 0; n < ch.nodes.size() && node < 0; ++n)
            if (ch.nodes[n].name == name) node = (int)n;
        if (node < 0) result.notes.push_back("pose joint '" + name + "' is not a node of " + o.character + "; the page skips it");
        joints.push_back({{"name", name}, {"node", node}});
    }
    if (joints.empty()) result.notes.push_back("the asset has no breathing-pose joints (its bake mapped no skeleton): pose intensity changes nothing");
    nlohmann::ordered_json m;
    m["version"] = 1;
    m["generator"] = "pneuma-bake studio";
    m["asset"] = "asset.pnb";
    m["asset_source"] = fs::path(o.asset).filename().string();
    m["character"] = character_name;
    m["character_source"] = fs::path(o.character).filename().string();
    m["clip"] = o.clip.empty() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json("clip.pnc");
    m["vertex_count"] = ch.vertex_count();
    m["affected_count"] = affected.size();
    m["maps"] = {{"file", "studio_maps.bin"}, {"floats_per_affected_vertex", 18},
                 {"layout", "position map (3x3, column-major, normalised frame -> mesh space), then normal map"}};
    m["primitives"] = primitives_json(ch);
    m["joints"] = joints;
    // The character's up and facing in the glTF scene (normalised = scale * R * scene, so R^T's
    // columns e_y and e_z), for the page's camera.
    const auto& R = ch.frame.rotation;  // column-major
    m["frame"] = {{"scale", ch.frame.scale}, {"up", axis_name(ch.frame.file_up)}, {"forward", axis_name(ch.frame.file_forward)},
                  {"up_world", {R[1], R[4], R[7]}}, {"forward_world", {R[2], R[5], R[8]}}, {"height_m", ch.height_m}};
    m["notes"] = result.notes;
    if (Status s = write_file_atomic(o.out + "/studio.json", m.dump(1)); !s) return Status::error("studio: " + s.message());
    wrote("studio.json");
    return {};
}

}  // namespace pneuma::baker
