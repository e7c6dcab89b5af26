// Game characters in memory: import of glTF 2.0 (.gltf, .glb, KHR_draco_mesh_compression) and
// Wavefront OBJ into one neutral form, normalised to metres, Y up, +Z forward.
//
// Flattened vertex order (the order a .pnb baked for this character must use, see
// docs/characters.md): primitives in scene order (glTF: depth-first over the default scene's
// nodes, each node's mesh primitives in file order, one entry per node instance; OBJ: one
// primitive), and within each primitive the file's own vertex order (glTF: accessor element
// order after any Draco decode; OBJ: the order of the `v` lines). Flattened vertex
// primitives[p].first_vertex + i is vertex i of primitive p in the file.
#pragma once

#include <array>
#include <memory>
#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "pneuma/baker/status.hpp"

namespace pneuma::baker {

namespace detail {
struct GltfMaterialSet;   // tinygltf materials, textures, samplers and images (baker-private)
struct GltfAnimationSet;  // tinygltf animations with their keyframe bytes (baker-private)
}

enum class CharacterFormat { Gltf, Glb, Obj };
enum class RestPose { Unknown, TPose, APose, Other };
// An axis of the file frame, for the up and forward overrides.
enum class Axis { Auto, PosX, NegX, PosY, NegY, PosZ, NegZ };

// A node of the file's hierarchy, with its local transform as the file gave it.
struct CharacterNode {
    std::string name;
    int parent = -1;
    std::vector<int> children;
    bool has_matrix = false;                    // the file gave `matrix` (else TRS)
    std::array<double, 16> matrix{};            // column-major, when has_matrix
    std::array<double, 3> translation{0, 0, 0};
    std::array<double, 4> rotation{0, 0, 0, 1}; // quaternion x, y, z, w
    std::array<double, 3> scale{1, 1, 1};
    std::array<double, 16> world{};             // file frame, column-major (local composed with parents)
};

struct CharacterSkin {
    std::string name;
    std::vector<int> joints;                          // node indices
    std::vector<std::array<float, 16>> inverse_bind;  // one per joint, column-major (identity when absent)
    int skeleton = -1;                                // node index or -1
};

// One primitive of one node instance. Its vertices are the flattened range
// [first_vertex, first_vertex + vertex_count), in the file's order.
struct CharacterPrimitive {
    std::string name;  // "<mesh name>/<primitive index>" (glTF) or the OBJ file's stem
    int node = -1, mesh = -1, primitive = -1, skin = -1, material = -1;  // file indices (-1 none)
    uint32_t first_vertex = 0, vertex_count = 0;
    uint32_t first_index = 0, index_count = 0;  // triangle corners in Character::indices
    bool has_normals = false;    // the file gave normals (else computed, area weighted)
    bool has_texcoords = false;  // TEXCOORD_0 / vt
    bool has_skin = false;       // JOINTS_0 + WEIGHTS_0 and a skin
    // OBJ `o`/`g` groups: name and triangle-corner range inside this primitive's indices.
    struct Group {
        std::string name;
        uint32_t first_index = 0, index_count = 0;
    };
    std::vector<Group> groups;
};

// The transform applied to the file frame (after node transforms and skinning):
// normalised = scale * R * file. No translation: the origin stays where the file put it.
struct CharacterFrame {
    double scale = 1.0;                            // file units -> metres
    std::array<double, 9> rotation{1, 0, 0, 0, 1, 0, 0, 0, 1};  // R, column-major
    Axis file_up = Axis::PosY, file_forward = Axis::PosZ;        // what was detected or given
    std::string scale_reason, axes_reason;          // how they were decided, for reports
    // p_normalised = apply(p_file); p_file = unapply(p_normalised).
    std::array<double, 3> apply(const std::array<double, 3>& p) const;
    std::array<double, 3> unapply(const std::array<double, 3>& p) const;
};

struct Character {
    std::string source;  // path or name given to the importer
    CharacterFormat format = CharacterFormat::Glb;

    // Flattened per-vertex data (vertex_count() entries), normalised frame (metres, Y up, +Z forward).
    std::vector<float> positions;  // xyz
    std::vector<float> normals;    // xyz, unit length
    std::vector<float> texcoords;  // uv (0, 0 where the primitive has none)
    std::vector<uint16_t> joints;  // 4 per vertex, indices into the primitive's skin (0 where unskinned)
    std::vector<float> weights;    // 4 per vertex, sum 1 where skinned, 0 elsewhere
    std::vector<uint32_t> indices; // triangle list over flattened vertices

