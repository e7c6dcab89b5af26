// The evaluation kernels, written once over a small per-ISA vector interface (Ops) and
// instantiated in kernels_scalar.cpp, kernels_sse2.cpp, kernels_avx2.cpp and kernels_neon.cpp,
// each compiled with its own target flags. Ops provides: V (vector type), W (lanes),
// zero(), set1(float), load_f32(const float*), load_i16(const int16_t*) (converted to float),
// madd(a, b, c) = a * b + c, store(float*, V). Loads and stores need no alignment.
#pragma once

#include "internal.h"

namespace pneuma::detail {

template <class Ops>
struct KernelSet {
    using V = typename Ops::V;
    static constexpr uint32_t W = Ops::W;
    static_assert(16 % (2 * W) == 0 || W == 1, "two vectors must divide the 16-slot padding");

    template <bool I16>
    static V load(const void* planes, size_t index) {
        if constexpr (I16)
            return Ops::load_i16((const int16_t*)planes + index);
        else
            return Ops::load_f32((const float*)planes + index);
    }

    // Two vectors per component per step: six independent accumulators hide the FMA latency.
    template <bool I16>
    static void accumulate(const void* planes, size_t padded, const float* w, uint32_t k, uint32_t slot, uint32_t count,
                           float* tile) {
        for (uint32_t i = 0; i < count; i += 2 * W) {
            V x0 = Ops::zero(), x1 = Ops::zero(), y0 = Ops::zero(), y1 = Ops::zero(), z0 = Ops::zero(),
              z1 = Ops::zero();
            size_t base = slot + i;
            for (uint32_t m = 0; m < k; ++m, base += 3 * padded) {
                const V wm = Ops::set1(w[m]);
                x0 = Ops::madd(wm, load<I16>(planes, base), x0);
                x1 = Ops::madd(wm, load<I16>(planes, base + W), x1);
                y0 = Ops::madd(wm, load<I16>(planes, base + padded), y0);
                y1 = Ops::madd(wm, load<I16>(planes, base + padded + W), y1);
                z0 = Ops::madd(wm, load<I16>(planes, base + 2 * padded), z0);
                z1 = Ops::madd(wm, load<I16>(planes, base + 2 * padded + W), z1);
            }
            Ops::store(tile + i, x0);
            Ops::store(tile + i + W, x1);
            Ops::store(tile + kTile + i, y0);
            Ops::store(tile + kTile + i + W, y1);
            Ops::store(tile + 2 * kTile + i, z0);
            Ops::store(tile + 2 * kTile + i + W, z1);
        }
    }

    // G characters at once: each basis value is loaded (and, for int16, converted) once per
    // group instead of once per character.
    template <bool I16, uint32_t G>
    static void batch_g(const void* planes, size_t padded, const float* w, uint32_t k, uint32_t slot, uint32_t count,
                        float* tile) {
        for (uint32_t i = 0; i < count; i += W) {
            V acc[G][3];
            for (uint32_t g = 0; g < G; ++g) acc[g][0] = acc[g][1] = acc[g][2] = Ops::zero();
            size_t base = slot + i;
            for (uint32_t m = 0; m < k; ++m, base += 3 * padded) {
                const V bx = load<I16>(planes, base), by = load<I16>(planes, base + padded),
                        bz = load<I16>(planes, base + 2 * padded);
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
    static void batch(const void* planes, size_t padded, const float* w, uint32_t k, uint32_t group, uint32_t slot,
                      uint32_t count, float* tile) {
        static_assert(kBatchGroup == 4, "update the dispatch below");
        switch (group) {
            case 1: batch_g<I16, 1>(planes, padded, w, k, slot, count, tile); break;
            case 2: batch_g<I16, 2>(planes, padded, w, k, slot, count, tile); break;
            case 3: batch_g<I16, 3>(planes, padded, w, k, slot, count, tile); break;
            default: batch_g<I16, 4>(planes, padded, w, k, slot, count, tile); break;
        }
    }

    static void axpy(const float* a, const float* b, float v, float* out, size_t n) {
        const V vv = Ops::set1(v);
        size_t i = 0;
        for (; i + 2 * W <= n; i += 2 * W) {
            Ops::store(out + i, Ops::madd(vv, Ops::load_f32(b + i), Ops::load_f32(a + i)));
            Ops::store(out + i + W, Ops::madd(vv, Ops::load_f32(b + i + W), Ops::load_f32(a + i + W)));
        }
        for (; i < n; ++i) out[i] = a[i] + v * b[i];
    }

    static constexpr Kernels make(pn_isa isa) {
        return Kernels{isa, &accumulate<false>, &accumulate<true>, &batch<false>, &batch<true>, &axpy};
    }
};

}  // namespace pneuma::detail
