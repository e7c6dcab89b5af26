// glTF 2.0 / GLB output of a character with breathing as morph targets and a weights
// animation beside (or merged into) the character's own animations, optionally Draco compressed
// (morph targets then stay plain accessors in the decoded vertex order: the sequential Draco
// method keeps the order). docs/characters.md.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "pneuma/baker/character.hpp"
#include "pneuma/baker/status.hpp"
#include "pneuma/pneuma.h"

namespace pneuma::baker {

// Morph targets over the character's flattened vertices, normalised frame (metres).
struct MorphTargets {
    std::vector<std::string> names;
    std::vector<std::vector<float>> positions;  // per target: vertex_count * 3 deltas
    std::vector<std::vector<float>> normals;    // empty, or per target like positions
    std::vector<float> default_weights;         // mesh.weights (one per target)
};

enum class MorphMode {
    Bases,     // the M position-delta bases U_m; frame weights w_m(s, v) from pn_weights
    Collapsed  // two targets A(s), B(s) of pn_collapse for a fixed s; frame weights (1, v)
};

struct MorphTargetOptions {
    MorphMode mode = MorphMode::Bases;
    float s = 0.5f;             // Collapsed: the fixed breathing type; Bases: s of the default weights
    uint32_t k = UINT32_MAX;    // bases used (level of detail), clamped to basis_count
    bool normals = true;        // add normal deltas when the asset has normal bases
};

// Builds the targets from a loaded asset whose vertex order is the character's flattened order
// (vertex_count must equal pn_baked_vertex_count). Bases: pn_evaluate_sparse with one-hot
// weights, so each target is exactly the runtime's dequantised basis. Collapsed: pn_collapse.
Status morph_targets_from_baked(const pn_baked& baked, uint32_t vertex_count, const MorphTargetOptions& options,
                                MorphTargets& out);

// One sample of a breathing time series: time (seconds), breathing type s, volume v (litres).
struct BreathSample {
    float time_s = 0.f, s = 0.5f, v = 0.f;
};

// A weights animation: frame times and frames x target_count weights.
struct MorphAnimation {
    std::string name = "breathing";
    std::vector<float> times;
    std::vector<float> weights;
};

// Per-frame weights for `targets` built with `options`: Bases -> pn_weights(s, v) (first k),
// Collapsed -> (1, v). Times must be finite and strictly increasing.
Status breathing_animation(const pn_baked& baked, const MorphTargetOptions& options, std::span<const BreathSample> series,
                           MorphAnimation& out);

// Where the breathing weights animation goes when the character has animations of its own (a glTF
// character's walk, say), which the output keeps with their keyframe bytes unchanged.
enum class BreathingAnimationMode {
    Separate,  // its own animation (MorphAnimation::name, "breathing") after the character's: play both at once
    Merge      // a weights sampler and channels added to each of the character's animations, the breathing
               // clip looped over that animation's duration (its last keyframe time)
};

struct GltfExportOptions {
    bool binary = true;          // GLB; false writes .gltf JSON with the buffer as a data URI
    BreathingAnimationMode breathing_animation = BreathingAnimationMode::Separate;
    bool draco = false;          // KHR_draco_mesh_compression of attributes and indices
    int draco_position_bits = 16, draco_normal_bits = 10, draco_texcoord_bits = 12;  // 0 = lossless
    bool sparse_targets = false; // morph targets as sparse accessors (only moving vertices)
    std::string generator = "pneuma-bake";
};

// What to write: the character (its own positions, or `positions` overriding them, given in
// the normalised frame), optional morph targets and animation.
struct GltfScene {
    const Character* character = nullptr;
    const std::vector<float>* positions = nullptr;  // vertex_count * 3, normalised frame
    const std::vector<float>* normals = nullptr;    // same, optional
    const MorphTargets* targets = nullptr;
    const MorphAnimation* animation = nullptr;
};

// Writes the scene as glTF/GLB bytes in the character's original frame: the node hierarchy and
// skins as read, one mesh per node instance with that node's primitives, each primitive with
// POSITION, NORMAL, TEXCOORD_0 and JOINTS_0/WEIGHTS_0 where present, morph-target deltas mapped
// into each primitive's mesh space. The character's own animations (glTF input) come first, in
// file order, every translation, rotation and scale channel with its sampler's interpolation and
// keyframe bytes as read; the breathing animation follows (or is merged into each, see
// BreathingAnimationMode). The file's morph-weights channels are dropped (its morph targets are
// not carried over; on a mesh with breathing targets they would conflict with the breathing).
// `notes`, when given, receives what was dropped and why and what was kept, for reports.
// Deterministic (same input, same bytes).
Status write_character_gltf(const GltfScene& scene, const GltfExportOptions& options, std::vector<uint8_t>& out,
                            std::vector<std::string>* notes = nullptr);

// write_character_gltf, then write_file_atomic(path). `options.binary` follows the extension
// (.glb / .gltf).
Status save_character_gltf(const std::string& path, const GltfScene& scene, GltfExportOptions options,
                           std::vector<std::string>* notes = nullptr);

// Writes the character as OBJ (one `o` per primitive, v/vn per flattened vertex, triangles) in
// the original file frame (after node transforms), or in the normalised frame when asked.
// `positions`/`normals` override the character's (normalised frame) when non-null.
Status save_character_obj(const std::string& path, const Character& c, const std::vector<float>* positions,
                          const std::vector<float>* normals, bool normalised_frame = false);

}  // namespace pneuma::baker
