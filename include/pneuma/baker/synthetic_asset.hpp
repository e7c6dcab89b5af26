// A synthetic character with synthetic breathing bases, for tests, benchmarks and the
// quick-start sample before a learned model exists. Not a body: a capsule-like torso grid
// with smooth chest and belly bumps, deterministic for a given seed.
#pragma once

#include <cstdint>
#include <vector>

#include "pneuma/baker/baked_writer.hpp"

namespace pneuma::baker {

struct SyntheticAssetOptions {
    uint32_t vertex_count = 10000;  // rounded to whole rings of 100 vertices (at least one ring)
    uint32_t basis_count = 20;
    float affected_fraction = 0.35f;  // share of vertices that move
    uint32_t s_knots = 10;
    uint32_t v_knots = 0;  // > 0 makes a general bicubic table with this many v knots
    uint32_t joint_count = 4;
    bool normals = false;
    uint32_t seed = 1;
};

// Fills `raw` and, when given, the rest positions (vertex_count float3).
RawBaked make_synthetic_baked(const SyntheticAssetOptions& options, std::vector<float>* rest_positions = nullptr);

}  // namespace pneuma::baker
