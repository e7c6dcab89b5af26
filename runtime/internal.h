// Private runtime declarations shared by the runtime's .cpp files.
#pragma once

#include "pneuma/pneuma.h"

#include <stddef.h>
#include <stdint.h>

namespace pneuma::detail {

// Slots per evaluation tile: the kernels fill SoA tiles of this many slots on the stack
// (3 x 64 floats = 768 bytes per character, 4 characters at once in the batch kernels).
constexpr uint32_t kTile = 64;
static_assert(kTile % PN_BLOCK_SLOTS == 0, "tiles hold whole blocks");
// Characters per batch group: the batch kernels convert each basis value once per group.
constexpr uint32_t kBatchGroup = 4;

// Accumulates, for slots [slot, slot + count) (slot and count multiples of PN_BLOCK_SLOTS,
// count at most kTile), tile[c][i] = sum over m < k of w[m] * value(slot + i, m, c), where
// value(s, m, c) = bases[(s / 32) * block_stride + (m * 3 + c) * 32 + s % 32] (the blocked
// layout of format.h; `bases` may start at a later basis and block_stride = basis_count * 96).
// For int16 storage `w` already includes each basis' scale.
using AccumulateFn = void (*)(const void* bases, size_t block_stride, const float* w, uint32_t k, uint32_t slot,
                              uint32_t count, float* tile /* [3][kTile] */);

// As AccumulateFn for `group` (1..kBatchGroup) characters at once: w is group x k weights
// (row stride k), tile is [group][3][kTile].
using AccumulateBatchFn = void (*)(const void* bases, size_t block_stride, const float* w, uint32_t k, uint32_t group,
                                   uint32_t slot, uint32_t count, float* tile);

// out[i] = a[i] + v * b[i].
using AxpyFn = void (*)(const float* a, const float* b, float v, float* out, size_t n);

// Writes n slots of a SoA tile (x at tile[i], y at tile[kTile + i], z at tile[2 kTile + i]) as
// float3 at out + i * out_stride bytes; with rest, adds rest + i * rest_stride. Packed strides
// (12 bytes) take the interleaving fast path.
using StoreTileFn = void (*)(const float* tile, uint32_t n, const float* rest, size_t rest_stride, float* out,
                             size_t out_stride);

// Optional fused sparse evaluation (null where an ISA has none): for slots [0, count) of the
// blocked planes, writes packed float3 out[3 s + c] = sum over m < k of w[m] * value(s, m, c),
// exactly count * 3 floats, with the same summation order as AccumulateFn (so the same results).
using SparsePackedFn = void (*)(const void* bases, size_t block_stride, const float* w, uint32_t k, uint32_t count,
                                float* out);

// Optional (null where an ISA has none): out[i] = (float)in[i] for i < n (n a multiple of
// PN_BLOCK_SLOTS). The batch path converts an int16 block once for all NPCs with it.
using ConvertI16Fn = void (*)(const int16_t* in, float* out, size_t n);

struct Kernels {
    pn_isa isa;
    AccumulateFn accumulate_f32;
    AccumulateFn accumulate_i16;
    AccumulateBatchFn batch_f32;
    AccumulateBatchFn batch_i16;
    AxpyFn axpy;
    StoreTileFn store_tile;
    SparsePackedFn sparse_packed_f32 = nullptr;
    SparsePackedFn sparse_packed_i16 = nullptr;
    ConvertI16Fn convert_i16 = nullptr;
};

extern const Kernels kScalarKernels;
#if defined(PNEUMA_HAVE_SSE2)
extern const Kernels kSse2Kernels;
#endif
#if defined(PNEUMA_HAVE_AVX2)
extern const Kernels kAvx2Kernels;
#endif
#if defined(PNEUMA_HAVE_AVX512)
extern const Kernels kAvx512Kernels;
#endif
#if defined(PNEUMA_HAVE_NEON)
extern const Kernels kNeonKernels;
#endif
#if defined(PNEUMA_HAVE_WASM_SIMD128)
extern const Kernels kWasmSimd128Kernels;
#endif

const Kernels& active_kernels();

}  // namespace pneuma::detail
