// Pneuma runtime: C++ conveniences over pneuma.h. Header-only, no allocation, no exceptions:
// every call returns the pn_result of the C function it wraps.
#pragma once

#include <cstddef>
#include <cstdint>

#include "pneuma/pneuma.h"

namespace pneuma {

using Result = pn_result;
inline const char* message(Result r) { return pn_result_message(r); }

struct Float3 {
    float x, y, z;
};
static_assert(sizeof(Float3) == 12, "Float3 is a packed float triple");

// A loaded .pnb: an immutable view of caller-owned, 16-byte aligned bytes.
class Baked {
public:
    // Loads in place; on failure the view stays empty and the code says why.
    Result load(const void* data, size_t size) { return pn_baked_load(data, size, &b_); }
    bool loaded() const { return b_.info != nullptr; }
    const pn_baked* c() const { return &b_; }

    uint32_t vertex_count() const { return pn_baked_vertex_count(&b_); }
    uint32_t affected_count() const { return pn_baked_affected_count(&b_); }
    uint32_t basis_count() const { return pn_baked_basis_count(&b_); }
    uint32_t joint_count() const { return pn_baked_joint_count(&b_); }

    // Weights w_m(s, v) into out[0..basis_count).
    Result weights(float s, float v, float* out, uint32_t count) const { return pn_weights(&b_, s, v, out, count); }

    // Dense deltas (or rest + delta when rest is given) for all vertex_count vertices.
    Result evaluate(const float* weights, uint32_t k, Float3* out, uint32_t out_count, const Float3* rest = nullptr) const {
        pn_eval_job job{&b_, weights, k, 0, reinterpret_cast<const float*>(rest), sizeof(Float3),
                        reinterpret_cast<float*>(out), sizeof(Float3), out_count};
        return pn_evaluate(&job);
    }
    // Affected-only deltas, in the order pn_baked_affected_indices lists.
    Result evaluate_sparse(const float* weights, uint32_t k, Float3* out, uint32_t out_count) const {
        return pn_evaluate_sparse(&b_, weights, k, 0, reinterpret_cast<float*>(out), sizeof(Float3), out_count);
    }
    // Per-joint rotation deltas as quaternions (x, y, z, w).
    Result pose(float s, float v, float gender, float intensity, float* out_quat, uint32_t count) const {
        return pn_pose(&b_, s, v, gender, intensity, out_quat, count);
    }
    // A and B (affected_count each) with delta(v) = A + v * B at this s.
    Result collapse(float s, Float3* a, Float3* b, uint32_t count) const {
        return pn_collapse(&b_, s, basis_count(), reinterpret_cast<float*>(a), reinterpret_cast<float*>(b), count);
    }

private:
    pn_baked b_{};
};

}  // namespace pneuma
