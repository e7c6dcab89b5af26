// Per-frame evaluation: validation of jobs, tiling, and writing tiles into the caller's
// buffers. The arithmetic lives in kernels_*.cpp; this file is ISA-independent.
#include "internal.h"

#include <math.h>
#include <string.h>

namespace pneuma::detail {
void table_linear(const pn_baked& b, float s, uint32_t k, float* a, float* slope);
void table_fit_linear(const pn_baked& b, float s, uint32_t k, float* a, float* slope);
}

using namespace pneuma::detail;

namespace {

inline float* at(float* base, size_t stride, size_t i) { return (float*)((char*)base + stride * i); }
inline const float* at(const float* base, size_t stride, size_t i) {
    return (const float*)((const char*)base + stride * i);
}

bool stride_ok(size_t stride) { return stride >= 12 && stride % 4 == 0; }

// Effective per-basis weights for the storage: int16 planes need each basis' scale folded in.
// Writes k floats into eff (k <= basis_count <= 1024 is bounded by the loader, but the stack
// buffer is kept small: callers process at most kWeightChunk bases per pass).
constexpr uint32_t kWeightChunk = 64;
// Bases per converted block in the batch path: 32 x 96 floats = 12 KiB of stack.
constexpr uint32_t kConvertBases = 32;
// NPCs whose scaled weights are kept while their blocks are converted: 16 x 32 floats.
constexpr uint32_t kConvertNpcs = 16;

struct Planes {
    const void* data;
    size_t block_stride;  // values between consecutive 32-slot blocks: basis_count * 96
    bool i16;
};

Planes planes_of(const pn_baked& b, uint32_t flags) {
    Planes p;
    p.data = (flags & PN_EVAL_NORMALS) ? b.normals : b.bases;
    p.block_stride = (size_t)b.info->basis_count * 3 * PN_BLOCK_SLOTS;
    p.i16 = b.info->storage == PN_STORAGE_INT16;
    return p;
}

const void* plane_offset(const Planes& p, uint32_t m0) {
    const size_t elem = p.i16 ? 2 : 4;
    return (const char*)p.data + (size_t)m0 * 3 * PN_BLOCK_SLOTS * elem;
}

// Fills tile[3][kTile] with the deltas of slots [slot, slot + count) for one character.
void eval_tile(const Kernels& kern, const pn_baked& b, const Planes& p, const float* w, uint32_t k, uint32_t flags,
               uint32_t slot, uint32_t count, float* tile) {
    const uint32_t padded_count = (count + PN_BLOCK_SLOTS - 1) & ~(PN_BLOCK_SLOTS - 1);
    float eff[kWeightChunk];
    bool first = true;
    float partial[3 * kTile];
    for (uint32_t m0 = 0; m0 < k || first; m0 += kWeightChunk) {
        const uint32_t n = k - m0 < kWeightChunk ? k - m0 : kWeightChunk;
        for (uint32_t m = 0; m < n; ++m) {
            const float scale = p.i16 ? ((flags & PN_EVAL_NORMALS) ? b.basis_info[m0 + m].normal_scale
                                                                   : b.basis_info[m0 + m].scale)
                                      : 1.f;
            eff[m] = w[m0 + m] * scale;
        }
        float* dst = first ? tile : partial;
        if (p.i16)
            kern.accumulate_i16(plane_offset(p, m0), p.block_stride, eff, n, slot, padded_count, dst);
        else
            kern.accumulate_f32(plane_offset(p, m0), p.block_stride, eff, n, slot, padded_count, dst);
        if (!first)
            for (uint32_t i = 0; i < 3 * kTile; ++i) tile[i] += partial[i];
        first = false;
        if (k == 0) break;
    }
}

// Batch variant: tile is [group][3][kTile]; w rows have stride wstride.
void eval_tile_group(const Kernels& kern, const pn_baked& b, const Planes& p, const float* w, uint32_t wstride,
                     uint32_t k, uint32_t group, uint32_t slot, uint32_t count, float* tile) {
    const uint32_t padded_count = (count + PN_BLOCK_SLOTS - 1) & ~(PN_BLOCK_SLOTS - 1);
    if (k > kWeightChunk) {  // rare: fall back to one character at a time
        for (uint32_t g = 0; g < group; ++g)
            eval_tile(kern, b, p, w + (size_t)g * wstride, k, 0, slot, count, tile + (size_t)g * 3 * kTile);
        return;
    }
    float eff[kBatchGroup * kWeightChunk];
    for (uint32_t g = 0; g < group; ++g)
        for (uint32_t m = 0; m < k; ++m)
            eff[g * k + m] = w[(size_t)g * wstride + m] * (p.i16 ? b.basis_info[m].scale : 1.f);
    if (p.i16)
        kern.batch_i16(p.data, p.block_stride, eff, k, group, slot, padded_count, tile);
    else
        kern.batch_f32(p.data, p.block_stride, eff, k, group, slot, padded_count, tile);
}

void store_sparse(const Kernels& kern, const float* tile, uint32_t count, float* out, size_t stride, uint32_t slot) {
    kern.store_tile(tile, count, nullptr, 0, at(out, stride, slot), stride);
}

// Walks the runs while tiles are stored densely: writes rest (or zero) into the gaps between
// affected vertices and rest + delta (or delta) onto affected ones.
struct DenseWriter {
    const Kernels& kern;
    const pn_baked& b;
    const float* rest;
    size_t rest_stride;
    float* out;
    size_t out_stride;
    uint32_t run = 0;       // current run
    uint32_t in_run = 0;    // slots of the current run already written
    uint32_t next_gap = 0;  // first vertex not yet written

