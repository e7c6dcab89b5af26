// SSE2 kernels (the x86-64 baseline): 4 lanes, multiply then add (no FMA in SSE2).
#include "interleave_sse.h"
#include "kernels_impl.h"

#include <emmintrin.h>

namespace pneuma::detail {
namespace {
struct Sse2Ops {
    using V = __m128;
    static constexpr uint32_t W = 4;
    static V zero() { return _mm_setzero_ps(); }
    static V set1(float x) { return _mm_set1_ps(x); }
    static V load_f32(const float* p) { return _mm_loadu_ps(p); }
    static V load_i16(const int16_t* p) {
        const __m128i h = _mm_loadl_epi64((const __m128i*)p);
        // SSE2 has no sign-extending widen: place each int16 in the high half, shift back.
        return _mm_cvtepi32_ps(_mm_srai_epi32(_mm_unpacklo_epi16(h, h), 16));
    }
    static V madd(V a, V b, V c) { return _mm_add_ps(_mm_mul_ps(a, b), c); }
    static void store(float* p, V v) { _mm_storeu_ps(p, v); }
    static void store3(float* o, const float* x, const float* y, const float* z, const float* r) {
        store3_sse(o, x, y, z, r);
    }
};
}  // namespace
const Kernels kSse2Kernels = KernelSet<Sse2Ops>::make(PN_ISA_SSE2);
}  // namespace pneuma::detail
