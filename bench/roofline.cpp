// Machine limits for the roofline: a STREAM-style triad (bytes/s) and a tight FMA loop
// (multiply-adds/s). Built with -mavx2 -mfma; called only when the CPU supports both.
#include <immintrin.h>

#include <cstddef>

namespace pneuma_bench {

// a[i] = b[i] + s * c[i]: 12 bytes of traffic per element (two reads, one write).
void triad(float* a, const float* b, const float* c, float s, size_t n) {
    const __m256 vs = _mm256_set1_ps(s);
    size_t i = 0;
    for (; i + 8 <= n; i += 8) _mm256_storeu_ps(a + i, _mm256_fmadd_ps(vs, _mm256_loadu_ps(c + i), _mm256_loadu_ps(b + i)));
    for (; i < n; ++i) a[i] = b[i] + s * c[i];
}

// 10 independent 8-lane FMA chains, `iterations` rounds: 80 multiply-adds per round.
float fma_peak(size_t iterations, float seed) {
    __m256 acc[10];
    for (int k = 0; k < 10; ++k) acc[k] = _mm256_set1_ps(seed + (float)k);
    const __m256 m = _mm256_set1_ps(0.999999f), a = _mm256_set1_ps(1e-7f);
    for (size_t i = 0; i < iterations; ++i)
        for (int k = 0; k < 10; ++k) acc[k] = _mm256_fmadd_ps(acc[k], m, a);
    __m256 s = acc[0];
    for (int k = 1; k < 10; ++k) s = _mm256_add_ps(s, acc[k]);
    float out[8];
    _mm256_storeu_ps(out, s);
    return out[0] + out[7];
}

}  // namespace pneuma_bench
