// The character's own glTF animations, read with their keyframe bytes and written again beside the
// breathing weights animation (gltf_animations.hpp). glTF 2.0 rules followed (section 3.11 and
// the accessor rules of 3.6): sampler inputs are FLOAT SCALAR times with min and max, >= 0 and
// strictly increasing, relative to t = 0 of their animation; outputs have the type and component
// type the target path allows and one element per key (three for CUBICSPLINE: in-tangent, value,
// out-tangent); an animation has at least one channel and no two channels with the same target.
#include "gltf_animations.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <set>
#include <span>
#include <utility>

namespace pneuma::baker::detail {
namespace {

std::string itos(uint64_t v) { return std::to_string(v); }
std::string fixed2(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.2f", v);
    return b;
}

// A sparse accessor with no bufferView is zeros plus its sparse values: its dense size is not
// bounded by the file, so it is bounded here (far above any real animation's keyframes).
constexpr uint64_t kMaxSparseDenseBytes = uint64_t(64) << 20;

bool is_normalized_int(int ct) {
    return ct == TINYGLTF_COMPONENT_TYPE_BYTE || ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ||
           ct == TINYGLTF_COMPONENT_TYPE_SHORT || ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT;
}

// The bytes of bufferView `bv`, or an empty span and `why` when it lies outside its buffer.
bool view_span(const tinygltf::Model& m, int bv, const std::string& what, std::string& why, const uint8_t*& data, size_t& size,
               size_t& stride) {
    if (bv < 0 || (size_t)bv >= m.bufferViews.size()) return why = what + ": bufferView " + std::to_string(bv) + " does not exist", false;
    const tinygltf::BufferView& v = m.bufferViews[bv];
    if (v.buffer < 0 || (size_t)v.buffer >= m.buffers.size())
        return why = "bufferViews[" + itos(bv) + "].buffer " + std::to_string(v.buffer) + " does not exist", false;
    const std::vector<unsigned char>& b = m.buffers[v.buffer].data;
    if (v.byteOffset > b.size() || v.byteLength > b.size() - v.byteOffset)
        return why = "bufferViews[" + itos(bv) + "] lies outside buffer " + std::to_string(v.buffer), false;
    data = b.data() + v.byteOffset, size = v.byteLength, stride = v.byteStride;
    return true;
}

// Accessor `index`'s elements, tightly packed, after bounds checks; false and `why` otherwise.
bool read_keyframes(const tinygltf::Model& m, int index, std::string& why, KeyframeData& out) {
    const std::string at = "accessors[" + std::to_string(index) + "]";
    if (index < 0 || (size_t)index >= m.accessors.size()) return why = at + " does not exist", false;
    const tinygltf::Accessor& a = m.accessors[index];
    const int comps = tinygltf::GetNumComponentsInType((uint32_t)a.type);
    const int cs = tinygltf::GetComponentSizeInBytes((uint32_t)a.componentType);
    if (comps <= 0 || cs <= 0) return why = at + ": invalid type or componentType", false;
    if (a.count == 0) return why = at + ".count is 0", false;
    const uint64_t elem = uint64_t(comps) * cs;
    out = KeyframeData{};
    out.component_type = a.componentType, out.type = a.type, out.count = a.count, out.normalized = a.normalized;
    out.min = a.minValues, out.max = a.maxValues;
    if (a.bufferView >= 0) {
        const uint8_t* d;
        size_t size, stride;
        if (!view_span(m, a.bufferView, at, why, d, size, stride)) return false;
        if (stride == 0) stride = elem;
        if (stride < elem) return why = at + ": byteStride " + itos(stride) + " is below the element size " + itos(elem), false;
        // (count - 1) * stride + elem bytes from byteOffset, checked without overflow.
        if (a.byteOffset > size || elem > size - a.byteOffset || (a.count > 1 && (size - a.byteOffset - elem) / stride < a.count - 1))
            return why = at + ": " + itos(a.count) + " elements run past bufferViews[" + std::to_string(a.bufferView) + "]", false;
        out.bytes.resize(a.count * elem);
        for (size_t i = 0; i < a.count; ++i) std::memcpy(&out.bytes[i * elem], d + a.byteOffset + i * stride, elem);
    } else {
        if (!a.sparse.isSparse) return why = at + " has no bufferView and is not sparse", false;
        if (a.count > kMaxSparseDenseBytes / elem)
            return why = at + ": a sparse accessor of " + itos(a.count) + " elements of " + itos(elem) + " bytes is above the limit of " +
                         itos(kMaxSparseDenseBytes) + " bytes", false;
        out.bytes.assign(a.count * elem, 0);
    }
    if (a.sparse.isSparse) {
        const uint64_t n = (uint64_t)std::max(a.sparse.count, 0);
        const int ict = a.sparse.indices.componentType;
        const int ics = tinygltf::GetComponentSizeInBytes((uint32_t)ict);
        if (n == 0 || n > a.count) return why = at + ".sparse.count " + std::to_string(a.sparse.count) + " is out of range", false;
        if (ict != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && ict != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
            ict != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
            return why = at + ".sparse.indices.componentType is not an unsigned integer type", false;
        const uint8_t *id, *vd;
        size_t isz, vsz, unused;
        if (!view_span(m, a.sparse.indices.bufferView, at + ".sparse.indices", why, id, isz, unused)) return false;
        if (!view_span(m, a.sparse.values.bufferView, at + ".sparse.values", why, vd, vsz, unused)) return false;
        const uint64_t io = (uint64_t)std::max(a.sparse.indices.byteOffset, 0), vo = (uint64_t)std::max(a.sparse.values.byteOffset, 0);
        if (io + n * ics > isz || vo + n * elem > vsz) return why = at + ".sparse: indices or values run past their bufferView", false;
        for (uint64_t k = 0; k < n; ++k) {
            uint32_t i = 0;
            if (ics == 1) i = id[io + k];
            else if (ics == 2) { uint16_t s; std::memcpy(&s, id + io + k * 2, 2); i = s; }
            else std::memcpy(&i, id + io + k * 4, 4);
            if (i >= a.count) return why = at + ".sparse.indices[" + itos(k) + "] = " + itos(i) + " is not below count " + itos(a.count), false;
            std::memcpy(&out.bytes[i * elem], vd + vo + k * elem, elem);
        }
    }
    return true;
}

std::vector<float> as_floats(const KeyframeData& k) {
    std::vector<float> f(k.bytes.size() / 4);
    if (!f.empty()) std::memcpy(f.data(), k.bytes.data(), f.size() * 4);
    return f;
}

// Why `in` cannot be a sampler input ("" when it can); fills its min and max.
std::string check_input(KeyframeData& in) {
    if (in.type != TINYGLTF_TYPE_SCALAR || in.component_type != TINYGLTF_COMPONENT_TYPE_FLOAT)
        return "the input is not a FLOAT SCALAR accessor";
    const std::vector<float> t = as_floats(in);
    for (size_t i = 0; i < t.size(); ++i) {
        if (!std::isfinite(t[i]) || t[i] < 0.f) return "input time " + itos(i) + " is negative or not finite";
        if (i && !(t[i] > t[i - 1])) return "input time " + itos(i) + " does not increase";
    }
    in.min = {(double)t.front()}, in.max = {(double)t.back()};
    return "";
}

// Why `out` cannot animate `path` for `keys` input times ("" when it can); targets: the morph
// target count of the node's mesh (weights).
std::string check_output(const KeyframeData& out, const std::string& path, const std::string& interp, size_t keys, size_t targets) {
    const bool vec3 = path == "translation" || path == "scale";
    const int want = vec3 ? TINYGLTF_TYPE_VEC3 : path == "rotation" ? TINYGLTF_TYPE_VEC4 : TINYGLTF_TYPE_SCALAR;
    if (out.type != want) return "the output's type does not fit " + path;
    const bool fl = out.component_type == TINYGLTF_COMPONENT_TYPE_FLOAT;
    if (!(fl && !out.normalized) && (vec3 || !(out.normalized && is_normalized_int(out.component_type))))
        return "the output's component type is not allowed for " + path;
    const size_t per_key = (interp == "CUBICSPLINE" ? 3 : 1) * (path == "weights" ? targets : 1);
    if (out.count != keys * per_key)
        return "the output has " + itos(out.count) + " elements, " + itos(keys) + " keys need " + itos(keys * per_key);
    if (fl)
        for (float v : as_floats(out))
            if (!std::isfinite(v)) return "the output has a value that is not finite";
    return "";
}

size_t morph_target_count(const tinygltf::Model& m, int mesh) {
    if (mesh < 0 || (size_t)mesh >= m.meshes.size() || m.meshes[mesh].primitives.empty()) return 0;
    return m.meshes[mesh].primitives[0].targets.size();
}

// Why channel `ch` cannot target its node and path ("" when it can).
std::string check_target(const tinygltf::Model& m, const std::vector<CharacterNode>& nodes, const tinygltf::AnimationChannel& ch) {
    const std::string& path = ch.target_path;
    if (ch.target_node < 0 || (size_t)ch.target_node >= nodes.size() || (size_t)ch.target_node >= m.nodes.size())
        return "its target node " + std::to_string(ch.target_node) + " does not exist";
    if (path != "translation" && path != "rotation" && path != "scale" && path != "weights")
        return "path '" + path + "' is not translation, rotation, scale or weights";
    if (path != "weights" && nodes[ch.target_node].has_matrix) return "its node has a matrix, which glTF does not animate";
    if (path == "weights" && morph_target_count(m, m.nodes[ch.target_node].mesh) == 0) return "its node has no mesh with morph targets";
    return "";
}

std::string channel_label(const tinygltf::Model& m, size_t a, size_t c) {
    const tinygltf::Animation& an = m.animations[a];
    std::string s = "animations[" + itos(a) + "]" + (an.name.empty() ? "" : " '" + an.name + "'") + ".channels[" + itos(c) + "]";
    const tinygltf::AnimationChannel& ch = an.channels[c];
    if (ch.target_node >= 0 && (size_t)ch.target_node < m.nodes.size())
        s += " (node " + std::to_string(ch.target_node) + " '" + m.nodes[ch.target_node].name + "', " + ch.target_path + ")";
    return s;
}

}  // namespace

void read_gltf_animations(const tinygltf::Model& model, const std::vector<CharacterNode>& nodes, GltfAnimationSet& out) {
    out = GltfAnimationSet{};
    std::map<int, int> kept_accessor;              // file accessor -> keyframes index
    std::map<int, std::string> refused_accessor;   // file accessor -> why
    auto keyframes = [&](int index, std::string& why) -> int {
        if (auto it = kept_accessor.find(index); it != kept_accessor.end()) return it->second;
        if (auto it = refused_accessor.find(index); it != refused_accessor.end()) return why = it->second, -1;
        KeyframeData k;
        if (!read_keyframes(model, index, why, k)) return refused_accessor[index] = why, -1;
        out.keyframes.push_back(std::move(k));
        return kept_accessor[index] = (int)out.keyframes.size() - 1;
    };
    for (size_t ai = 0; ai < model.animations.size(); ++ai) {
        const tinygltf::Animation& src = model.animations[ai];
        tinygltf::Animation a;
        a.name = src.name;
        a.extras = src.extras;
        std::map<int, int> sampler_map;  // file sampler -> a.samplers index
        std::set<std::pair<int, std::string>> targets;
        for (size_t ci = 0; ci < src.channels.size(); ++ci) {
            const tinygltf::AnimationChannel& ch = src.channels[ci];
            const std::string& path = ch.target_path;
            std::string why = check_target(model, nodes, ch);
            if (why.empty() && targets.count({ch.target_node, path})) why = "an earlier channel of the animation has the same target";
            if (why.empty() && (ch.sampler < 0 || (size_t)ch.sampler >= src.samplers.size()))
                why = "sampler " + std::to_string(ch.sampler) + " does not exist";
            if (why.empty() && !sampler_map.count(ch.sampler)) {
                const tinygltf::AnimationSampler& s = src.samplers[ch.sampler];
                int in = -1, o = -1;
                if (s.interpolation != "LINEAR" && s.interpolation != "STEP" && s.interpolation != "CUBICSPLINE")
                    why = "interpolation '" + s.interpolation + "' is not LINEAR, STEP or CUBICSPLINE";
                if (why.empty() && (in = keyframes(s.input, why)) >= 0) why = check_input(out.keyframes[in]);
                if (why.empty()) o = keyframes(s.output, why);
                if (why.empty()) {
                    tinygltf::AnimationSampler w;
                    w.input = in, w.output = o, w.interpolation = s.interpolation, w.extras = s.extras;
                    a.samplers.push_back(w);
                    sampler_map[ch.sampler] = (int)a.samplers.size() - 1;
                } else {
                    why = "samplers[" + std::to_string(ch.sampler) + "]: " + why;
                }
            }
            if (why.empty()) {
                const tinygltf::AnimationSampler& w = a.samplers[sampler_map[ch.sampler]];
                why = check_output(out.keyframes[w.output], path, w.interpolation, out.keyframes[w.input].count,
                                   morph_target_count(model, model.nodes[ch.target_node].mesh));
                if (!why.empty()) why = "samplers[" + std::to_string(ch.sampler) + "]: " + why;
            }
            if (!why.empty()) {
                out.notes.push_back(channel_label(model, ai, ci) + " left out: " + why);
                continue;
            }
            tinygltf::AnimationChannel k;
            k.sampler = sampler_map[ch.sampler], k.target_node = ch.target_node, k.target_path = path, k.extras = ch.extras;
            a.channels.push_back(k);
            targets.insert({ch.target_node, path});
        }
        if (a.channels.empty()) {
            out.notes.push_back("animations[" + itos(ai) + "]" + (src.name.empty() ? "" : " '" + src.name + "'") +
                                " left out: none of its " + itos(src.channels.size()) + " channels can be kept");
            continue;
        }
        out.animations.push_back(std::move(a));
        out.file_index.push_back((int)ai);
    }
}

Status looped_breathing(const MorphAnimation& b, size_t T, double end_s, size_t max_keys, std::vector<float>& times,
                        std::vector<float>& weights) {
    times.clear(), weights.clear();
    const size_t n = b.times.size();
    if (n == 0 || T == 0 || b.weights.size() != n * T) return Status::error("breathing animation: no frames, or weights do not match");
    if (!(end_s >= 0) || !std::isfinite(end_s)) return Status::error("breathing animation: the end time must be finite and >= 0");
    const double t0 = b.times.front(), period = (double)b.times.back() - t0;
    auto frame = [&](size_t i) { return std::span<const float>(b.weights).subspan(i * T, T); };
    auto push = [&](double t, std::span<const float> w) {
        times.push_back((float)t);
        weights.insert(weights.end(), w.begin(), w.end());
    };
    if (n == 1 || !(period > 0)) {
        push(0.0, frame(0));
        if (end_s > 0) push(end_s, frame(0));
        return {};
    }
    // Keys per period: frames 0 .. n-2 (frame n-1 coincides with the next period's frame 0).
    const double periods = std::ceil(end_s / period);
    if (periods * double(n - 1) + 2 > (double)max_keys)
        return Status::error("breathing animation: looping the " + std::to_string(period) + " s clip over " + std::to_string(end_s) +
                             " s needs more than " + itos(max_keys) + " keys");
    for (size_t k = 0; k < (size_t)periods; ++k)
        for (size_t i = 0; i + 1 < n; ++i) {
            const double t = double(k) * period + ((double)b.times[i] - t0);
            if (t >= end_s) break;
            if (!times.empty() && !((float)t > times.back())) continue;  // float rounding
            push(t, frame(i));
        }
    // The last key: the clip at end_s, phase in (0, period] so a clip as long as the animation
    // ends on its own last frame.
    double phase = end_s - std::floor(end_s / period) * period;
    if (phase == 0 && end_s > 0) phase = period;
    const double bt = t0 + phase;
    size_t j = (size_t)(std::upper_bound(b.times.begin(), b.times.end(), (float)bt) - b.times.begin());
    j = std::clamp<size_t>(j, 1, n - 1);
    const double ta = b.times[j - 1], tb = b.times[j], u = tb > ta ? std::clamp((bt - ta) / (tb - ta), 0.0, 1.0) : 1.0;
    std::vector<float> w(T);
    for (size_t m = 0; m < T; ++m) w[m] = (float)((1 - u) * frame(j - 1)[m] + u * frame(j)[m]);
    while (!times.empty() && !(times.back() < (float)end_s)) times.pop_back(), weights.resize(weights.size() - T);
    push(end_s, w);
    return {};
}

namespace {

// Copies keyframes into model accessors once each; returns the accessor index.
struct KeyframeWriter {
    const std::function<int(const void*, size_t)>& view;
    tinygltf::Model& model;
    std::map<const KeyframeData*, int> written;

