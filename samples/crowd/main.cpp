// A crowd: many NPCs share one asset; each has its own phase and seed, and a level of detail
// chosen by its distance to the camera. Level of detail is "first K bases": a bake's bases are
// the character's own principal deltas in energy order, so evaluating only the first K costs K/M
// and errs by at most pn_baked_lod_error_mm(K), the largest error over every vertex and the whole
// control range. Each level is an error budget; pn_baked_lod_for_error gives the fewest bases
// within it. NPCs of one level are evaluated together in one batched call.
//
// Usage: pneuma_sample_crowd [FILE.pnb] [NPC_COUNT]
// With no file it bakes a small synthetic character in memory, as the quick start does.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <algorithm>
#include <vector>

#include "pneuma/baker/baked_writer.hpp"
#include "pneuma/baker/io.hpp"
#include "pneuma/baker/synthetic_asset.hpp"
#include "pneuma/clip.h"
#include "pneuma/pneuma.hpp"

namespace {

// Levels of detail: up to this distance (m), the fewest bases whose error is at most
// `max_error_mm` (pn_baked_lod_for_error); a negative budget: no shape evaluation (pose only).
struct Lod {
    const char* name;
    float max_distance_m;
    float max_error_mm;
    uint32_t k = 0;  // bases evaluated, from the asset
};

struct Npc {
    float x, z;           // position in the level, metres
    pn_breath_npc breath;  // per-NPC breathing state (plain data)
    pn_breath_output out;
    int lod;
};

}  // namespace

int main(int argc, char** argv) {
    pneuma::baker::AlignedBytes bytes;
    if (argc > 1 && argv[1][0] != '\0') {
        if (auto s = pneuma::baker::read_file(argv[1], bytes); !s) {
            std::fprintf(stderr, "%s\n", s.message().c_str());
            return 1;
        }
    } else {
        std::vector<uint8_t> out;
        if (auto s = pneuma::baker::write_baked(pneuma::baker::make_synthetic_baked({}), {}, out, nullptr); !s) {
            std::fprintf(stderr, "bake failed: %s\n", s.message().c_str());
            return 1;
        }
        bytes = pneuma::baker::AlignedBytes(out.data(), out.size());
    }
    pneuma::Baked baked;  // immutable, shared by the whole crowd
    if (pneuma::Result r = baked.load(bytes.data(), bytes.size()); r != PN_OK) {
        std::fprintf(stderr, "%s: %s\n", argc > 1 ? argv[1] : "baked asset", pneuma::message(r));
        return 1;
    }
    const uint32_t npc_count = argc > 2 ? uint32_t(std::strtoul(argv[2], nullptr, 10)) : 400;
    const uint32_t m = baked.basis_count(), a = baked.affected_count(), j = baked.joint_count();

    Lod lods[] = {{"near", 8.f, 0.1f}, {"mid", 20.f, 1.f}, {"far", 40.f, 3.f}, {"frozen", 1e30f, -1.f}};
    const int lod_count = 4;
    for (Lod& l : lods) l.k = l.max_error_mm < 0 ? 0 : std::max(1u, pn_baked_lod_for_error(baked.c(), l.max_error_mm));
    std::printf("asset: %u vertices, %u move, %u bases; %u NPCs; kernels %s\n", baked.vertex_count(), a, m, npc_count,
                pn_isa_name(pn_active_isa()));
    for (const Lod& l : lods)
        if (l.k > 0)
            std::printf("  LOD %-6s <= %4.0f m: first %2u bases, error <= %.3f mm\n", l.name, l.max_distance_m, l.k,
                        pn_baked_lod_error_mm(baked.c(), l.k));
        else
            std::printf("  LOD %-6s beyond: no shape evaluation (pose only)\n", l.name);

    // The crowd: a square of NPCs 2 m apart; each has its own seed (rhythm) and phase.
    pn_breath_params params;
    pn_breath_params_preset(PN_BREATH_REST, &params);
    std::vector<Npc> npcs(npc_count);
    const int side = int(std::ceil(std::sqrt(double(npc_count))));
    for (uint32_t i = 0; i < npc_count; ++i) {
        npcs[i].x = 2.f * float(int(i) % side);
        npcs[i].z = 2.f * float(int(i) / side);
        pn_breath_npc_init(&npcs[i].breath, 7919u * i + 1u);
        // Own phase: advance each NPC's generator by a different time before the first frame.
        pn_breath_output skip;
        pn_breath_npc_update(&npcs[i].breath, &params, 0.37f * float(i % 17), &skip, nullptr, 0);
    }

    // Per-frame scratch, allocated once: weights and deltas for every NPC, grouped by level.
    std::vector<float> weights(size_t(npc_count) * m);
    std::vector<float> deltas(size_t(npc_count) * a * 3);  // where a skinning/upload pass would read them
    std::vector<float> quats(size_t(npc_count) * j * 4);
    std::vector<uint32_t> order(npc_count);

    const float dt = 1.f / 60.f;
    const int frames = 240;
    double total_ms = 0;
    for (int frame = 0; frame < frames; ++frame) {
        // The camera walks along the crowd and back, so NPCs change level of detail as it passes.
        const float cam_x = 20.f - 20.f * std::cos(6.2831853f * float(frame) / float(frames)), cam_z = -5.f;
        const auto t0 = std::chrono::steady_clock::now();
        uint32_t lod_n[4] = {0, 0, 0, 0};
        for (Npc& n : npcs) {
            pn_breath_npc_update(&n.breath, &params, dt, &n.out, nullptr, 0);
            const float d = std::hypot(n.x - cam_x, n.z - cam_z);
            n.lod = 0;
            while (n.lod < lod_count - 1 && d > lods[n.lod].max_distance_m) ++n.lod;
            ++lod_n[n.lod];
        }
        // Bucket NPCs by level (counting sort), then one batched evaluation per level.
        uint32_t start[5] = {0, 0, 0, 0, 0};
        for (int l = 0; l < lod_count; ++l) start[l + 1] = start[l] + lod_n[l];
        uint32_t fill[4] = {start[0], start[1], start[2], start[3]};
        for (uint32_t i = 0; i < npc_count; ++i) order[fill[npcs[i].lod]++] = i;
        for (uint32_t slot = 0; slot < npc_count; ++slot) {
            const Npc& n = npcs[order[slot]];
            if (lods[n.lod].k > 0) pn_weights(baked.c(), n.out.s, n.out.v, &weights[size_t(slot) * m], m);
            pn_pose(baked.c(), n.out.s, n.out.v, 0.5f, n.out.pose_intensity, quats.data() + size_t(slot) * j * 4, j);
        }
        for (int l = 0; l < lod_count; ++l) {
            if (lods[l].k == 0 || lod_n[l] == 0) continue;
            const size_t first = start[l];
            if (pn_result r = pn_evaluate_batch(baked.c(), &weights[first * m], m, lods[l].k, lod_n[l],
                                                &deltas[first * a * 3], 12, size_t(a) * 12);
                r != PN_OK) {
                std::fprintf(stderr, "batch: %s\n", pn_result_message(r));
                return 1;
            }
        }
        const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        total_ms += ms;
        if (frame % 40 == 0 || frame == frames - 1)
            std::printf("frame %3d  camera x=%5.1f m  near %4u  mid %4u  far %4u  frozen %4u  %.3f ms\n", frame, cam_x,
                        lod_n[0], lod_n[1], lod_n[2], lod_n[3], ms);
    }
    std::printf("%u NPCs, %d frames: %.3f ms per frame on average (one thread)\n", npc_count, frames, total_ms / frames);
    return 0;
}
