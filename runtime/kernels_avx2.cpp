// AVX2 + FMA kernels: 8 lanes, fused multiply-add. This file alone is built with -mavx2 -mfma;
// it runs only after run-time detection (cpu.cpp) found both.
#include "interleave_sse.h"
#include "kernels_impl.h"

#include <immintrin.h>

namespace pneuma::detail {
namespace {
struct Avx2Ops {
    using V = __m256;
    static constexpr uint32_t W = 8;
    static V zero() { return _mm256_setzero_ps(); }
    static V set1(float x) { return _mm256_set1_ps(x); }
    static V load_f32(const float* p) { return _mm256_loadu_ps(p); }
    static V load_i16(const int16_t* p) {
        return _mm256_cvtepi32_ps(_mm256_cvtepi16_epi32(_mm_loadu_si128((const __m128i*)p)));
    }
    static V madd(V a, V b, V c) { return _mm256_fmadd_ps(a, b, c); }
    static void store(float* p, V v) { _mm256_storeu_ps(p, v); }
    static void store3(float* o, const float* x, const float* y, const float* z, const float* r) {
        store3_sse(o, x, y, z, r);
    }
};
}  // namespace
const Kernels kAvx2Kernels = KernelSet<Avx2Ops>::make(PN_ISA_AVX2);
}  // namespace pneuma::detail