    void fill(uint32_t from, uint32_t to) {
        if (from >= to) return;
        // Packed buffers: one block copy (or clear) for the whole gap.
        if (out_stride == 12 && (!rest || rest_stride == 12)) {
            if (rest)
                memcpy(at(out, 12, from), at(rest, 12, from), size_t(to - from) * 12);
            else
                memset(at(out, 12, from), 0, size_t(to - from) * 12);
            return;
        }
        if (rest) {
            for (uint32_t v = from; v < to; ++v) {
                const float* r = at(rest, rest_stride, v);
                float* o = at(out, out_stride, v);
                o[0] = r[0];
                o[1] = r[1];
                o[2] = r[2];
            }
        } else {
            for (uint32_t v = from; v < to; ++v) {
                float* o = at(out, out_stride, v);
                o[0] = o[1] = o[2] = 0.f;
            }
        }
    }

    void put(const float* tile, uint32_t count) {
        uint32_t i = 0;
        while (i < count) {
            const pn_vertex_run& r = b.runs[run];
            if (in_run == 0) fill(next_gap, r.first);
            const uint32_t n = (r.count - in_run) < (count - i) ? (r.count - in_run) : (count - i);
            const uint32_t v0 = r.first + in_run;
            // Within a run, vertices are consecutive: one strided tile store. The tile pointer is
            // offset by i; its planes keep their kTile spacing.
            kern.store_tile(tile + i, n, rest ? at(rest, rest_stride, v0) : nullptr, rest_stride, at(out, out_stride, v0),
                            out_stride);
            i += n;
            in_run += n;
            if (in_run == r.count) {
                next_gap = r.first + r.count;
                ++run;
                in_run = 0;
            }
        }
    }

    void finish() { fill(next_gap, b.info->vertex_count); }
};

bool weights_ok(const float* w, uint32_t k) {
    for (uint32_t m = 0; m < k; ++m)
        if (!isfinite(w[m])) return false;
    return true;
}

pn_result check_common(const pn_baked* b, const float* w, uint32_t k, uint32_t flags) {
    if (!b || !b->info) return PN_ERROR_NULL_ARGUMENT;
    if (k > b->info->basis_count || (flags & ~(uint32_t)PN_EVAL_NORMALS)) return PN_ERROR_INVALID_ARGUMENT;
    if ((flags & PN_EVAL_NORMALS) && !b->normals) return PN_ERROR_INVALID_ARGUMENT;
    if (k && !w) return PN_ERROR_NULL_ARGUMENT;
    if (!weights_ok(w, k)) return PN_ERROR_BAD_VALUE;
    return PN_OK;
}

}  // namespace

