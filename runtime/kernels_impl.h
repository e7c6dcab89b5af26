// The evaluation kernels, written once over a small per-ISA vector interface (Ops) and
// instantiated in kernels_scalar.cpp, kernels_sse2.cpp, kernels_avx2.cpp, kernels_neon.cpp and
// kernels_wasm_simd128.cpp, each compiled with its own target flags. Ops provides: V (vector type), W (lanes),
// zero(), set1(float), load_f32(const float*), load_i16(const int16_t*) (converted to float),
// madd(a, b, c) = a * b + c, store(float*, V), and store3(out, x, y, z, rest): 4 slots of
// SoA x/y/z interleaved into 12 packed floats at out (plus 12 packed rest floats when rest
// is not null); W = 1 sets use a one-slot store3. Loads and stores need no alignment.
#pragma once

#include "internal.h"

namespace pneuma::detail {

template <class Ops>
struct KernelSet {
    using V = typename Ops::V;
    static constexpr uint32_t W = Ops::W;

    static constexpr uint32_t B = PN_BLOCK_SLOTS;
    static constexpr uint32_t S = 4 * W < B ? 4 * W : B;  // slots per step
    static_assert(B % S == 0 && S % W == 0, "steps tile a block");

    template <bool I16>
    static V load(const void* bases, size_t index) {
        if constexpr (I16)
            return Ops::load_i16((const int16_t*)bases + index);
        else
            return Ops::load_f32((const float*)bases + index);
    }

    // Index of (slot, m = 0, c = 0) in the blocked layout.
    static size_t origin(size_t block_stride, size_t slot) { return (slot / B) * block_stride + slot % B; }

    // S slots per step, U = S / W vectors per component: 3U independent accumulators hide the
    // FMA latency (12 for AVX2: enough for two FMA pipes of latency 4); one basis of one step
    // is 3 runs of U contiguous vectors, and consecutive bases follow each other in memory.
    template <bool I16>
    static void step(const void* bases, size_t block_stride, const float* w, uint32_t k, size_t slot, float* tile) {
        constexpr uint32_t U = S / W;
        V acc[3][U];
        for (uint32_t c = 0; c < 3; ++c)
            for (uint32_t u = 0; u < U; ++u) acc[c][u] = Ops::zero();
        size_t base = origin(block_stride, slot);
        for (uint32_t m = 0; m < k; ++m, base += 3 * B) {
            const V wm = Ops::set1(w[m]);
            for (uint32_t c = 0; c < 3; ++c)
                for (uint32_t u = 0; u < U; ++u) acc[c][u] = Ops::madd(wm, load<I16>(bases, base + c * B + u * W), acc[c][u]);
        }
        for (uint32_t c = 0; c < 3; ++c)
            for (uint32_t u = 0; u < U; ++u) Ops::store(tile + c * kTile + u * W, acc[c][u]);
    }

    template <bool I16>
    static void accumulate(const void* bases, size_t block_stride, const float* w, uint32_t k, uint32_t slot,
                           uint32_t count, float* tile) {
        for (uint32_t i = 0; i < count; i += S) step<I16>(bases, block_stride, w, k, slot + i, tile + i);
    }

    // G characters at once: each basis value is loaded (and, for int16, converted) once per
    // group instead of once per character.
    template <bool I16, uint32_t G>
    static void batch_g(const void* bases, size_t block_stride, const float* w, uint32_t k, uint32_t slot, uint32_t count,
                        float* tile) {
        for (uint32_t i = 0; i < count; i += W) {
            V acc[G][3];
            for (uint32_t g = 0; g < G; ++g) acc[g][0] = acc[g][1] = acc[g][2] = Ops::zero();
            size_t base = origin(block_stride, slot + i);
            for (uint32_t m = 0; m < k; ++m, base += 3 * B) {
                const V bx = load<I16>(bases, base), by = load<I16>(bases, base + B), bz = load<I16>(bases, base + 2 * B);
                for (uint32_t g = 0; g < G; ++g) {
                    const V wm = Ops::set1(w[g * k + m]);
                    acc[g][0] = Ops::madd(wm, bx, acc[g][0]);
                    acc[g][1] = Ops::madd(wm, by, acc[g][1]);
                    acc[g][2] = Ops::madd(wm, bz, acc[g][2]);
                }
            }
            for (uint32_t g = 0; g < G; ++g)
                for (uint32_t c = 0; c < 3; ++c) Ops::store(tile + (g * 3 + c) * kTile + i, acc[g][c]);
        }
    }

    template <bool I16>
    static void batch(const void* bases, size_t block_stride, const float* w, uint32_t k, uint32_t group, uint32_t slot,
                      uint32_t count, float* tile) {
        static_assert(kBatchGroup == 4, "update the dispatch below");
        switch (group) {
            case 1: batch_g<I16, 1>(bases, block_stride, w, k, slot, count, tile); break;
            case 2: batch_g<I16, 2>(bases, block_stride, w, k, slot, count, tile); break;
            case 3: batch_g<I16, 3>(bases, block_stride, w, k, slot, count, tile); break;
            default: batch_g<I16, 4>(bases, block_stride, w, k, slot, count, tile); break;
        }
    }

    static void axpy(const float* a, const float* b, float v, float* out, size_t n) {
        const V vv = Ops::set1(v);
        size_t i = 0;
        for (; i + 4 * W <= n; i += 4 * W) {
            const V r0 = Ops::madd(vv, Ops::load_f32(b + i), Ops::load_f32(a + i));
            const V r1 = Ops::madd(vv, Ops::load_f32(b + i + W), Ops::load_f32(a + i + W));
            const V r2 = Ops::madd(vv, Ops::load_f32(b + i + 2 * W), Ops::load_f32(a + i + 2 * W));
            const V r3 = Ops::madd(vv, Ops::load_f32(b + i + 3 * W), Ops::load_f32(a + i + 3 * W));
            Ops::store(out + i, r0);
            Ops::store(out + i + W, r1);
            Ops::store(out + i + 2 * W, r2);
            Ops::store(out + i + 3 * W, r3);
        }
        for (; i + W <= n; i += W) Ops::store(out + i, Ops::madd(vv, Ops::load_f32(b + i), Ops::load_f32(a + i)));
        for (; i < n; ++i) out[i] = a[i] + v * b[i];
    }

    static void store_tile(const float* tile, uint32_t n, const float* rest, size_t rest_stride, float* out,
                           size_t out_stride) {
        constexpr uint32_t S = W == 1 ? 1 : 4;  // slots per store3
        uint32_t i = 0;
        if (out_stride == 12 && (!rest || rest_stride == 12))
            for (; i + S <= n; i += S)
                Ops::store3(out + size_t(i) * 3, tile + i, tile + kTile + i, tile + 2 * kTile + i,
                            rest ? rest + size_t(i) * 3 : nullptr);
        for (; i < n; ++i) {
            float* o = (float*)((char*)out + out_stride * i);
            float x = tile[i], y = tile[kTile + i], z = tile[2 * kTile + i];
            if (rest) {
                const float* r = (const float*)((const char*)rest + rest_stride * i);
                x += r[0];
                y += r[1];
                z += r[2];
            }
            o[0] = x;
            o[1] = y;
            o[2] = z;
        }
    }

    static constexpr Kernels make(pn_isa isa) {
        return Kernels{isa, &accumulate<false>, &accumulate<true>, &batch<false>, &batch<true>, &axpy, &store_tile, nullptr, nullptr, nullptr};
    }
};

}  // namespace pneuma::detail
