// Builds baked assets (.pnb, format v1) from an editable raw form. The runtime's pn_baked is
// only ever made from bytes this writer produced (ozz: runtime Animation from RawAnimation).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "pneuma/baker/status.hpp"
#include "pneuma/format.h"

namespace pneuma::baker {

struct RawPoseJoint {
    std::string name;
    // Rotation vector (axis * angle, radians) = coef[g][0] + v * coef[g][1], g = 0 male, 1 female.
    std::array<std::array<std::array<float, 3>, 2>, 2> coef{};
};

struct RawBaked {
    uint32_t vertex_count = 0;
    // Dense delta bases U_m: basis_count x (vertex_count * 3) floats, xyz per vertex, metres.
    std::vector<std::vector<float>> bases;
    // Optional normal delta bases, same shape (empty when absent).
    std::vector<std::vector<float>> normal_bases;

    // Weight table w_m(s, v).
    uint32_t table_kind = PN_TABLE_CUBIC_S_LINEAR_V;
    uint32_t s_knots = 0, v_knots = 0;
    float s_min = 0.f, s_max = 1.f, v_min = -1.f, v_max = 3.f;
    // CUBIC_S_LINEAR_V: [s_knots][basis][2] (intercept, slope); BICUBIC: [s_knots][v_knots][basis].
    std::vector<float> table;

    std::vector<RawPoseJoint> joints;
    float rest_volume_l = 0.f;
    std::string metadata_json = "{}";  // a JSON object: character, units, provenance, settings
};

struct BakeWriteOptions {
    uint32_t storage = PN_STORAGE_INT16;
    // A vertex is kept when some basis moves it more than this (metres) at the largest |weight|
    // the table reaches over its control range.
    float sparsity_tolerance_m = 1e-5f;
    // Sort bases by importance (largest displacement over the control range) before writing.
    bool order_by_importance = true;
};

struct BakeWriteStats {
    uint32_t affected_count = 0;
    uint32_t run_count = 0;
    float max_quantization_error_m = 0.f;  // stored in the asset as max_error_m
    std::vector<uint32_t> basis_order;     // written basis i = raw basis basis_order[i]
    std::vector<float> drop_error_mm;      // per written basis
};

// The weights the runtime computes (pn_weights) from `raw`'s table at each (s, v) of `points`:
// out[i * M + m], M = raw.bases.size(). It evaluates a table-only asset built from the raw form,
// so offline error figures are those of exactly the weights an engine will compute. Errors name
// the field (the table is checked as write_baked checks it).
Status runtime_weights(const RawBaked& raw, const std::vector<std::array<float, 2>>& points, std::vector<float>& out);

// Validates `raw` and writes a complete .pnb image into `out`. Errors name the field.
Status write_baked(const RawBaked& raw, const BakeWriteOptions& options, std::vector<uint8_t>& out,
                   BakeWriteStats* stats = nullptr);

}  // namespace pneuma::baker
