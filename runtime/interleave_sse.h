// 3 x 4 SoA -> AoS interleave with SSE shuffles, shared by the SSE2 and AVX2 kernel sets:
// x = [x0..x3], y, z -> [x0 y0 z0 x1] [y1 z1 x2 y2] [z2 x3 y3 z3].
#pragma once

#include <emmintrin.h>

namespace pneuma::detail {

inline void store3_sse(float* out, const float* px, const float* py, const float* pz, const float* rest) {
    const __m128 x = _mm_loadu_ps(px), y = _mm_loadu_ps(py), z = _mm_loadu_ps(pz);
    const __m128 a = _mm_unpacklo_ps(x, y);  // x0 y0 x1 y1
    const __m128 b = _mm_unpackhi_ps(x, y);  // x2 y2 x3 y3
    const __m128 c = _mm_shuffle_ps(z, a, _MM_SHUFFLE(2, 2, 0, 0));  // z0 z0 x1 x1
    const __m128 d = _mm_shuffle_ps(a, z, _MM_SHUFFLE(1, 1, 3, 3));  // y1 y1 z1 z1
    const __m128 e = _mm_shuffle_ps(z, b, _MM_SHUFFLE(3, 2, 3, 2));  // z2 z3 x3 y3
    __m128 o0 = _mm_shuffle_ps(a, c, _MM_SHUFFLE(2, 0, 1, 0));       // x0 y0 z0 x1
    __m128 o1 = _mm_shuffle_ps(d, b, _MM_SHUFFLE(1, 0, 2, 0));       // y1 z1 x2 y2
    __m128 o2 = _mm_shuffle_ps(e, e, _MM_SHUFFLE(1, 3, 2, 0));       // z2 x3 y3 z3
    if (rest) {
        o0 = _mm_add_ps(o0, _mm_loadu_ps(rest));
        o1 = _mm_add_ps(o1, _mm_loadu_ps(rest + 4));
        o2 = _mm_add_ps(o2, _mm_loadu_ps(rest + 8));
    }
    _mm_storeu_ps(out, o0);
    _mm_storeu_ps(out + 4, o1);
    _mm_storeu_ps(out + 8, o2);
}

}  // namespace pneuma::detail
