// A clip appended to a tinygltf model as an animation with a weights channel: the structure
// follows glTF 2.0 (FLOAT SCALAR input with min/max, weights output of frames x targets,
// channel path "weights" on the node), it survives a GLB write and read, the keyframes equal
// clip_morph_weights, and bad requests fail naming the field without touching the model.
#include <doctest/doctest.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <sstream>
#include "../baker/tinygltf_include.hpp"

#include "clip_support.hpp"
#include "gltf_validator.hpp"
#include "pneuma/baker/clip_gltf.hpp"
#include "support.hpp"

using namespace pneuma_test;
namespace pb = pneuma::baker;

namespace {

// A minimal model: one triangle whose primitive carries `targets` POSITION morph targets,
// on node 0 of scene 0 (what the character baker's glTF writer produces, reduced).
tinygltf::Model triangle_model(int targets) {
    tinygltf::Model m;
    m.asset.version = "2.0";
    m.buffers.emplace_back();
    std::vector<float> pos = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    auto add = [&](const std::vector<float>& f) {
        tinygltf::Buffer& b = m.buffers[0];
        tinygltf::BufferView v;
        v.buffer = 0;
        v.byteOffset = b.data.size();
        v.byteLength = f.size() * 4;
        v.target = TINYGLTF_TARGET_ARRAY_BUFFER;
        b.data.resize(b.data.size() + v.byteLength);
        std::memcpy(b.data.data() + v.byteOffset, f.data(), v.byteLength);
        m.bufferViews.push_back(v);
        tinygltf::Accessor a;
        a.bufferView = (int)m.bufferViews.size() - 1;
        a.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
        a.type = TINYGLTF_TYPE_VEC3;
        a.count = 3;
        a.minValues = {f[0], f[1], f[2]};  // the bounds of the data (the glTF Validator checks them)
        a.maxValues = a.minValues;
        for (size_t i = 0; i < f.size(); ++i) {
            a.minValues[i % 3] = std::min(a.minValues[i % 3], (double)f[i]);
            a.maxValues[i % 3] = std::max(a.maxValues[i % 3], (double)f[i]);
        }
        m.accessors.push_back(a);
        return (int)m.accessors.size() - 1;
    };
    tinygltf::Primitive p;
    p.attributes["POSITION"] = add(pos);
    p.mode = TINYGLTF_MODE_TRIANGLES;
    for (int t = 0; t < targets; ++t) p.targets.push_back({{"POSITION", add({0, 0, 0.01f * (t + 1), 0, 0, 0, 0, 0, 0})}});
    tinygltf::Mesh mesh;
    mesh.primitives.push_back(p);
    mesh.weights.assign((size_t)targets, 0.0);
    m.meshes.push_back(mesh);
    tinygltf::Node n;
    n.mesh = 0;
    m.nodes.push_back(n);
    tinygltf::Scene s;
    s.nodes = {0};
    m.scenes.push_back(s);
    m.defaultScene = 0;
    return m;
}

std::vector<float> read_floats(const tinygltf::Model& m, int accessor) {
    const tinygltf::Accessor& a = m.accessors[(size_t)accessor];
    const tinygltf::BufferView& v = m.bufferViews[(size_t)a.bufferView];
    const tinygltf::Buffer& b = m.buffers[(size_t)v.buffer];
    std::vector<float> out(a.count * (size_t)tinygltf::GetNumComponentsInType((uint32_t)a.type));
    std::memcpy(out.data(), b.data.data() + v.byteOffset + a.byteOffset, out.size() * 4);
    return out;
}

}  // namespace

