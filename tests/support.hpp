// Shared helpers for the tests: building assets in memory and a double-precision reference.
#pragma once

#include <cmath>
#include <cstring>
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
