// AVX-512 (F + BW + VL) kernels: 16 lanes, fused multiply-add. This file alone is built with
// -mavx512f -mavx512bw -mavx512vl -mfma; it runs only after run-time detection (cpu.cpp) found
// all three. A 32-slot block is 2 zmm per plane and basis (float32), or 32 int16 widened to
// 2 zmm (vpmovsxwd) and converted (vcvtdq2ps) before the FMA. Beyond the shared kernel set it
// has a fused sparse path (accumulate a block, interleave it to packed float3 in registers,
// store) and an int16 -> float block converter the batch path uses to convert each block once
// for all NPCs. Same products and summation order as the tile kernels.
// GCC 12's avx512fintrin.h trips -Wmaybe-uninitialized on its own _mm512_undefined helpers.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include "interleave_sse.h"
#include "kernels_impl.h"

#include <immintrin.h>

namespace pneuma::detail {
namespace {
struct Avx512Ops {
    using V = __m512;
    static constexpr uint32_t W = 16;
    static V zero() { return _mm512_setzero_ps(); }
    static V set1(float x) { return _mm512_set1_ps(x); }
    static V load_f32(const float* p) { return _mm512_loadu_ps(p); }
    static V load_i16(const int16_t* p) {
        return _mm512_cvtepi32_ps(_mm512_cvtepi16_epi32(_mm256_loadu_si256((const __m256i*)p)));
    }
    static V madd(V a, V b, V c) { return _mm512_fmadd_ps(a, b, c); }
    static void store(float* p, V v) { _mm512_storeu_ps(p, v); }
    static void store3(float* o, const float* x, const float* y, const float* z, const float* r) {
        store3_sse(o, x, y, z, r);
    }
};

using Generic = KernelSet<Avx512Ops>;
constexpr uint32_t B = PN_BLOCK_SLOTS;

// int16 only: prefetch into L1 this many bytes ahead of the loads (the bases stream from L2).
// Measured on Sapphire Rapids: 512 B ahead takes ~5% off the int16 kernel; for float32 the
// same prefetches cost more load slots than they save, so it has none.
constexpr size_t kPrefetch = 512;

// Accumulators of one block: x, y, z of slots 0-15 and 16-31.
struct Acc {
    __m512 x0, x1, y0, y1, z0, z1;
};

// One 32-slot block, all k bases: 6 accumulators (3 planes x 2 zmm); the bases of one block
// are contiguous (96 values per basis). Per 16 int16 values: vpmovsxwd (port 5), vcvtdq2ps
// (port 0), FMA (port 0 or 5), so the int16 loop issues 9 cycles per basis and block at best.
template <bool I16>
inline Acc block(const void* bases, const float* w, uint32_t k) {
    __m512 ax0 = _mm512_setzero_ps(), ax1 = ax0, ay0 = ax0, ay1 = ax0, az0 = ax0, az1 = ax0;
    if constexpr (I16) {
        const int16_t* p = (const int16_t*)bases;
        for (uint32_t m = 0; m < k; ++m, p += 3 * B) {
            _mm_prefetch((const char*)p + kPrefetch, _MM_HINT_T0);  // 192 bytes per basis: 3 lines
            _mm_prefetch((const char*)p + kPrefetch + 64, _MM_HINT_T0);
            _mm_prefetch((const char*)p + kPrefetch + 128, _MM_HINT_T0);
            const __m512 wm = _mm512_set1_ps(w[m]);
            auto ld = [&](uint32_t o) {
                return _mm512_cvtepi32_ps(_mm512_cvtepi16_epi32(_mm256_loadu_si256((const __m256i*)(p + o))));
            };
            ax0 = _mm512_fmadd_ps(wm, ld(0), ax0);
            ax1 = _mm512_fmadd_ps(wm, ld(16), ax1);
            ay0 = _mm512_fmadd_ps(wm, ld(32), ay0);
            ay1 = _mm512_fmadd_ps(wm, ld(48), ay1);
            az0 = _mm512_fmadd_ps(wm, ld(64), az0);
            az1 = _mm512_fmadd_ps(wm, ld(80), az1);
        }
    } else {
        const float* p = (const float*)bases;
        for (uint32_t m = 0; m < k; ++m, p += 3 * B) {
            const __m512 wm = _mm512_set1_ps(w[m]);
            ax0 = _mm512_fmadd_ps(wm, _mm512_loadu_ps(p), ax0);
            ax1 = _mm512_fmadd_ps(wm, _mm512_loadu_ps(p + 16), ax1);
            ay0 = _mm512_fmadd_ps(wm, _mm512_loadu_ps(p + 32), ay0);
            ay1 = _mm512_fmadd_ps(wm, _mm512_loadu_ps(p + 48), ay1);
            az0 = _mm512_fmadd_ps(wm, _mm512_loadu_ps(p + 64), az0);
            az1 = _mm512_fmadd_ps(wm, _mm512_loadu_ps(p + 80), az1);
        }
    }
    return Acc{ax0, ax1, ay0, ay1, az0, az1};
}

template <bool I16>
void accumulate(const void* bases, size_t block_stride, const float* w, uint32_t k, uint32_t slot, uint32_t count,
                float* tile) {
    const size_t elem = I16 ? 2 : 4;
    for (uint32_t i = 0; i < count; i += B) {
        const Acc a = block<I16>((const char*)bases + ((slot + i) / B) * block_stride * elem, w, k);
        float* t = tile + i;
        _mm512_storeu_ps(t, a.x0);
        _mm512_storeu_ps(t + 16, a.x1);
        _mm512_storeu_ps(t + kTile, a.y0);
        _mm512_storeu_ps(t + kTile + 16, a.y1);
        _mm512_storeu_ps(t + 2 * kTile, a.z0);
        _mm512_storeu_ps(t + 2 * kTile + 16, a.z1);
    }
}

// 16 slots of SoA x/y/z -> 48 packed floats: each output zmm takes its x and y lanes with one
// two-source permute and merges its z lanes with one masked permute (6 shuffles per 16 slots,
// against 28 for four 4-slot SSE interleaves).
struct InterleaveTables {
    int xy[3][16], z[3][16];
    unsigned zmask[3];
};
constexpr InterleaveTables make_tables() {
    InterleaveTables t{};
    for (int q = 0; q < 3; ++q)
        for (int l = 0; l < 16; ++l) {
            const int j = 16 * q + l, s = j / 3, c = j % 3;  // output float j is component c of slot s
            t.xy[q][l] = c == 0 ? s : c == 1 ? 16 + s : 0;
            t.z[q][l] = s;
            if (c == 2) t.zmask[q] |= 1u << l;
        }
    return t;
}
alignas(64) constexpr InterleaveTables kTables = make_tables();

void store_tile(const float* tile, uint32_t n, const float* rest, size_t rest_stride, float* out, size_t out_stride) {
    uint32_t i = 0;
    if (out_stride == 12 && (!rest || rest_stride == 12) && n >= 16) {
        __m512i xy[3], zi[3];
        for (int q = 0; q < 3; ++q) {
            xy[q] = _mm512_loadu_si512(kTables.xy[q]);
            zi[q] = _mm512_loadu_si512(kTables.z[q]);
        }
        for (; i + 16 <= n; i += 16) {
            const __m512 x = _mm512_loadu_ps(tile + i), y = _mm512_loadu_ps(tile + kTile + i),
                         z = _mm512_loadu_ps(tile + 2 * kTile + i);
            float* o = out + size_t(i) * 3;
            for (int q = 0; q < 3; ++q) {
                __m512 v = _mm512_permutex2var_ps(x, xy[q], y);
                v = _mm512_mask_permutexvar_ps(v, (__mmask16)kTables.zmask[q], zi[q], z);
                if (rest) v = _mm512_add_ps(v, _mm512_loadu_ps(rest + size_t(i) * 3 + 16 * q));
                _mm512_storeu_ps(o + 16 * q, v);
            }
        }
    }
    if (i < n)
        Generic::store_tile(tile + i, n - i, rest ? (const float*)((const char*)rest + rest_stride * i) : nullptr,
                            rest_stride, (float*)((char*)out + out_stride * i), out_stride);
}

// Interleaves 16 slots of x, y, z into 48 packed floats at o; only the first `floats` of them
// are written (masked stores for the last block).
inline void put16(float* o, __m512 x, __m512 y, __m512 z, const __m512i* xy, const __m512i* zi, uint32_t floats) {
    for (int q = 0; q < 3; ++q) {
        __m512 v = _mm512_permutex2var_ps(x, xy[q], y);
        v = _mm512_mask_permutexvar_ps(v, (__mmask16)kTables.zmask[q], zi[q], z);
        if (floats >= 16u * (q + 1))
            _mm512_storeu_ps(o + 16 * q, v);
        else if (floats > 16u * q)
            _mm512_mask_storeu_ps(o + 16 * q, (__mmask16)((1u << (floats - 16 * q)) - 1), v);
    }
}

template <bool I16>
void sparse_packed(const void* bases, size_t block_stride, const float* w, uint32_t k, uint32_t count, float* out) {
    const size_t elem = I16 ? 2 : 4;
    __m512i xy[3], zi[3];
    for (int q = 0; q < 3; ++q) {
        xy[q] = _mm512_loadu_si512(kTables.xy[q]);
        zi[q] = _mm512_loadu_si512(kTables.z[q]);
    }
    for (uint32_t slot = 0; slot < count; slot += B) {
        const Acc a = block<I16>((const char*)bases + (slot / B) * block_stride * elem, w, k);
        const uint32_t left = count - slot;  // > 0
        float* o = out + size_t(slot) * 3;
        put16(o, a.x0, a.y0, a.z0, xy, zi, left >= 16 ? 48 : left * 3);
        if (left > 16) put16(o + 48, a.x1, a.y1, a.z1, xy, zi, left >= 32 ? 48 : (left - 16) * 3);
    }
}

void convert_i16(const int16_t* in, float* out, size_t n) {
    for (size_t i = 0; i < n; i += 32) {
        _mm512_storeu_ps(out + i, _mm512_cvtepi32_ps(_mm512_cvtepi16_epi32(_mm256_loadu_si256((const __m256i*)(in + i)))));
        _mm512_storeu_ps(out + i + 16,
                         _mm512_cvtepi32_ps(_mm512_cvtepi16_epi32(_mm256_loadu_si256((const __m256i*)(in + i + 16)))));
    }
}

}  // namespace

const Kernels kAvx512Kernels = {PN_ISA_AVX512,          &accumulate<false>, &accumulate<true>,
                                &Generic::batch<false>, &Generic::batch<true>, &Generic::axpy,
                                &store_tile,            &sparse_packed<false>, &sparse_packed<true>,
                                &convert_i16};
}  // namespace pneuma::detail
