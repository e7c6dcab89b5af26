// Deterministic synthetic baked character (see synthetic_asset.hpp).
#include "pneuma/baker/synthetic_asset.hpp"

#include <algorithm>
#include <cmath>
#include <random>

namespace pneuma::baker {

RawBaked make_synthetic_baked(const SyntheticAssetOptions& o, std::vector<float>* rest_out) {
    constexpr uint32_t kRing = 100;
    const uint32_t rings = std::max(1u, (o.vertex_count + kRing / 2) / kRing);
    const uint32_t N = rings * kRing;
    std::mt19937 rng(o.seed);
    std::uniform_real_distribution<float> uni(0.f, 1.f);

    std::vector<float> rest(size_t(N) * 3);
    for (uint32_t r = 0; r < rings; ++r)
        for (uint32_t i = 0; i < kRing; ++i) {
            const float a = 6.2831853f * (float)i / kRing, y = 1.7f * (float)r / std::max(1u, rings - 1);
            float* p = &rest[(size_t(r) * kRing + i) * 3];
            p[0] = 0.16f * std::sin(a);
            p[1] = y;
            p[2] = 0.12f * std::cos(a);
        }
    // Moving region: a band of rings around the torso and, in each ring, an arc centred on the
    // front, so the affected set is many runs (one per ring) as on a real mesh.
    const float frac = std::clamp(o.affected_fraction, 0.f, 1.f);
    const uint32_t band = std::max(1u, std::min(rings, (uint32_t)std::lround(std::sqrt(frac) * rings * 1.0f)));
    const uint32_t arc = std::min(kRing, (uint32_t)std::lround(frac * N / band));
    const uint32_t r0 = (rings - band) / 2;
    auto window = [&](uint32_t r, uint32_t i) -> float {
        if (r < r0 || r >= r0 + band || arc == 0) return 0.f;
        // arc of `arc` vertices centred on i = 0 (front, +Z)
        const int d = (int)((i + arc / 2) % kRing);
        if (d >= (int)arc) return 0.f;
        const float u = ((float)d + 0.5f) / (float)arc, t = ((float)(r - r0) + 0.5f) / (float)band;
        return std::sin(3.14159265f * u) * std::sin(3.14159265f * t) + 1e-3f;
    };

    RawBaked raw;
    raw.vertex_count = N;
    raw.bases.assign(o.basis_count, std::vector<float>(size_t(N) * 3, 0.f));
    if (o.normals) raw.normal_bases.assign(o.basis_count, std::vector<float>(size_t(N) * 3, 0.f));
    for (uint32_t m = 0; m < o.basis_count; ++m) {
        const float cy = 0.3f + 1.1f * uni(rng), ca = 1.2f * (uni(rng) - 0.5f), sigma = 0.08f + 0.2f * uni(rng);
        const float amp = 0.012f / (1.f + 0.35f * m);  // decreasing importance, metres per unit weight
        const float up = uni(rng) * 0.8f;
        for (uint32_t r = 0; r < rings; ++r)
            for (uint32_t i = 0; i < kRing; ++i) {
                const float w = window(r, i);
                if (w == 0.f) continue;
                const size_t v = size_t(r) * kRing + i;
                const float* p = &rest[v * 3];
                const float a = 6.2831853f * (float)i / kRing;
                const float da = std::remainder(a - ca, 6.2831853f);
                const float g = std::exp(-((p[1] - cy) * (p[1] - cy) + 0.02f * da * da) / (sigma * sigma));
                const float nx = std::sin(a), nz = std::cos(a);
                float* d = &raw.bases[m][v * 3];
                d[0] = amp * w * g * nx;
                d[1] = amp * w * g * up;
                d[2] = amp * w * g * nz;
                if (o.normals) {
                    float* n = &raw.normal_bases[m][v * 3];
                    n[0] = 0.2f * w * g * nz;
                    n[1] = -0.1f * w * g;
                    n[2] = -0.2f * w * g * nx;
                }
            }
    }
    // Weight table: intercept 0 (no deformation at v = 0), slopes varying smoothly with s;
    // even bases lean to chest breathing (s -> 1), odd ones to belly breathing.
    raw.s_min = 0.f;
    raw.s_max = 1.f;
    raw.v_min = -1.f;
    raw.v_max = 3.f;
    raw.s_knots = std::max(2u, o.s_knots);
    const uint32_t M = o.basis_count;
    auto slope = [&](uint32_t m, float s) {
        const float lean = (m % 2 == 0) ? s : 1.f - s;
        return (0.3f + lean) * (1.f + 0.2f * std::sin(3.f * s + (float)m));
    };
    if (o.v_knots == 0) {
        raw.table_kind = PN_TABLE_CUBIC_S_LINEAR_V;
        raw.v_knots = 0;
        raw.table.resize(size_t(raw.s_knots) * M * 2);
        for (uint32_t k = 0; k < raw.s_knots; ++k)
            for (uint32_t m = 0; m < M; ++m) {
                const float s = (float)k / (raw.s_knots - 1);
                raw.table[(size_t(k) * M + m) * 2 + 0] = 0.f;
                raw.table[(size_t(k) * M + m) * 2 + 1] = slope(m, s);
            }
    } else {
        raw.table_kind = PN_TABLE_BICUBIC;
        raw.v_knots = std::max(2u, o.v_knots);
        raw.table.resize(size_t(raw.s_knots) * raw.v_knots * M);
        for (uint32_t k = 0; k < raw.s_knots; ++k)
            for (uint32_t j = 0; j < raw.v_knots; ++j)
                for (uint32_t m = 0; m < M; ++m) {
                    const float s = (float)k / (raw.s_knots - 1);
                    const float v = raw.v_min + (raw.v_max - raw.v_min) * (float)j / (raw.v_knots - 1);
                    raw.table[(size_t(k) * raw.v_knots + j) * M + m] = slope(m, s) * v * (1.f + 0.05f * v);
                }
    }
    static const char* const kJoints[] = {"spine", "spine1", "spine2", "neck", "clavicle_l", "clavicle_r", "head"};
    for (uint32_t j = 0; j < o.joint_count; ++j) {
        RawPoseJoint jt;
        jt.name = j < 7 ? kJoints[j] : "joint" + std::to_string(j);
        for (int g = 0; g < 2; ++g) {
            // thoracic extension with volume (about 2 degrees per litre), more rocking in women
            jt.coef[g][0] = {0.f, 0.f, 0.f};
            jt.coef[g][1] = {-0.035f * (g ? 1.3f : 1.f) / (1.f + j), 0.002f * j, 0.001f};
        }
        raw.joints.push_back(jt);
    }
    raw.rest_volume_l = 3.14159265f * 0.16f * 0.12f * 1.7f * 1000.f;
    raw.metadata_json = R"({"character":"synthetic-capsule","units":{"length":"m","volume":"L"},)"
                        R"("provenance":"pneuma synthetic asset (tests/benchmarks), seed )" +
                        std::to_string(o.seed) + R"("})";
    if (rest_out) *rest_out = std::move(rest);
    return raw;
}

}  // namespace pneuma::baker