TEST_CASE("a clip becomes a glTF animation with a weights channel, through a GLB round trip") {
    Asset asset;
    pb::SyntheticAssetOptions so;
    so.vertex_count = 400;
    so.basis_count = 5;
    so.s_knots = 5;
    REQUIRE(build(asset, so));
    ClipAsset c;
    REQUIRE(procedural_clip(c, PN_BREATH_REST, 10.f));

    tinygltf::Model model = triangle_model(5);
    const size_t accessors_before = model.accessors.size();
    pb::MorphWeightsOptions wo;
    wo.fps = 30;
    int index = -1;
    REQUIRE(pb::append_clip_animation(c.clip, asset.baked, wo, 0, model, {}, &index));
    CHECK(index == 0);
    REQUIRE(model.animations.size() == 1);
    const tinygltf::Animation& an = model.animations[0];
    CHECK(an.name == "breath");
    REQUIRE(an.channels.size() == 1);
    REQUIRE(an.samplers.size() == 1);
    CHECK(an.channels[0].target_node == 0);
    CHECK(an.channels[0].target_path == "weights");
    CHECK(an.samplers[0].interpolation == "LINEAR");
    CHECK(model.accessors.size() == accessors_before + 2);

    pb::MorphWeightsAnimation expect;
    REQUIRE(pb::clip_morph_weights(c.clip, asset.baked, wo, expect));

    // Write a GLB to memory and read it back.
    tinygltf::TinyGLTF io;
    std::ostringstream glb;
    REQUIRE(io.WriteGltfSceneToStream(&model, glb, false, true));
    const std::string bytes = glb.str();
    REQUIRE(bytes.size() > 12);
    CHECK(std::memcmp(bytes.data(), "glTF", 4) == 0);
    const std::string file = (std::filesystem::temp_directory_path() / "pneuma_clip_animation.glb").string();
    REQUIRE(pb::write_file_atomic(file, std::span<const uint8_t>((const uint8_t*)bytes.data(), bytes.size())));
    pneuma_test::check_gltf_valid({file});
    std::filesystem::remove(file);
    tinygltf::Model back;
    std::string err, warn;
    REQUIRE_MESSAGE(io.LoadBinaryFromMemory(&back, &err, &warn, (const unsigned char*)bytes.data(), (unsigned)bytes.size()),
                    err);
    REQUIRE(back.animations.size() == 1);
    const tinygltf::AnimationSampler& s = back.animations[0].samplers[0];
    const tinygltf::Accessor& in = back.accessors[(size_t)s.input];
    const tinygltf::Accessor& out = back.accessors[(size_t)s.output];
    CHECK(in.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT);
    CHECK(in.type == TINYGLTF_TYPE_SCALAR);
    CHECK(out.type == TINYGLTF_TYPE_SCALAR);
    REQUIRE(in.minValues.size() == 1);
    REQUIRE(in.maxValues.size() == 1);
    CHECK(in.minValues[0] == 0.0);
    CHECK(in.maxValues[0] == doctest::Approx(pn_clip_duration(&c.clip)));
    CHECK(out.count == in.count * 5);
    for (const tinygltf::BufferView& v : back.bufferViews) CHECK(v.byteOffset % 4 == 0);
    CHECK(read_floats(back, s.input) == expect.times);
    CHECK(read_floats(back, s.output) == expect.weights);
    CHECK(back.animations[0].channels[0].target_path == "weights");
    // The mesh data before the animation is untouched.
    CHECK(read_floats(back, back.meshes[0].primitives[0].attributes.at("POSITION")) ==
          std::vector<float>{0, 0, 0, 1, 0, 0, 0, 1, 0});

    // A second animation (collapsed A/B pair, fixed share, STEP) on a two-target mesh.
    tinygltf::Model ab = triangle_model(2);
    wo.collapsed = true;
    wo.share = 0.5f;
    pb::GltfAnimationOptions go;
    go.name = "breath_ab";
    go.step = true;
    REQUIRE(pb::append_clip_animation(c.clip, asset.baked, wo, 0, ab, go));
    CHECK(ab.animations[0].samplers[0].interpolation == "STEP");
    const std::vector<float> w = read_floats(ab, ab.animations[0].samplers[0].output);
    REQUIRE(w.size() % 2 == 0);
    for (size_t f = 0; f < w.size(); f += 2) CHECK(w[f] == 1.f);
}

TEST_CASE("bad glTF animation requests name the field and leave the model unchanged") {
    pb::MorphWeightsAnimation anim;
    anim.target_count = 3;
    anim.times = {0.f, 0.5f, 1.f};
    anim.weights.assign(9, 0.25f);
    struct Case {
        int node, targets;
        pb::MorphWeightsAnimation a;
        std::string needle;
    };
    auto with = [&](auto f) {
        pb::MorphWeightsAnimation a = anim;
        f(a);
        return a;
    };
    const Case cases[] = {
        {3, 3, anim, "node 3 does not exist (the model has 1 nodes)"},
        {0, 4, anim, "primitive 0 has 4 morph targets, the animation 3"},
        {0, 3, with([](auto& a) { a.weights.pop_back(); }), "weights has 8 values, expected times (3) x target_count (3)"},
        {0, 3, with([](auto& a) { a.times[2] = 0.5f; }), "times[2] does not increase"},
        {0, 3, with([](auto& a) { a.times[0] = NAN; }), "times[0] is negative or not finite"},
        {0, 3, with([](auto& a) { a.weights[4] = INFINITY; }), "weights[4] is not finite"},
        {0, 3, with([](auto& a) { a.times.clear(), a.weights.clear(); }), "no keyframes"},
    };
    for (const Case& k : cases) {
        CAPTURE(k.needle);
        tinygltf::Model m = triangle_model(k.targets);
        const tinygltf::Model before = m;
        const pb::Status s = pb::append_weights_animation(k.a, k.node, m);
        CHECK(!s);
        CHECK(s.message().find(k.needle) != std::string::npos);
        CHECK(m == before);
    }
    tinygltf::Model m = triangle_model(3);
    m.nodes.emplace_back();  // a node without a mesh
    pb::Status s = pb::append_weights_animation(anim, 1, m);
    CHECK(s.message().find("node 1 has no mesh") != std::string::npos);
    pb::GltfAnimationOptions o;
    o.buffer = 2;
    s = pb::append_weights_animation(anim, 0, m, o);
    CHECK(s.message().find("buffer 2 does not exist") != std::string::npos);
    // And a good one into an empty-buffer model creates the buffer.
    m.buffers.clear();
    m.bufferViews.clear();
    m.accessors.clear();
    m.meshes[0].primitives[0].targets.assign(3, {});
    REQUIRE(pb::append_weights_animation(anim, 0, m));
    CHECK(m.buffers.size() == 1);
    CHECK(m.buffers[0].data.size() == (3 + 9) * 4);
}
