// Compact storage of the breathing components (model_compact.hpp, docs/format.md "GBPK").
#include "pneuma/baker/model_compact.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "pneuma/baker/container_writer.hpp"
#include "pneuma/format.h"

namespace pneuma::baker {
namespace {

int64_t largest_integer(uint32_t bits) { return (int64_t(1) << (bits - 1)) - 1; }

// Bits a two's-complement integer needs (0 for 0, 1 for -1, 2 for 1 and -2, ...).
uint32_t needed_bits(int64_t q) {
    uint64_t u = q < 0 ? uint64_t(~q) : uint64_t(q);
    if (q == 0) return 0;
    uint32_t n = 1;
    while (u) ++n, u >>= 1;
    return n;
}

int64_t quantize(float entry, float step, int64_t qmax) {
    return std::clamp<int64_t>(std::llround(double(entry) / double(step)), -qmax, qmax);
}

// The stored value of integer q: the float product, as both the writer (in place) and the
// reader compute it, so that what compact_model leaves in memory is what read_model returns.
float dequantize(int64_t q, float step) { return float(q) * step; }

}  // namespace

Status compact_model(LearnedModel& m, uint32_t bits, CompactReport* report) {
    if (bits < 2 || bits > PN_MODEL_PACKED_MAX_BITS) return Status::error("compact: bits must be 2..16");
    const size_t M = m.basis_count, F = m.mesh.triangle_count(), n = F * 9;
    if (M == 0 || m.bases.size() != M * n) return Status::error("compact: the model has no components of M x F x 9 entries");
    for (float x : m.bases)
        if (!std::isfinite(x)) return Status::error("compact: a component entry is NaN or infinite");
    CompactReport r;
    r.bits = bits;
    r.float_bytes = uint64_t(M) * n * 4;
    const bool already = m.storage_bits == bits && m.basis_steps.size() == M;
    const int64_t qmax = largest_integer(bits);
    std::vector<float> original = m.bases;
    if (!already) m.basis_steps.assign(M, 1.f);
    for (size_t k = 0; k < M; ++k) {
        float* g = &m.bases[k * n];
        float big = 0;
        for (size_t i = 0; i < n; ++i) big = std::max(big, std::fabs(g[i]));
        if (!already && big > 0) m.basis_steps[k] = float(double(big) / double(qmax));
        const float step = m.basis_steps[k];
        double err = 0, err2 = 0;
        for (size_t i = 0; i < n; ++i) {
            g[i] = dequantize(quantize(g[i], step, qmax), step);
            const double d = double(g[i]) - double(original[k * n + i]);
            err = std::max(err, std::fabs(d));
            err2 += d * d;
        }
        r.steps.push_back(step);
        r.max_error.push_back(err);
        r.max_entry.push_back(big);
        r.max_abs_error = std::max(r.max_abs_error, err);
        if (big > 0) r.max_relative_error = std::max(r.max_relative_error, err / big);
        r.max_norm_error = std::max(r.max_norm_error, std::sqrt(err2));
    }
    m.storage_bits = bits;
    r.packed_bytes = pack_components(m).size();
    if (report) *report = std::move(r);
    return {};
}

std::vector<uint8_t> pack_components(const LearnedModel& m) {
    const size_t M = m.basis_count, F = m.mesh.triangle_count();
    const int64_t qmax = largest_integer(m.storage_bits);
    std::vector<uint8_t> out;
    pn_model_packed_header h{};
    h.bits = m.storage_bits;
    append_pod(out, h);
    append_pod(out, m.basis_steps.data(), M);
    const size_t widths_at = out.size();
    out.resize(widths_at + M * F);
    std::vector<int32_t> q(M * F * 9);  // |q| < 2^15
    for (size_t b = 0; b < M * F; ++b) {
        uint32_t w = 0;
        for (int j = 0; j < 9; ++j) {
            q[b * 9 + j] = (int32_t)quantize(m.bases[b * 9 + j], m.basis_steps[b / F], qmax);
            w = std::max(w, needed_bits(q[b * 9 + j]));
        }
        out[widths_at + b] = (uint8_t)w;
    }
    uint64_t acc = 0;  // bits not yet written, least significant first
    uint32_t have = 0;
    for (size_t b = 0; b < M * F; ++b) {
        const uint32_t w = out[widths_at + b];
        if (!w) continue;
        for (int j = 0; j < 9; ++j) {
            acc |= (uint64_t(int64_t(q[b * 9 + j])) & ((uint64_t(1) << w) - 1)) << have;
            have += w;
            while (have >= 8) {
                out.push_back(uint8_t(acc));
                acc >>= 8;
                have -= 8;
            }
        }
    }
    if (have) out.push_back(uint8_t(acc));
    return out;
}

Status unpack_components(std::span<const uint8_t> sec, uint64_t M, uint64_t F, const std::string& name, LearnedModel& m) {
    const std::string where = name + ": GBPK";
    const uint64_t fixed = sizeof(pn_model_packed_header) + 4 * M + M * F;
    if (sec.size() < fixed)
        return Status::error(where + " has " + std::to_string(sec.size()) + " bytes, at least " + std::to_string(fixed) + " expected from the counts in MINF");
    pn_model_packed_header h;
    std::memcpy(&h, sec.data(), sizeof(h));
    if (h.bits < 2 || h.bits > PN_MODEL_PACKED_MAX_BITS) return Status::error(where + ": bits must be 2..16");
    if (h.reserved[0] || h.reserved[1] || h.reserved[2]) return Status::error(where + ": reserved header fields must be 0");
    m.storage_bits = h.bits;
    m.basis_steps.resize(M);
    std::memcpy(m.basis_steps.data(), sec.data() + sizeof(h), 4 * M);
    for (float s : m.basis_steps)  // the largest stored value must be finite too
        if (!std::isfinite(s) || !(s > 0) || !std::isfinite(s * float(uint32_t(1) << (h.bits - 1))))
            return Status::error(where + ": a component step is not a positive finite number (or step x 2^(bits-1) overflows)");
    const uint8_t* widths = sec.data() + sizeof(h) + 4 * M;
    uint64_t total_bits = 0;
    for (uint64_t b = 0; b < M * F; ++b) {
        if (widths[b] > h.bits) return Status::error(where + ": triangle width " + std::to_string(widths[b]) + " exceeds bits " + std::to_string(h.bits));
        total_bits += 9 * uint64_t(widths[b]);
    }
    const uint64_t expected = fixed + (total_bits + 7) / 8;
    if (sec.size() != expected)
        return Status::error(where + " has " + std::to_string(sec.size()) + " bytes, " + std::to_string(expected) + " expected from its widths");
    const uint8_t* stream = sec.data() + fixed;
    m.bases.assign(M * F * 9, 0.f);
    uint64_t acc = 0, pos = 0;  // pos: next stream byte
    uint32_t have = 0;
    for (uint64_t b = 0; b < M * F; ++b) {
        const uint32_t w = widths[b];
        if (!w) continue;
        const float step = m.basis_steps[b / F];
        for (int j = 0; j < 9; ++j) {
            while (have < w) acc |= uint64_t(stream[pos++]) << have, have += 8;
            int64_t q = int64_t(acc & ((uint64_t(1) << w) - 1));
            if (q >> (w - 1)) q -= int64_t(1) << w;  // sign bit set
            acc >>= w;
            have -= w;
            m.bases[b * 9 + j] = dequantize(q, step);
        }
    }
    if (acc) return Status::error(where + ": the padding bits after the last entry must be 0");
    return {};
}

}  // namespace pneuma::baker
