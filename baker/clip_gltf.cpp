// Breath clip -> glTF animation (weights channel) on a tinygltf model. glTF 2.0 rules followed:
// animation sampler input accessors are FLOAT SCALAR with min and max, strictly increasing;
// a weights output holds target_count values per keyframe; bufferView offsets are 4-aligned.
#include "pneuma/baker/clip_gltf.hpp"

#include <cmath>
#include <cstring>
#include "tinygltf_include.hpp"

namespace pneuma::baker {
namespace {

int append_floats(tinygltf::Model& m, int buffer, const std::vector<float>& data) {
    tinygltf::Buffer& b = m.buffers[(size_t)buffer];
    while (b.data.size() % 4) b.data.push_back(0);
    tinygltf::BufferView view;
    view.buffer = buffer;
    view.byteOffset = b.data.size();
    view.byteLength = data.size() * sizeof(float);
    const size_t at = b.data.size();
    b.data.resize(at + view.byteLength);
    std::memcpy(b.data.data() + at, data.data(), view.byteLength);
    m.bufferViews.push_back(view);
    return (int)m.bufferViews.size() - 1;
}

}  // namespace

Status append_weights_animation(const MorphWeightsAnimation& anim, int node, tinygltf::Model& model,
                                const GltfAnimationOptions& o, int* animation_index) {
    const std::string where = "glTF animation '" + o.name + "': ";
    if (node < 0 || (size_t)node >= model.nodes.size())
        return Status::error(where + "node " + std::to_string(node) + " does not exist (the model has " +
                             std::to_string(model.nodes.size()) + " nodes)");
    const int mesh = model.nodes[(size_t)node].mesh;
    if (mesh < 0 || (size_t)mesh >= model.meshes.size())
        return Status::error(where + "node " + std::to_string(node) + " has no mesh");
    const tinygltf::Mesh& me = model.meshes[(size_t)mesh];
    if (me.primitives.empty()) return Status::error(where + "mesh " + std::to_string(mesh) + " has no primitives");
    for (size_t p = 0; p < me.primitives.size(); ++p)
        if (me.primitives[p].targets.size() != anim.target_count)
            return Status::error(where + "mesh " + std::to_string(mesh) + " primitive " + std::to_string(p) + " has " +
                                 std::to_string(me.primitives[p].targets.size()) + " morph targets, the animation " +
                                 std::to_string(anim.target_count));
    if (!me.weights.empty() && me.weights.size() != anim.target_count)
        return Status::error(where + "mesh " + std::to_string(mesh) + " weights has " + std::to_string(me.weights.size()) +
                             " entries, the animation " + std::to_string(anim.target_count) + " targets");
    if (anim.target_count == 0) return Status::error(where + "target_count is 0");
    if (anim.times.empty()) return Status::error(where + "no keyframes (times is empty)");
    if (anim.weights.size() != anim.times.size() * anim.target_count)
        return Status::error(where + "weights has " + std::to_string(anim.weights.size()) + " values, expected times (" +
                             std::to_string(anim.times.size()) + ") x target_count (" +
                             std::to_string(anim.target_count) + ")");
    for (size_t f = 0; f < anim.times.size(); ++f) {
        if (!std::isfinite(anim.times[f]) || anim.times[f] < 0.f)
            return Status::error(where + "times[" + std::to_string(f) + "] is negative or not finite");
        if (f && !(anim.times[f] > anim.times[f - 1]))
            return Status::error(where + "times[" + std::to_string(f) + "] does not increase");
    }
    for (size_t i = 0; i < anim.weights.size(); ++i)
        if (!std::isfinite(anim.weights[i]))
            return Status::error(where + "weights[" + std::to_string(i) + "] is not finite");
    int buffer = o.buffer < 0 ? 0 : o.buffer;
    if (o.buffer >= 0 && (size_t)o.buffer >= model.buffers.size())
        return Status::error(where + "buffer " + std::to_string(o.buffer) + " does not exist");

    // All checks passed: from here on nothing fails, so the model is never left half-changed.
    if (model.buffers.empty()) model.buffers.emplace_back();
    tinygltf::Accessor in;
    in.bufferView = append_floats(model, buffer, anim.times);
    in.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
    in.type = TINYGLTF_TYPE_SCALAR;
    in.count = anim.times.size();
    in.minValues = {anim.times.front()};
    in.maxValues = {anim.times.back()};
    model.accessors.push_back(in);
    const int in_index = (int)model.accessors.size() - 1;

    tinygltf::Accessor out;
    out.bufferView = append_floats(model, buffer, anim.weights);
    out.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
    out.type = TINYGLTF_TYPE_SCALAR;
    out.count = anim.weights.size();
    model.accessors.push_back(out);
    const int out_index = (int)model.accessors.size() - 1;

    tinygltf::Animation a;
    a.name = o.name;
    tinygltf::AnimationSampler s;
    s.input = in_index;
    s.output = out_index;
    s.interpolation = o.step ? "STEP" : "LINEAR";
    a.samplers.push_back(s);
    tinygltf::AnimationChannel c;
    c.sampler = 0;
    c.target_node = node;
    c.target_path = "weights";
    a.channels.push_back(c);
    model.animations.push_back(a);
    if (animation_index) *animation_index = (int)model.animations.size() - 1;
    return {};
}

Status append_clip_animation(const pn_clip& clip, const pn_baked& baked, const MorphWeightsOptions& weights, int node,
                             tinygltf::Model& model, const GltfAnimationOptions& options, int* animation_index) {
    MorphWeightsAnimation anim;
    if (Status s = clip_morph_weights(clip, baked, weights, anim); !s) return s;
    return append_weights_animation(anim, node, model, options, animation_index);
}

}  // namespace pneuma::baker
