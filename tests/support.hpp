// Shared helpers for the tests: building assets in memory and a double-precision reference.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "pneuma/baker/baked_writer.hpp"
#include "pneuma/baker/io.hpp"
#include "pneuma/baker/synthetic_asset.hpp"
#include "pneuma/pneuma.h"

namespace pneuma_test {

// An asset kept in 16-byte aligned memory with its loaded view.
struct Asset {
    pneuma::baker::RawBaked raw;
    std::vector<float> rest;
    pneuma::baker::AlignedBytes bytes;
    pn_baked baked{};
    pneuma::baker::BakeWriteStats stats;
};

// A raw asset with exactly `affected` random moving vertices out of `vertices`, random bases
// whose magnitudes differ from basis to basis (up to 10 mm, down to 0.1 mm: every chosen vertex
// nonzero), optional normal bases, a random linear-in-v table; rest positions 0.5 m, or random
// per vertex and coordinate in 0.5..1.3 m with random_rest.
inline bool make_random_asset(Asset& a, uint32_t vertices, uint32_t affected, uint32_t bases, uint32_t storage, uint32_t seed,
                         bool normals = true, bool random_rest = false) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(-0.01f, 0.01f);
    pneuma::baker::RawBaked& r = a.raw;
    r = {};
    r.vertex_count = vertices;
    std::vector<uint32_t> idx(vertices);
    for (uint32_t i = 0; i < vertices; ++i) idx[i] = i;
    std::shuffle(idx.begin(), idx.end(), rng);
    idx.resize(affected);
    r.bases.assign(bases, std::vector<float>(size_t(vertices) * 3, 0.f));
    if (normals) r.normal_bases.assign(bases, std::vector<float>(size_t(vertices) * 3, 0.f));
    constexpr float kMagnitude[] = {1.f, 0.3f, 0.05f, 0.6f, 0.01f, 0.15f};  // of each basis, repeating
    for (uint32_t m = 0; m < bases; ++m)
        for (uint32_t v : idx)
            for (int c = 0; c < 3; ++c) {
                const float f = kMagnitude[m % 6];
                float x = f * u(rng);
                if (std::fabs(x) < 1e-3f * f) x = 1e-3f * f;
                r.bases[m][size_t(v) * 3 + c] = x;
                if (normals) r.normal_bases[m][size_t(v) * 3 + c] = 10.f * u(rng);
            }
    r.s_knots = 6;
    r.table.resize(size_t(r.s_knots) * bases * 2);
    for (float& t : r.table) t = 50.f * u(rng);
    pneuma::baker::BakeWriteOptions wo;
    wo.storage = storage;
    wo.sparsity_tolerance_m = 0.f;
    std::vector<uint8_t> out;
    if (!pneuma::baker::write_baked(r, wo, out, &a.stats)) return false;
    a.bytes = pneuma::baker::AlignedBytes(out.data(), out.size());
    a.rest.assign(size_t(vertices) * 3, 0.5f);
    if (random_rest)
        for (float& x : a.rest) x = 0.9f + 40.f * u(rng);
    return pn_baked_load(a.bytes.data(), a.bytes.size(), &a.baked) == PN_OK;
}

inline bool build(Asset& a, const pneuma::baker::SyntheticAssetOptions& o, uint32_t storage = PN_STORAGE_INT16) {
    a.raw = pneuma::baker::make_synthetic_baked(o, &a.rest);
    pneuma::baker::BakeWriteOptions wo;
    wo.storage = storage;
    std::vector<uint8_t> out;
    if (!pneuma::baker::write_baked(a.raw, wo, out, &a.stats)) return false;
    a.bytes = pneuma::baker::AlignedBytes(out.data(), out.size());
    return pn_baked_load(a.bytes.data(), a.bytes.size(), &a.baked) == PN_OK;
}

// Exact dense delta, in double, from the raw bases with written-order weights w (first k).
inline std::vector<double> reference_delta(const Asset& a, const float* w, uint32_t k, bool normals = false) {
    const uint32_t N = a.raw.vertex_count;
    std::vector<double> d(size_t(N) * 3, 0.0);
    for (uint32_t i = 0; i < k; ++i) {
        const auto& basis = normals ? a.raw.normal_bases[a.stats.basis_order[i]] : a.raw.bases[a.stats.basis_order[i]];
        for (size_t x = 0; x < d.size(); ++x) d[x] += double(w[i]) * basis[x];
    }
    return d;
}

}  // namespace pneuma_test
