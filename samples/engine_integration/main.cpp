// Minimal engine integration: what an engine's breathing component does, in one file.
//
//   start-up   load a .pnb from memory (the engine's asset system owns the bytes)
//   per NPC    a pn_breath_npc (procedural, or playing a .pnc clip) and nothing else
//   per frame  update -> weights -> deltas into the vertex buffer -> pose deltas onto the skeleton
//
// Deltas are applied in bind space, before skinning: write rest + delta into the buffer the
// skinning pass reads, and multiply the breathing rotations into the joints' local rotations
// before the engine computes its skinning matrices.
//
// Usage: pneuma_sample_engine_integration [FILE.pnb [FILE.pnc]]
// With no file it bakes a small synthetic character in memory, as the quick start does.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "pneuma/baker/baked_writer.hpp"
#include "pneuma/baker/io.hpp"
#include "pneuma/baker/synthetic_asset.hpp"
#include "pneuma/clip.h"
#include "pneuma/pneuma.hpp"

// ---- The engine's side (stand-ins for your engine's types) ---------------------------------

// An interleaved vertex, as a typical engine mesh stores it: 32 bytes.
struct Vertex {
    float position[3];
    float normal[3];
    float uv[2];
};

struct Quat {
    float x, y, z, w;
};
static Quat mul(Quat a, Quat b) {
    return {a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y, a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
            a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w, a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z};
}

// A skeleton joint: the engine's name and the local rotation its animation system produced.
struct Joint {
    std::string name;
    Quat local_rotation{0, 0, 0, 1};
};

// ---- Start-up -----------------------------------------------------------------------------

static bool load_asset(int argc, char** argv, pneuma::baker::AlignedBytes& bytes, std::vector<Vertex>& bind_vertices) {
    if (argc > 1) {
        if (auto s = pneuma::baker::read_file(argv[1], bytes); !s) {
            std::fprintf(stderr, "%s\n", s.message().c_str());
            return false;
        }
        return true;  // bind_vertices are filled from the loaded asset's vertex count below
    }
    pneuma::baker::SyntheticAssetOptions opt;
    opt.normals = true;  // bake normal deltas too
    std::vector<float> rest;
    const pneuma::baker::RawBaked raw = pneuma::baker::make_synthetic_baked(opt, &rest);
    std::vector<uint8_t> out;
    if (auto s = pneuma::baker::write_baked(raw, {}, out, nullptr); !s) {
        std::fprintf(stderr, "bake failed: %s\n", s.message().c_str());
        return false;
    }
    bytes = pneuma::baker::AlignedBytes(out.data(), out.size());  // the runtime reads 16-byte aligned memory
    bind_vertices.resize(rest.size() / 3);
    for (size_t i = 0; i < bind_vertices.size(); ++i) {
        Vertex& v = bind_vertices[i];
        std::memcpy(v.position, &rest[3 * i], 12);
        const float len = std::sqrt(rest[3 * i] * rest[3 * i] + rest[3 * i + 2] * rest[3 * i + 2]);
        v.normal[0] = len > 0 ? rest[3 * i] / len : 1.f;  // stand-in normals: pointing away from the axis
        v.normal[1] = 0;
        v.normal[2] = len > 0 ? rest[3 * i + 2] / len : 0.f;
        v.uv[0] = v.uv[1] = 0;
    }
    return true;
}

