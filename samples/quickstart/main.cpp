// Quick start: bake a small asset, load it in place, and breathe it for a few frames.
//
// Until a learned model exists (pneuma-bake learn), the asset comes from the synthetic
// generator; the runtime calls below are exactly what an engine does with any .pnb.
#include <cmath>
#include <cstdio>
#include <string>
#include <sys/stat.h>
#include <vector>

#include "pneuma/baker/baked_writer.hpp"
#include "pneuma/baker/io.hpp"
#include "pneuma/baker/synthetic_asset.hpp"
#include "pneuma/pneuma.hpp"

int main(int argc, char** argv) {
    const std::string dir = argc > 1 ? argv[1] : "pneuma_quickstart";
    ::mkdir(dir.c_str(), 0755);
    const std::string path = dir + "/quickstart.pnb";

    // 1. Bake (offline): a 10,000-vertex character, 20 bases, 35% of vertices move.
    std::vector<float> rest;
    const pneuma::baker::RawBaked raw = pneuma::baker::make_synthetic_baked({}, &rest);
    std::vector<uint8_t> bytes;
    pneuma::baker::BakeWriteStats stats;
    if (auto s = pneuma::baker::write_baked(raw, {}, bytes, &stats); !s) {
        std::fprintf(stderr, "bake failed: %s\n", s.message().c_str());
        return 1;
    }
    if (auto s = pneuma::baker::write_file_atomic(path, std::span<const uint8_t>(bytes)); !s) {
        std::fprintf(stderr, "%s\n", s.message().c_str());
        return 1;
    }
    std::printf("baked %s: %zu bytes, %u of %u vertices move, %zu bases, int16 error <= %.3f um\n", path.c_str(),
                bytes.size(), stats.affected_count, raw.vertex_count, raw.bases.size(), stats.max_quantization_error_m * 1e6);

    // 2. Load (engine start-up): read the file into 16-byte aligned memory, view it in place.
    pneuma::baker::AlignedBytes file;
    if (auto s = pneuma::baker::read_file(path, file); !s) {
        std::fprintf(stderr, "%s\n", s.message().c_str());
        return 1;
    }
    pneuma::Baked baked;
    if (pneuma::Result r = baked.load(file.data(), file.size()); r != PN_OK) {
        std::fprintf(stderr, "load failed: %s\n", pneuma::message(r));
        return 1;
    }
    std::printf("loaded: %u vertices, %u bases, %u pose joints, kernels: %s\n", baked.vertex_count(), baked.basis_count(),
                baked.joint_count(), pn_isa_name(pn_active_isa()));

    // 3. Evaluate (every frame): a 4 s sinusoidal breath of 0.5 L tidal volume, 70% chest.
    std::vector<float> weights(baked.basis_count());
    std::vector<pneuma::Float3> positions(baked.vertex_count());
    std::vector<float> joints(size_t(baked.joint_count()) * 4);
    const auto* rest3 = reinterpret_cast<const pneuma::Float3*>(rest.data());
    for (int frame = 0; frame <= 8; ++frame) {
        const float t = frame * 0.5f;
        const float v = 0.25f - 0.25f * std::cos(6.2831853f * t / 4.f);  // litres above rest
        baked.weights(0.7f, v, weights.data(), (uint32_t)weights.size());
        baked.evaluate(weights.data(), baked.basis_count(), positions.data(), (uint32_t)positions.size(), rest3);
        baked.pose(0.7f, v, 0.f, 1.f, joints.data(), baked.joint_count());
        double moved = 0;
        for (uint32_t i = 0; i < baked.vertex_count(); ++i) {
            const double dx = positions[i].x - rest3[i].x, dy = positions[i].y - rest3[i].y, dz = positions[i].z - rest3[i].z;
            moved = std::fmax(moved, std::sqrt(dx * dx + dy * dy + dz * dz));
        }
        const float spine_deg = 2.f * std::acos(std::fmin(1.f, joints[3])) * 57.29578f;
        std::printf("t=%.1fs  v=%.3f L  largest vertex motion %.2f mm  spine rotation %.2f deg\n", t, v, moved * 1e3, spine_deg);
    }
    return 0;
}
