// NEON kernels (AArch64 baseline): 4 lanes, fused multiply-add.
#include "kernels_impl.h"

#include <arm_neon.h>

namespace pneuma::detail {
namespace {
struct NeonOps {
    using V = float32x4_t;
    static constexpr uint32_t W = 4;
    static V zero() { return vdupq_n_f32(0.f); }
    static V set1(float x) { return vdupq_n_f32(x); }
    static V load_f32(const float* p) { return vld1q_f32(p); }
    static V load_i16(const int16_t* p) { return vcvtq_f32_s32(vmovl_s16(vld1_s16(p))); }
    static V madd(V a, V b, V c) { return vfmaq_f32(c, a, b); }
    static void store(float* p, V v) { vst1q_f32(p, v); }
    static void store3(float* o, const float* x, const float* y, const float* z, const float* r) {
        float32x4x3_t v = {{vld1q_f32(x), vld1q_f32(y), vld1q_f32(z)}};
        if (r) {
            const float32x4x3_t rv = vld3q_f32(r);
            v.val[0] = vaddq_f32(v.val[0], rv.val[0]);
            v.val[1] = vaddq_f32(v.val[1], rv.val[1]);
            v.val[2] = vaddq_f32(v.val[2], rv.val[2]);
        }
        vst3q_f32(o, v);
    }
};
}  // namespace
const Kernels kNeonKernels = KernelSet<NeonOps>::make(PN_ISA_NEON);
}  // namespace pneuma::detail