    int put(const KeyframeData& k) {
        if (auto it = written.find(&k); it != written.end()) return it->second;
        tinygltf::Accessor a;
        a.bufferView = view(k.bytes.data(), k.bytes.size());
        a.componentType = k.component_type, a.type = k.type, a.count = k.count, a.normalized = k.normalized;
        a.minValues = k.min, a.maxValues = k.max;
        model.accessors.push_back(a);
        return written[&k] = (int)model.accessors.size() - 1;
    }
    int floats(const std::vector<float>& v, int type, size_t count, bool minmax) {
        KeyframeData k;
        k.component_type = TINYGLTF_COMPONENT_TYPE_FLOAT, k.type = type, k.count = count;
        k.bytes.resize(v.size() * 4);
        if (!v.empty()) std::memcpy(k.bytes.data(), v.data(), k.bytes.size());
        if (minmax && !v.empty()) k.min = {(double)*std::min_element(v.begin(), v.end())}, k.max = {(double)*std::max_element(v.begin(), v.end())};
        tinygltf::Accessor a;
        a.bufferView = view(k.bytes.data(), k.bytes.size());
        a.componentType = k.component_type, a.type = k.type, a.count = k.count;
        a.minValues = k.min, a.maxValues = k.max;
        model.accessors.push_back(a);
        return (int)model.accessors.size() - 1;
    }
};

// Adds a sampler of `times` / `weights` and one weights channel per target node to `a`.
void add_weights(tinygltf::Animation& a, KeyframeWriter& kw, const std::vector<float>& times, const std::vector<float>& weights,
                 const std::vector<int>& nodes) {
    tinygltf::AnimationSampler s;
    s.input = kw.floats(times, TINYGLTF_TYPE_SCALAR, times.size(), true);
    s.output = kw.floats(weights, TINYGLTF_TYPE_SCALAR, weights.size(), false);
    s.interpolation = "LINEAR";
    a.samplers.push_back(s);
    for (int n : nodes) {
        tinygltf::AnimationChannel ch;
        ch.sampler = (int)a.samplers.size() - 1, ch.target_node = n, ch.target_path = "weights";
        a.channels.push_back(ch);
    }
}

}  // namespace

Status write_gltf_animations(const AnimationWrite& w, const std::function<int(const void*, size_t)>& view, tinygltf::Model& model,
                             std::vector<std::string>* notes) {
    auto note = [&](const std::string& s) {
        if (notes) notes->push_back(s);
    };
    if (w.breathing && (w.target_count == 0 || w.breathing->times.empty() ||
                        w.breathing->weights.size() != w.breathing->times.size() * w.target_count))
        return Status::error("breathing animation: " + itos(w.breathing->weights.size()) + " weights for " +
                             itos(w.breathing->times.size()) + " frames of " + itos(w.target_count) + " targets");
    const std::set<int> target_nodes(w.target_nodes.begin(), w.target_nodes.end());
    KeyframeWriter kw{view, model, {}};
    std::vector<tinygltf::Animation> own;
    std::vector<std::string> own_label;  // "animations[i] 'name'" of the file
    if (w.source) {
        for (const std::string& n : w.source->notes) note("glTF output: " + n);
        for (size_t ai = 0; ai < w.source->animations.size(); ++ai) {
            const tinygltf::Animation& src = w.source->animations[ai];
            const std::string label = "animations[" + std::to_string(w.source->file_index[ai]) + "]" +
                                      (src.name.empty() ? "" : " '" + src.name + "'");
            tinygltf::Animation a;
            a.name = src.name, a.extras = src.extras;
            std::map<int, int> sampler_map;
            for (const tinygltf::AnimationChannel& ch : src.channels) {
                if (ch.target_path == "weights") {
                    note("glTF output: " + label + ": the weights channel of node " + std::to_string(ch.target_node) + " is dropped: " +
                         (target_nodes.count(ch.target_node)
                              ? "the node's mesh gets the breathing morph targets, which the file's weights would drive in place of "
                                "its own targets (not carried over); the breathing animation drives them"
                              : "the file's own morph targets are not carried over"));
                    continue;
                }
                if (!sampler_map.count(ch.sampler)) {
                    const tinygltf::AnimationSampler& s = src.samplers[ch.sampler];
                    tinygltf::AnimationSampler o;
                    o.input = kw.put(w.source->keyframes[s.input]);
                    o.output = kw.put(w.source->keyframes[s.output]);
                    o.interpolation = s.interpolation, o.extras = s.extras;
                    a.samplers.push_back(o);
                    sampler_map[ch.sampler] = (int)a.samplers.size() - 1;
                }
                tinygltf::AnimationChannel o = ch;
                o.sampler = sampler_map[ch.sampler];
                a.channels.push_back(o);
            }
            if (a.channels.empty()) {
                note("glTF output: " + label + " left out: it animates only morph weights, whose channels are dropped");
                continue;
            }
            own.push_back(std::move(a));
            own_label.push_back(label);
        }
    }
    size_t channels = 0;
    for (const tinygltf::Animation& a : own) channels += a.channels.size();
    const bool merge = w.mode == BreathingAnimationMode::Merge && w.breathing;
    if (merge && own.empty()) note("glTF output: the character has no animation to merge the breathing into; it is written separately");
    if (merge && !own.empty()) {
        for (size_t ai = 0; ai < own.size(); ++ai) {
            tinygltf::Animation& a = own[ai];
            double end = 0;
            for (const tinygltf::AnimationSampler& s : a.samplers) end = std::max(end, model.accessors[s.input].maxValues.at(0));
            std::vector<float> times, weights;
            if (Status s = looped_breathing(*w.breathing, w.target_count, end, size_t(1) << 20, times, weights); !s)
                return Status::error("merging the breathing into " + own_label[ai] + ": " + s.message() +
                                     "; write it separately instead");
            add_weights(a, kw, times, weights, w.target_nodes);
            // Merged, the breathing loops with the animation: say when that cuts a breath short.
            const double period = (double)w.breathing->times.back() - w.breathing->times.front();
            const double cycles = period > 0 ? end / period : 0, part = cycles - std::floor(cycles + 1e-3);
            if (period > 0 && cycles < 1 - 1e-3)
                note("glTF output: the " + fixed2(period) + " s breathing clip is longer than " + own_label[ai] + " (" + fixed2(end) +
                     " s): merged, each loop of it plays only the clip's first " + fixed2(end) + " s (write it separately to play the whole clip)");
            else if (period > 0 && part > 1e-3)
                note("glTF output: " + own_label[ai] + " (" + fixed2(end) + " s) holds " + fixed2(cycles) + " loops of the " + fixed2(period) +
                     " s breathing clip: where it loops, the breathing restarts from the clip's start");
        }
    }
    for (tinygltf::Animation& a : own) model.animations.push_back(std::move(a));
    if (w.breathing && !(merge && !own.empty())) {
        tinygltf::Animation a;
        a.name = w.breathing->name;
        add_weights(a, kw, w.breathing->times, w.breathing->weights, w.target_nodes);
        model.animations.push_back(std::move(a));
    }
    if (w.source && !w.source->animations.empty())
        note("glTF output: " + itos(own.size()) + " animation(s) of the character kept (" + itos(channels) + " channels" +
             (merge && !own.empty() ? ", each with the breathing weights merged in" : w.breathing ? ", breathing as its own animation" : "") + ")");
    return {};
}

}  // namespace pneuma::baker::detail
