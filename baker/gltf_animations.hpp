// A glTF character's own animations as read (Character::gltf_animations), kept so the glTF writer
// can carry them to its output with their keyframe bytes unchanged, and the breathing weights
// animation written beside them or merged into each. Private to the baker: only gltf_import.cpp,
// gltf_animations.cpp and gltf_export.cpp see tinygltf types. docs/characters.md, "glTF output".
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "pneuma/baker/character.hpp"
#include "pneuma/baker/gltf_export.hpp"
#include "tinygltf_include.hpp"

namespace pneuma::baker::detail {

// A sampler's input or output: the accessor's type and its elements' bytes as the file stores
// them (its component type, normalisation and values), tightly packed: the bufferView's
// byteStride and any sparse substitution are resolved, nothing else is touched.
struct KeyframeData {
    int component_type = 0, type = 0;
    size_t count = 0;
    bool normalized = false;
    std::vector<double> min, max;  // the file's (outputs); for inputs recomputed from the times
    std::vector<uint8_t> bytes;
};

struct GltfAnimationSet {
    // The file's animations, each with the channels that are valid glTF 2.0 and the samplers they
    // use (sampler input/output index `keyframes`); channels target the file's node indices,
    // which Character::nodes and the writer keep. Extensions are left out (none is supported).
    std::vector<tinygltf::Animation> animations;
    std::vector<int> file_index;  // animations[i] is the file's animations[file_index[i]]
    std::vector<KeyframeData> keyframes;
    std::vector<std::string> notes;  // what was left out on reading, and why
};

// Reads model.animations. A channel is kept when its target node exists (and, for translation,
// rotation and scale, has no `matrix`), its path is translation, rotation, scale or weights, no
// earlier channel of its animation has the same target, and its sampler is valid: interpolation
// LINEAR, STEP or CUBICSPLINE; input a FLOAT SCALAR accessor of finite, non-negative, strictly
// increasing times; output of the type and component type glTF 2.0 allows for the path, with one
// element per input time (three for CUBICSPLINE; times the morph-target count for weights). What
// is not kept is named in `out.notes`. Accessor bytes are bounds-checked against their buffers.
void read_gltf_animations(const tinygltf::Model& model, const std::vector<CharacterNode>& nodes, GltfAnimationSet& out);

// What write_gltf_animations writes.
struct AnimationWrite {
    const GltfAnimationSet* source = nullptr;   // the character's animations (may be null)
    const MorphAnimation* breathing = nullptr;  // frames x target_count weights (may be null)
    size_t target_count = 0;                    // breathing morph targets per mesh
    std::vector<int> target_nodes;              // nodes whose mesh carries the breathing targets
    BreathingAnimationMode mode = BreathingAnimationMode::Separate;
};

// Appends the animations to model.animations and their keyframes as accessors, each in a new
// bufferView made by `view` (which returns its index). The character's animations come first, in
// file order, so their indices are the file's when none was dropped. A source weights channel is
// dropped with a note: the file's own morph targets are not carried over, so on a node with the
// breathing targets it would drive them with the file's weights (a conflict with the breathing
// animation), and elsewhere it would animate targets the output does not have. Separate: the
// breathing animation follows as its own animation. Merge: each of the character's animations
// gets one more sampler, the breathing weights looped over [0, its last keyframe time], and a
// weights channel per target node; without any animation of the character the breathing
// animation is written separately (noted). Notes go to `notes` when given.
Status write_gltf_animations(const AnimationWrite& w, const std::function<int(const void*, size_t)>& view,
                             tinygltf::Model& model, std::vector<std::string>* notes);

// The breathing weights over [0, end_s] with the clip looped from its first frame: keys at the
// clip's own frame times (shifted by whole periods, period = last - first frame time), the last
// frame of each period replaced by the next period's first, and a final key at end_s
// interpolated linearly. Refuses more than max_keys keys.
Status looped_breathing(const MorphAnimation& breathing, size_t target_count, double end_s, size_t max_keys,
                        std::vector<float>& times, std::vector<float>& weights);

}  // namespace pneuma::baker::detail
