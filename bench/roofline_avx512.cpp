// Machine limits at the widest x86 ISA: the same triad and FMA loop as roofline.cpp with
// 512-bit vectors. Built with -mavx512f; called only when the CPU supports it. Where the
// AVX-512 kernels run, these are the honest limits to compare them with.
#include <immintrin.h>

#include <cstddef>

namespace pneuma_bench {

// a[i] = b[i] + s * c[i]: 12 bytes of traffic per element (two reads, one write).
void triad_avx512(float* a, const float* b, const float* c, float s, size_t n) {
    const __m512 vs = _mm512_set1_ps(s);
    size_t i = 0;
    for (; i + 16 <= n; i += 16)
        _mm512_storeu_ps(a + i, _mm512_fmadd_ps(vs, _mm512_loadu_ps(c + i), _mm512_loadu_ps(b + i)));
    for (; i < n; ++i) a[i] = b[i] + s * c[i];
}

// 10 independent 16-lane FMA chains, `iterations` rounds: 160 multiply-adds per round.
float fma_peak_avx512(size_t iterations, float seed) {
    __m512 acc[10];
    for (int k = 0; k < 10; ++k) acc[k] = _mm512_set1_ps(seed + (float)k);
    const __m512 m = _mm512_set1_ps(0.999999f), a = _mm512_set1_ps(1e-7f);
    for (size_t i = 0; i < iterations; ++i)
        for (int k = 0; k < 10; ++k) acc[k] = _mm512_fmadd_ps(acc[k], m, a);
    __m512 s = acc[0];
    for (int k = 1; k < 10; ++k) s = _mm512_add_ps(s, acc[k]);
    return _mm512_reduce_add_ps(s);
}

}  // namespace pneuma_bench
