// Compact storage of a learned model's breathing components G_m (.pnml version 2, section GBPK,
// docs/format.md): each component's entries are rounded to multiples of the component's own
// step, and each triangle's nine integers take only as many bits as its largest one needs. G_m
// is spread over the whole body, but its entries away from the torso are small, so most
// triangles need far fewer than `bits` bits: a 20-component model on the 21,782-triangle default
// template keeps its components in about 5 MB instead of 15.7 MB (docs/default-model.md).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "pneuma/baker/model_file.hpp"
#include "pneuma/baker/status.hpp"

namespace pneuma::baker {

constexpr uint32_t kCompactBitsDefault = 14;

// What rounding did to the components (stored minus float32 value).
struct CompactReport {
    uint32_t bits = 0;
    std::vector<float> steps;          // per component: the quantization step
    std::vector<double> max_error;     // per component: largest |error| of an entry
    std::vector<double> max_entry;     // per component: largest |entry| (the float32 model's)
    double max_abs_error = 0;          // over all components
    double max_relative_error = 0;     // max over m of max_error / max_entry (= 1 / (2 (2^(bits-1) - 1)) or less)
    double max_norm_error = 0;         // max over m of ||stored G_m - G_m|| (each G_m has unit norm)
    uint64_t float_bytes = 0;          // GBAS (version 1) size
    uint64_t packed_bytes = 0;         // GBPK (version 2) size
};

// Rounds every entry of every G_m, in place, to a multiple of step_m = max|G_m| / (2^(bits-1) - 1)
// and marks the model for version-2 storage (storage_bits, basis_steps), so the model in memory is
// exactly what write_model stores and read_model gives back. bits: 2..16. A model already stored
// with `bits` is left as it is (its entries are already multiples of its steps). Deterministic.
Status compact_model(LearnedModel& model, uint32_t bits, CompactReport* report = nullptr);

// The GBPK section of a compact model (storage_bits != 0, basis_steps set): entries are rounded to
// the nearest multiple of their component's step.
std::vector<uint8_t> pack_components(const LearnedModel& model);

// Decodes a GBPK section for M components over F triangles into model.bases, storage_bits and
// basis_steps, checking the header, every step, every width and the section's exact size; errors
// start with `name`.
Status unpack_components(std::span<const uint8_t> section, uint64_t M, uint64_t F, const std::string& name, LearnedModel& model);

}  // namespace pneuma::baker