    // The file's own values, for writing back exactly: positions and normals in each
    // primitive's mesh space, and per vertex the 3x3 linear map (column-major) that takes a
    // mesh-space displacement into the normalised frame (frame * node or skinning matrix).
    std::vector<float> source_positions;
    std::vector<float> source_normals;
    std::vector<float> to_normalised;  // 9 floats per vertex

    std::vector<CharacterPrimitive> primitives;
    std::vector<CharacterNode> nodes;
    std::vector<int> scene_roots;  // root nodes of the scene that was read
    std::vector<CharacterSkin> skins;
    // Humanoid bones declared by a VRM extension (VRM 0.x "VRM" or 1.0 "VRMC_vrm"): VRM bone
    // name -> node index. Empty when the file has none.
    std::vector<std::pair<std::string, int>> vrm_bones;
    CharacterFrame frame;
    // glTF input: the file's materials, textures, samplers and images (encoded image bytes, never
    // decoded), which the glTF writer carries to its output unchanged, together with each
    // primitive's `material` and TEXCOORD_0. Null for OBJ and for characters built in code.
    std::shared_ptr<const detail::GltfMaterialSet> gltf_materials;
    // glTF input: the file's animations (samplers, channels, interpolation and keyframe bytes as
    // read; channels that are not valid glTF 2.0 left out, with a warning), which the glTF writer
    // carries to its output. Channels target indices of `nodes`. Null when the file has none.
    std::shared_ptr<const detail::GltfAnimationSet> gltf_animations;

    RestPose rest_pose = RestPose::Unknown;
    float arm_angle_deg = 0.f;     // upper arm below the horizontal, averaged over both arms
    std::string arm_angle_method;  // "joints" or "mesh"
    float height_m = 0.f;          // bounding-box extent along Y after normalisation

    std::vector<std::string> warnings;  // things that were skipped or repaired

    uint32_t vertex_count() const { return (uint32_t)(positions.size() / 3); }
    uint32_t triangle_count() const { return (uint32_t)(indices.size() / 3); }
    // The primitive holding flattened vertex v, and v's index inside it (the file's index).
    // Returns -1 when v is out of range.
    int locate(uint32_t v, uint32_t* index_in_primitive) const;
};

struct ImportOptions {
    // Up and forward axes of the file frame. Auto: the format's convention (glTF and OBJ:
    // +Y up, +Z forward), overridden by the skeleton when its joints map onto the humanoid
    // set (hips -> head is up, right -> left shoulder is +X).
    Axis up = Axis::Auto, forward = Axis::Auto;
    // File units per metre factor: 0 = auto (1 when the height is 0.3..3 file units, else the
    // first of 0.01 (cm), 0.1 (dm), 0.0254 (inch), 0.001 (mm) that gives the height closest to 1.7 m).
    double unit_scale = 0.0;
    // Joint mapping file (JSON, see joint_map.hpp) used for frame detection; empty for none.
    std::string joint_map_path;
    // Limits: inputs above these are refused before anything is allocated for them.
    uint64_t max_file_bytes = uint64_t(2) << 30;
    uint32_t max_vertices = 1u << 24;
    uint32_t max_triangles = 1u << 25;
};

// Reads a character from a file (.gltf, .glb or .obj, chosen by the bytes and the extension).
// Fills `out` completely or returns an error naming the file and field; never crashes on
// malformed input.
Status import_character(const std::string& path, const ImportOptions& options, Character& out);

// The same from bytes in memory. `name` labels errors and chooses the format by extension when
// the bytes are not GLB; `base_dir` resolves external .gltf buffers ("" refuses them).
Status import_character_from_memory(std::span<const uint8_t> bytes, const std::string& name,
                                    const std::string& base_dir, const ImportOptions& options, Character& out);

// Normalises units and axes and detects the rest pose: called by the importers, public for
// characters built in code. Expects positions/normals in the file frame and to_normalised
// holding the mesh -> file linear maps; replaces them with the normalised values.
Status normalise_character(Character& c, const ImportOptions& options);

// Checks the flattened arrays for consistency (sizes, finite values, index ranges, at least
// one non-degenerate triangle). Called by the importers.
Status validate_character(const Character& c);

const char* rest_pose_name(RestPose p);
const char* axis_name(Axis a);

}  // namespace pneuma::baker