extern "C" {

pn_result pn_eval_job_validate(const pn_eval_job* job) {
    if (!job) return PN_ERROR_NULL_ARGUMENT;
    pn_result r = check_common(job->baked, job->weights, job->k, job->flags);
    if (r != PN_OK) return r;
    if (!job->out) return PN_ERROR_NULL_ARGUMENT;
    if (!stride_ok(job->out_stride) || (job->rest && !stride_ok(job->rest_stride))) return PN_ERROR_INVALID_ARGUMENT;
    if (job->out_count < job->baked->info->vertex_count) return PN_ERROR_BUFFER_TOO_SMALL;
    return PN_OK;
}

pn_result pn_evaluate(const pn_eval_job* job) {
    pn_result r = pn_eval_job_validate(job);
    if (r != PN_OK) return r;
    const pn_baked& b = *job->baked;
    const Kernels& kern = active_kernels();
    const Planes p = planes_of(b, job->flags);
    DenseWriter wr{kern, b, job->rest, job->rest_stride, job->out, job->out_stride};
    alignas(64) float tile[3 * kTile];
    for (uint32_t slot = 0; slot < b.info->affected_count; slot += kTile) {
        const uint32_t n = b.info->affected_count - slot < kTile ? b.info->affected_count - slot : kTile;
        eval_tile(kern, b, p, job->weights, job->k, job->flags, slot, n, tile);
        wr.put(tile, n);
    }
    wr.finish();
    return PN_OK;
}

pn_result pn_evaluate_sparse(const pn_baked* b, const float* weights, uint32_t k, uint32_t flags, float* out,
                             size_t out_stride, uint32_t out_count) {
    pn_result r = check_common(b, weights, k, flags);
    if (r != PN_OK) return r;
    if (!out && b->info->affected_count) return PN_ERROR_NULL_ARGUMENT;
    if (!stride_ok(out_stride)) return PN_ERROR_INVALID_ARGUMENT;
    if (out_count < b->info->affected_count) return PN_ERROR_BUFFER_TOO_SMALL;
    const Kernels& kern = active_kernels();
    const Planes p = planes_of(*b, flags);
    // Packed output and a fused kernel (AVX-512): one pass, no tile round trip.
    const SparsePackedFn fused = p.i16 ? kern.sparse_packed_i16 : kern.sparse_packed_f32;
    if (fused && out_stride == 12 && k <= kWeightChunk) {
        float eff[kWeightChunk];
        for (uint32_t m = 0; m < k; ++m)
            eff[m] = weights[m] * (p.i16 ? ((flags & PN_EVAL_NORMALS) ? b->basis_info[m].normal_scale : b->basis_info[m].scale) : 1.f);
        fused(p.data, p.block_stride, eff, k, b->info->affected_count, out);
        return PN_OK;
    }
    alignas(64) float tile[3 * kTile];
    for (uint32_t slot = 0; slot < b->info->affected_count; slot += kTile) {
        const uint32_t n = b->info->affected_count - slot < kTile ? b->info->affected_count - slot : kTile;
        eval_tile(kern, *b, p, weights, k, flags, slot, n, tile);
        store_sparse(kern, tile, n, out, out_stride, slot);
    }
    return PN_OK;
}

static pn_result check_batch(const pn_baked* b, const float* weights, uint32_t weight_stride, uint32_t k,
                             uint32_t npc_count, float* out, size_t out_stride) {
    if (!b || !b->info) return PN_ERROR_NULL_ARGUMENT;
    if (k > b->info->basis_count || weight_stride < k) return PN_ERROR_INVALID_ARGUMENT;
    if (npc_count == 0) return PN_OK;
    if (!out || (k && !weights)) return PN_ERROR_NULL_ARGUMENT;
    if (!stride_ok(out_stride)) return PN_ERROR_INVALID_ARGUMENT;
    for (uint32_t n = 0; n < npc_count; ++n)
        if (!weights_ok(weights + (size_t)n * weight_stride, k)) return PN_ERROR_BAD_VALUE;
    return PN_OK;
}

pn_result pn_evaluate_batch(const pn_baked* b, const float* weights, uint32_t weight_stride, uint32_t k,
                            uint32_t npc_count, float* out, size_t out_stride, size_t npc_stride) {
    pn_result r = check_batch(b, weights, weight_stride, k, npc_count, out, out_stride);
    if (r != PN_OK || npc_count == 0) return r;
    if (npc_count > 1 && npc_stride < out_stride * b->info->affected_count) return PN_ERROR_INVALID_ARGUMENT;
    // One NPC is a single evaluation: the single-character kernels keep more accumulators in
    // flight than a batch group of one (same products, same order).
    if (npc_count == 1) return pn_evaluate_sparse(b, weights, k, 0, out, out_stride, b->info->affected_count);
    const Kernels& kern = active_kernels();
    const Planes p = planes_of(*b, 0);
    alignas(64) float tile[kBatchGroup * 3 * kTile];
    if (p.i16 && kern.convert_i16 && k <= kConvertBases && npc_count > kBatchGroup) {
        // Block-major with a converted copy (AVX-512): each 32-slot int16 block of the first k
        // bases is converted to float once into L1, and every group of NPCs runs the float32
        // kernel on it, with each basis' scale folded into its weights. Same products and
        // summation order as the int16 kernel.
        alignas(64) float conv[kConvertBases * 3 * PN_BLOCK_SLOTS];
        float eff[kConvertNpcs * kConvertBases];
        for (uint32_t c0 = 0; c0 < npc_count; c0 += kConvertNpcs) {  // chunks of NPCs: weights scaled once
            const uint32_t chunk = npc_count - c0 < kConvertNpcs ? npc_count - c0 : kConvertNpcs;
            for (uint32_t g = 0; g < chunk; ++g)
                for (uint32_t m = 0; m < k; ++m)
                    eff[g * k + m] = weights[(size_t)(c0 + g) * weight_stride + m] * b->basis_info[m].scale;
            for (uint32_t slot = 0; slot < b->info->affected_count; slot += PN_BLOCK_SLOTS) {
                const uint32_t n =
                    b->info->affected_count - slot < PN_BLOCK_SLOTS ? b->info->affected_count - slot : PN_BLOCK_SLOTS;
                kern.convert_i16((const int16_t*)p.data + (size_t)(slot / PN_BLOCK_SLOTS) * p.block_stride, conv,
                                 (size_t)k * 3 * PN_BLOCK_SLOTS);
                for (uint32_t g0 = 0; g0 < chunk; g0 += kBatchGroup) {
                    const uint32_t group = chunk - g0 < kBatchGroup ? chunk - g0 : kBatchGroup;
                    kern.batch_f32(conv, (size_t)k * 3 * PN_BLOCK_SLOTS, eff + g0 * k, k, group, 0, PN_BLOCK_SLOTS, tile);
                    for (uint32_t g = 0; g < group; ++g)
                        store_sparse(kern, tile + (size_t)g * 3 * kTile, n,
                                     (float*)((char*)out + npc_stride * (c0 + g0 + g)), out_stride, slot);
                }
            }
        }
        return PN_OK;
    }
    // Tile-major: each tile of every basis is read from memory once and reused from L1 by all NPCs.
    for (uint32_t slot = 0; slot < b->info->affected_count; slot += kTile) {
        const uint32_t n = b->info->affected_count - slot < kTile ? b->info->affected_count - slot : kTile;
        for (uint32_t g0 = 0; g0 < npc_count; g0 += kBatchGroup) {
            const uint32_t group = npc_count - g0 < kBatchGroup ? npc_count - g0 : kBatchGroup;
            eval_tile_group(kern, *b, p, weights + (size_t)g0 * weight_stride, weight_stride, k, group, slot, n, tile);
            for (uint32_t g = 0; g < group; ++g)
                store_sparse(kern, tile + (size_t)g * 3 * kTile, n, (float*)((char*)out + npc_stride * (g0 + g)), out_stride,
                             slot);
        }
    }
    return PN_OK;
}

pn_result pn_evaluate_batch_dense(const pn_baked* b, const float* weights, uint32_t weight_stride, uint32_t k,
                                  uint32_t npc_count, const float* rest, size_t rest_stride, float* out,
                                  size_t out_stride, size_t npc_stride) {
    pn_result r = check_batch(b, weights, weight_stride, k, npc_count, out, out_stride);
    if (r != PN_OK || npc_count == 0) return r;
    if (rest && !stride_ok(rest_stride)) return PN_ERROR_INVALID_ARGUMENT;
    if (npc_count > 1 && npc_stride < out_stride * b->info->vertex_count) return PN_ERROR_INVALID_ARGUMENT;
    const Kernels& kern = active_kernels();
    const Planes p = planes_of(*b, 0);
    alignas(64) float tile[kBatchGroup * 3 * kTile];
    for (uint32_t g0 = 0; g0 < npc_count; g0 += kBatchGroup) {
        const uint32_t group = npc_count - g0 < kBatchGroup ? npc_count - g0 : kBatchGroup;
        DenseWriter wr[kBatchGroup] = {
            {kern, *b, rest, rest_stride, (float*)((char*)out + npc_stride * g0), out_stride},
            {kern, *b, rest, rest_stride, (float*)((char*)out + npc_stride * (g0 + 1)), out_stride},
            {kern, *b, rest, rest_stride, (float*)((char*)out + npc_stride * (g0 + 2)), out_stride},
            {kern, *b, rest, rest_stride, (float*)((char*)out + npc_stride * (g0 + 3)), out_stride}};
        for (uint32_t slot = 0; slot < b->info->affected_count; slot += kTile) {
            const uint32_t n = b->info->affected_count - slot < kTile ? b->info->affected_count - slot : kTile;
            eval_tile_group(kern, *b, p, weights + (size_t)g0 * weight_stride, weight_stride, k, group, slot, n, tile);
            for (uint32_t g = 0; g < group; ++g) wr[g].put(tile + (size_t)g * 3 * kTile, n);
        }
        for (uint32_t g = 0; g < group; ++g) wr[g].finish();
    }
    return PN_OK;
}

pn_result pn_collapse(const pn_baked* b, float s, uint32_t k, float* out_a, float* out_b, uint32_t count) {
    if (!b || !b->info || !out_a || !out_b) return PN_ERROR_NULL_ARGUMENT;
    if (k > b->info->basis_count || k > kWeightChunk * 16) return PN_ERROR_INVALID_ARGUMENT;
    if (count < b->info->affected_count) return PN_ERROR_BUFFER_TOO_SMALL;
    if (isnan(s)) return PN_ERROR_BAD_VALUE;
    float a[1024], slope[1024];  // k <= basis_count <= 1024 (loader limit): 8 KiB of stack
    if (b->table->kind == PN_TABLE_CUBIC_S_LINEAR_V) table_linear(*b, s, k, a, slope);  // exact
    else table_fit_linear(*b, s, k, a, slope);  // least-squares line over the v range
    pn_result r = pn_evaluate_sparse(b, a, k, 0, out_a, 12, count);
    if (r == PN_OK) r = pn_evaluate_sparse(b, slope, k, 0, out_b, 12, count);
    return r;
}

void pn_evaluate_collapsed(const float* a, const float* b, float v, float* out, size_t float_count) {
    if (!a || !b || !out) return;
    active_kernels().axpy(a, b, v, out, float_count);
}

}  // extern "C"
