// A skinned humanoid glTF character for the tests: the synthetic body with a 20-joint skeleton
// (Mixamo names or any), one joint per vertex by body part, written with the baker's glTF writer.
#pragma once

#include <doctest/doctest.h>

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "pneuma/baker/bake.hpp"

namespace pneuma_test {

using namespace pneuma::baker;

// The synthetic body the skinned test characters are made of (30 segments around each tube).
inline BreathingModelView skinned_test_body() {
    SyntheticModelOptions so;
    so.segments = 30;
    return make_synthetic_model(so);
}

using M4 = std::array<double, 16>;  // column-major
inline M4 m4_mul(const M4& a, const M4& b) {
    M4 r{};
    for (int c = 0; c < 4; ++c)
        for (int rr = 0; rr < 4; ++rr)
            for (int k = 0; k < 4; ++k) r[c * 4 + rr] += a[k * 4 + rr] * b[c * 4 + k];
    return r;
}
inline M4 m4_trs(const std::array<double, 3>& t, const std::array<double, 4>& q) {
    const double x = q[0], y = q[1], z = q[2], w = q[3];
    return {1 - 2 * (y * y + z * z), 2 * (x * y + z * w), 2 * (x * z - y * w), 0, 2 * (x * y - z * w), 1 - 2 * (x * x + z * z),
            2 * (y * z + x * w), 0, 2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y), 0, t[0], t[1], t[2], 1};
}
// Inverse of a rigid transform.
inline M4 m4_rigid_inverse(const M4& m) {
    M4 r{};
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) r[j * 4 + i] = m[i * 4 + j];
    for (int i = 0; i < 3; ++i) r[12 + i] = -(r[i] * m[12] + r[4 + i] * m[13] + r[8 + i] * m[14]);
    r[15] = 1;
    return r;
}

// The synthetic body as a skinned glTF character with Mixamo joint names (`prefix` + name) or
// any names; Spine2 is turned 90 degrees about Y so its local frame differs from the world's.
inline std::vector<uint8_t> skinned_glb(const BreathingModelView& body, const std::string& prefix, std::vector<std::string>* names_out) {
    struct J {
        const char* name;
        int parent;
        std::array<double, 3> world;
    };
    const J js[] = {{"Hips", -1, {0, 1.0, 0}},          {"Spine", 0, {0, 1.1, 0}},           {"Spine1", 1, {0, 1.2, 0}},
                    {"Spine2", 2, {0, 1.32, 0}},        {"Neck", 3, {0, 1.5, 0}},            {"Head", 4, {0, 1.58, 0}},
                    {"LeftShoulder", 3, {0.08, 1.43, 0}}, {"LeftArm", 6, {0.21, 1.43, 0}},   {"LeftForeArm", 7, {0.5, 1.43, 0}},
                    {"LeftHand", 8, {0.79, 1.43, 0}},   {"RightShoulder", 3, {-0.08, 1.43, 0}}, {"RightArm", 10, {-0.21, 1.43, 0}},
                    {"RightForeArm", 11, {-0.5, 1.43, 0}}, {"RightHand", 12, {-0.79, 1.43, 0}}, {"LeftUpLeg", 0, {0.085, 0.95, 0}},
                    {"LeftLeg", 14, {0.085, 0.5, 0}},   {"LeftFoot", 15, {0.085, 0.08, 0}}, {"RightUpLeg", 0, {-0.085, 0.95, 0}},
                    {"RightLeg", 17, {-0.085, 0.5, 0}}, {"RightFoot", 18, {-0.085, 0.08, 0}}};
    const int J_count = (int)std::size(js);
    Character c = character_from_vertices("skinned", body.vertices, body.triangles);
    c.format = CharacterFormat::Glb;
    std::vector<M4> world(J_count);
    const double h = std::sqrt(0.5);
    for (int j = 0; j < J_count; ++j) {
        CharacterNode n;
        n.name = names_out ? "bone_" + std::to_string(j) : prefix + js[j].name;
        if (names_out) names_out->push_back(n.name);
        n.parent = js[j].parent;
        const std::array<double, 4> q = (j == 3) ? std::array<double, 4>{0, h, 0, h} : std::array<double, 4>{0, 0, 0, 1};
        // local translation in the parent's frame
        std::array<double, 3> t = js[j].world;
        if (n.parent >= 0) {
            const M4 inv = m4_rigid_inverse(world[n.parent]);
            const auto& p = js[j].world;
            for (int k = 0; k < 3; ++k) t[k] = inv[k] * p[0] + inv[4 + k] * p[1] + inv[8 + k] * p[2] + inv[12 + k];
            c.nodes[n.parent].children.push_back(j);
        }
        n.translation = t;
        n.rotation = q;
        world[j] = n.parent >= 0 ? m4_mul(world[n.parent], m4_trs(t, q)) : m4_trs(t, q);
        c.nodes.push_back(n);
    }
    CharacterNode mesh_node;
    mesh_node.name = "Body";
    c.nodes.push_back(mesh_node);
    c.scene_roots = {0, J_count};
    CharacterSkin sk;
    sk.name = "skin";
    for (int j = 0; j < J_count; ++j) {
        sk.joints.push_back(j);
        const M4 ib = m4_rigid_inverse(world[j]);
        std::array<float, 16> f;
        for (int k = 0; k < 16; ++k) f[k] = (float)ib[k];
        sk.inverse_bind.push_back(f);
    }
    c.skins.push_back(sk);
    CharacterPrimitive& p = c.primitives[0];
    p.node = J_count, p.mesh = 0, p.primitive = 0, p.skin = 0, p.has_skin = true;
    // One joint per vertex, by the part it belongs to.
    std::vector<int> vj(body.vertices.size() / 3, 0);
    for (size_t t = 0; t < body.triangles.size() / 3; ++t) {
        const std::string& pn = body.part_names[body.part[t]];
        for (int k = 0; k < 3; ++k) {
            const uint32_t v = body.triangles[t * 3 + k];
            const float y = body.vertices[v * 3 + 1];
            int j = 0;
            if (pn == "head") j = 5;
            else if (pn == "neck") j = 4;
            else if (pn == "chest") j = 3;
            else if (pn == "stomach") j = y > 1.15f ? 2 : 1;
            else if (pn == "pelvis") j = 0;
            else if (pn == "upper_arm_l") j = 7;
            else if (pn == "forearm_l") j = 8;
            else if (pn == "hand_l") j = 9;
            else if (pn == "upper_arm_r") j = 11;
            else if (pn == "forearm_r") j = 12;
            else if (pn == "hand_r") j = 13;
            else if (pn == "thigh_l") j = 14;
            else if (pn == "shin_l") j = 15;
            else if (pn == "foot_l") j = 16;
            else if (pn == "thigh_r") j = 17;
            else if (pn == "shin_r") j = 18;
            else if (pn == "foot_r") j = 19;
            vj[v] = j;
        }
    }
    for (size_t v = 0; v < vj.size(); ++v) c.joints[v * 4] = (uint16_t)vj[v], c.weights[v * 4] = 1.f;
    GltfScene scene;
    scene.character = &c;
    std::vector<uint8_t> out;
    REQUIRE(write_character_gltf(scene, {}, out));
    return out;
}

}  // namespace pneuma_test