int main(int argc, char** argv) {
    pneuma::baker::AlignedBytes asset_bytes, clip_bytes;
    std::vector<Vertex> bind;  // the mesh's bind-pose vertices (what the engine imported)
    if (!load_asset(argc, argv, asset_bytes, bind)) return 1;

    // The loaded asset is an immutable view of those bytes: share it between all NPCs and threads.
    pneuma::Baked baked;
    if (pneuma::Result r = baked.load(asset_bytes.data(), asset_bytes.size()); r != PN_OK) {
        std::fprintf(stderr, "%s: %s\n", argc > 1 ? argv[1] : "baked asset", pneuma::message(r));
        return 1;
    }
    if (bind.empty()) {  // a file from the command line: stand-in bind vertices at the origin
        bind.assign(baked.vertex_count(), Vertex{{0, 0, 0}, {0, 0, 1}, {0, 0}});
    }
    if (bind.size() != baked.vertex_count()) {
        std::fprintf(stderr, "mesh has %zu vertices, asset %u\n", bind.size(), baked.vertex_count());
        return 1;
    }
    const bool has_normals = baked.c()->normals != nullptr;

    pn_clip clip{};
    const bool use_clip = argc > 2;
    if (use_clip) {
        if (auto s = pneuma::baker::read_file(argv[2], clip_bytes); !s) {
            std::fprintf(stderr, "%s\n", s.message().c_str());
            return 1;
        }
        if (pn_result r = pn_clip_load(clip_bytes.data(), clip_bytes.size(), &clip); r != PN_OK) {
            std::fprintf(stderr, "%s: %s\n", argv[2], pn_result_message(r));
            return 1;
        }
    }

    // The engine's skeleton, with its own joint order and names; map asset joints to it once.
    std::vector<Joint> skeleton{{"root"}, {"pelvis"}};
    for (uint32_t j = 0; j < baked.joint_count(); ++j) skeleton.push_back({pn_baked_joint_name(baked.c(), j)});
    skeleton.push_back({"hand_l"});
    std::vector<int> asset_to_engine(baked.joint_count(), -1);
    for (uint32_t j = 0; j < baked.joint_count(); ++j)
        for (size_t e = 0; e < skeleton.size(); ++e)
            if (skeleton[e].name == pn_baked_joint_name(baked.c(), j)) asset_to_engine[j] = int(e);

    std::printf("asset: %u vertices (%u move), %u bases, %u pose joints, normals %s, kernels %s; source: %s\n",
                baked.vertex_count(), baked.affected_count(), baked.basis_count(), baked.joint_count(),
                has_normals ? "yes" : "no", pn_isa_name(pn_active_isa()), use_clip ? argv[2] : "procedural");

    // Per-NPC state and scratch, allocated once. The frame loop below never allocates.
    pn_breath_params params;
    pn_breath_params_preset(PN_BREATH_REST, &params);
    pn_breath_npc npc;
    pn_breath_npc_init(&npc, 42u);  // the seed gives this NPC its own rhythm
    if (use_clip) pn_breath_npc_play_clip(&npc, &clip, 0.f, 0.f, 1);
    std::vector<float> weights(baked.basis_count());
    std::vector<float> breath_quats(size_t(baked.joint_count()) * 4);
    std::vector<Vertex> vertex_buffer = bind;  // what the skinning pass reads (a mapped GPU buffer in an engine)

    const float dt = 1.f / 30.f;
    for (int frame = 0; frame < 150; ++frame) {
        // 1. Sample the breath: volume v (litres from rest), chest share s, pose intensity.
        pn_breath_output out;
        pn_breath_event events[4];
        if (pn_result r = pn_breath_npc_update(&npc, &params, dt, &out, events, 4); r != PN_OK) {
            std::fprintf(stderr, "update: %s\n", pn_result_message(r));
            return 1;
        }

        // 2. Weights w_m(s, v) for every basis.
        baked.weights(out.s, out.v, weights.data(), uint32_t(weights.size()));

        // 3. Positions: bind + delta, straight into the interleaved buffer (stride 32 bytes).
        pn_eval_job job{baked.c(), weights.data(), baked.basis_count(), PN_EVAL_DEFAULT,
                        bind[0].position, sizeof(Vertex), vertex_buffer[0].position, sizeof(Vertex),
                        uint32_t(vertex_buffer.size())};
        if (pn_result r = pn_evaluate(&job); r != PN_OK) {
            std::fprintf(stderr, "evaluate: %s\n", pn_result_message(r));
            return 1;
        }
        // 4. Normals: bind normal + normal delta (renormalise in the vertex shader, after skinning).
        if (has_normals) {
            job.flags = PN_EVAL_NORMALS;
            job.rest = bind[0].normal;
            job.out = vertex_buffer[0].normal;
            pn_evaluate(&job);
        }

        // 5. Pose: rotation deltas, multiplied into each joint's local rotation after animation.
        for (Joint& j : skeleton) j.local_rotation = {0, 0, 0, 1};  // stand-in for this frame's animation
        baked.pose(out.s, out.v, 0.5f, out.pose_intensity, breath_quats.data(), baked.joint_count());
        for (uint32_t j = 0; j < baked.joint_count(); ++j) {
            if (asset_to_engine[j] < 0) continue;
            const float* q = &breath_quats[4 * j];
            Joint& joint = skeleton[size_t(asset_to_engine[j])];
            joint.local_rotation = mul(joint.local_rotation, Quat{q[0], q[1], q[2], q[3]});
        }

        // Frame summary (an engine would now skin and draw).
        if (frame % 15 == 0) {
            double moved = 0, normal_turn = 0;
            for (size_t i = 0; i < bind.size(); ++i) {
                double d2 = 0, dot = 0, n2 = 0;
                for (int c = 0; c < 3; ++c) {
                    const double d = vertex_buffer[i].position[c] - bind[i].position[c];
                    d2 += d * d;
                    dot += vertex_buffer[i].normal[c] * bind[i].normal[c];
                    n2 += vertex_buffer[i].normal[c] * vertex_buffer[i].normal[c];
                }
                moved = std::fmax(moved, std::sqrt(d2));
                if (n2 > 0) normal_turn = std::fmax(normal_turn, std::acos(std::fmin(1.0, dot / std::sqrt(n2))));
            }
            double joint_deg = 0;
            for (const Joint& j : skeleton)
                joint_deg = std::fmax(joint_deg, 2.0 * std::acos(std::fmin(1.f, std::fabs(j.local_rotation.w))) * 57.29578);
            std::printf("frame %3d  t=%.2fs  v=%+.3f L  s=%.2f  max vertex delta %.2f mm  max normal turn %.2f deg  "
                        "max joint rotation %.2f deg%s\n",
                        frame, frame * dt, out.v, out.s, moved * 1e3, normal_turn * 57.29578, joint_deg,
                        (out.event_mask & (1u << PN_EVENT_INHALE)) ? "  [inhale]" : "");
        }
    }
    return 0;
}
