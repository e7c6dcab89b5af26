// Breath clips as glTF animations: a morph-target "weights" channel appended to a tinygltf
// model. The character baker's glTF writer builds the mesh (one morph target per basis, or the
// collapsed A/B pair); this adds the animation that plays a clip on it.
#pragma once

#include <cstdint>
#include <string>

#include "pneuma/baker/clip.hpp"
#include "pneuma/baker/status.hpp"

namespace tinygltf {
class Model;
}

namespace pneuma::baker {

struct GltfAnimationOptions {
    std::string name = "breath";  // animation name
    int buffer = -1;              // buffer to append the keyframe data to; -1 = buffers[0] (created if none)
    bool step = false;            // STEP instead of LINEAR interpolation
};

// Appends one animation to `model`: a sampler whose input is `anim.times` (FLOAT SCALAR accessor
// with min/max) and output `anim.weights` (FLOAT SCALAR, times x target_count), and one channel
// targeting `node`'s "weights". The node must have a mesh whose every primitive has exactly
// anim.target_count morph targets (and mesh.weights, when present, that many entries). The data
// go into one new 4-byte-aligned buffer view per accessor at the end of the buffer. On error
// (naming the field) the model is left unchanged. `animation_index` receives the new index.
Status append_weights_animation(const MorphWeightsAnimation& anim, int node, tinygltf::Model& model,
                                const GltfAnimationOptions& options = {}, int* animation_index = nullptr);

// clip_morph_weights() followed by append_weights_animation(): `clip` played on the baked
// character whose morph targets `node`'s mesh carries.
Status append_clip_animation(const pn_clip& clip, const pn_baked& baked, const MorphWeightsOptions& weights,
                             int node, tinygltf::Model& model, const GltfAnimationOptions& options = {},
                             int* animation_index = nullptr);

}  // namespace pneuma::baker
