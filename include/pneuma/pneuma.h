/* Pneuma runtime: the C API.
 *
 * Loads baked breathing assets (.pnb) in place from caller-owned bytes and evaluates them.
 * Nothing here allocates, locks, throws or does I/O. A loaded pn_baked is an immutable view
 * of the caller's bytes: keep the bytes alive and unchanged while it is used; any number of
 * threads may evaluate the same pn_baked at once.
 *
 * Buffers are pointer + count (+ stride in bytes). Every output has a size query.
 * Conventions: metres, litres, Y up, +Z forward. s = chest share of the breath in [0, 1],
 * v = lung volume change in litres relative to the rest (mean) shape. */
#ifndef PNEUMA_H
#define PNEUMA_H

#include <stddef.h>
#include <stdint.h>

#include "pneuma/format.h"

#ifdef __cplusplus
extern "C" {
#endif

#define PNEUMA_VERSION_MAJOR 0
#define PNEUMA_VERSION_MINOR 1
#define PNEUMA_VERSION_PATCH 0

/* Current (newest) baked format version written by the baker; the runtime reads 1..this. */
#define PN_BAKED_VERSION 1u

typedef enum pn_result {
    PN_OK = 0,
    PN_ERROR_NULL_ARGUMENT,       /* a required pointer was null */
    PN_ERROR_TRUNCATED,           /* fewer bytes than the header or total_size says */
    PN_ERROR_BAD_MAGIC,           /* not a Pneuma file of the expected kind */
    PN_ERROR_UNSUPPORTED_VERSION, /* version newer than this runtime, or 0 */
    PN_ERROR_BAD_HEADER,          /* header_size, flags or section count out of range */
    PN_ERROR_CHECKSUM,            /* CRC-32 of the payload does not match */
    PN_ERROR_BAD_SECTION,         /* section offset/size/alignment out of range, overlapping or duplicated */
    PN_ERROR_MISSING_SECTION,     /* a required section is absent */
    PN_ERROR_SIZE_MISMATCH,       /* a section's size disagrees with the counts it holds */
    PN_ERROR_INDEX_OUT_OF_RANGE,  /* a vertex run or index points outside the mesh, or runs overlap */
    PN_ERROR_BAD_VALUE,           /* a value is NaN, infinite or outside its allowed range */
    PN_ERROR_MISALIGNED,          /* the caller's bytes are not 16-byte aligned */
    PN_ERROR_BUFFER_TOO_SMALL,    /* an output buffer's count is below the size query */
    PN_ERROR_INVALID_ARGUMENT,    /* an argument is out of range (count, stride, K) */
    PN_ERROR_NOT_LINEAR,          /* reserved: no longer returned (pn_collapse fits bicubic tables) */
    PN_ERROR_COUNT_
} pn_result;

/* A static, human-readable message for every code; never null. */
const char* pn_result_message(pn_result r);

/* ---- Container (any Pneuma file) ---------------------------------------------------- */

/* A validated view of a container. Sections point into the caller's bytes. */
typedef struct pn_container {
    const uint8_t* data;
    uint64_t size;
    pn_file_header header;
    const pn_section_entry* sections; /* header.section_count entries, in the caller's bytes */
} pn_container;

/* Validates header, section table and checksum of `size` bytes at `data` (16-byte aligned)
 * as a container of kind `magic` with version in [1, max_version]. Every section is checked to
 * lie inside the file, start at a multiple of 16, not overlap another and not repeat a kind. */
pn_result pn_container_open(const void* data, size_t size, uint32_t magic, uint32_t max_version,
                            pn_container* out);

/* Finds a section by kind. Returns its bytes and size, or null (and *size = 0) when absent. */
const void* pn_container_section(const pn_container* c, uint32_t kind, uint64_t* size);

/* CRC-32 (IEEE, reflected). Pass 0 as `crc` to start; chain by passing the previous result. */
uint32_t pn_crc32(uint32_t crc, const void* data, size_t size);

/* FNV-1a 32-bit hash of `size` bytes (joint names). */
uint32_t pn_hash_name(const char* name, size_t size);

/* ---- Baked asset -------------------------------------------------------------------- */

/* An immutable view of a loaded .pnb. Plain data so it can live anywhere (stack, engine
 * component, FFI struct); fields are read-only for callers: use the functions below. */
typedef struct pn_baked {
    pn_container container;
    const pn_baked_info* info;
    const pn_vertex_run* runs;
    const pn_basis_info* basis_info;
    const void* bases;   /* padded_count / 32 blocks x basis_count x 3 x 32 values, int16 or float */
    const void* normals; /* same, or null */
    const pn_weight_table_header* table;
    const float* table_data;
    const pn_pose_header* pose;
    const pn_pose_joint* joints;
    const float* pose_coef;
    const char* meta;
    uint64_t meta_size;
} pn_baked;

/* Loads a .pnb from caller-owned bytes, in place (no copy, no allocation). `data` must be
 * 16-byte aligned and stay alive and unchanged while `out` is used. Validates every offset,
 * count, index and float before returning PN_OK; on error `out` is zeroed. */
pn_result pn_baked_load(const void* data, size_t size, pn_baked* out);

uint32_t pn_baked_vertex_count(const pn_baked* b);
uint32_t pn_baked_affected_count(const pn_baked* b);
uint32_t pn_baked_basis_count(const pn_baked* b);
uint32_t pn_baked_joint_count(const pn_baked* b);
/* Control ranges of s and v stored in the weight table. */
void pn_baked_ranges(const pn_baked* b, float* s_min, float* s_max, float* v_min, float* v_max);
/* Error (mm) from evaluating only the first k bases (k in [0, basis_count]); 0 for k = M. */
float pn_baked_lod_error_mm(const pn_baked* b, uint32_t k);
/* Smallest k whose first-k error is at most `max_error_mm`. */
uint32_t pn_baked_lod_for_error(const pn_baked* b, float max_error_mm);
/* Writes up to `count` affected vertex indices in slot order; returns affected_count. */
uint32_t pn_baked_affected_indices(const pn_baked* b, uint32_t* out, uint32_t count);
/* The metadata JSON (not zero-terminated); *size receives its length. */
const char* pn_baked_metadata(const pn_baked* b, uint64_t* size);
/* Name of joint j (zero-terminated, in the asset), or null when j is out of range. */
const char* pn_baked_joint_name(const pn_baked* b, uint32_t j);
/* Index of the joint with this name, or -1. */
int32_t pn_baked_find_joint(const pn_baked* b, const char* name);

/* ---- Per-frame evaluation (no allocation, no locks, no I/O) -------------------------- */

/* Weights w_m(s, v) for all basis_count bases into `out` (count >= basis_count).
 * s and v are clamped to the table's control ranges (documented in docs/runtime.md). */
pn_result pn_weights(const pn_baked* b, float s, float v, float* out, uint32_t count);

typedef enum pn_eval_flags {
    PN_EVAL_DEFAULT = 0,
    PN_EVAL_NORMALS = 1 /* evaluate the normal delta bases instead of the position bases */
} pn_eval_flags;

/* One evaluation. Inputs are public; call pn_eval_job_validate or just pn_evaluate, which
 * validates first. */
typedef struct pn_eval_job {
    const pn_baked* baked;
    const float* weights; /* `k` weights: the first k bases are evaluated (level of detail) */
    uint32_t k;           /* 0..basis_count */
    uint32_t flags;       /* pn_eval_flags */
    /* Optional rest positions (vertex_count float3 with stride). When set, out = rest + delta
       for every vertex; otherwise out = delta (0 for unaffected vertices). */
    const float* rest;
    size_t rest_stride; /* bytes between vertices, >= 12, multiple of 4 */
    float* out;         /* vertex_count float3 */
    size_t out_stride;  /* bytes, >= 12, multiple of 4 */
    uint32_t out_count; /* >= vertex_count */
} pn_eval_job;

pn_result pn_eval_job_validate(const pn_eval_job* job);
/* Dense evaluation: writes every vertex of the character. */
pn_result pn_evaluate(const pn_eval_job* job);

/* Sparse evaluation: affected_count deltas (float3, stride bytes) in slot order, i.e. for the
 * vertices pn_baked_affected_indices lists. out_count >= affected_count. */
pn_result pn_evaluate_sparse(const pn_baked* b, const float* weights, uint32_t k, uint32_t flags,
                             float* out, size_t out_stride, uint32_t out_count);

/* Batched sparse evaluation of `npc_count` characters sharing one asset, in one pass over the
 * bases. weights: npc_count x weight_stride floats (first k used). NPC n writes affected_count
 * float3 at out + n * npc_stride bytes, vertex stride out_stride. */
pn_result pn_evaluate_batch(const pn_baked* b, const float* weights, uint32_t weight_stride, uint32_t k,
                            uint32_t npc_count, float* out, size_t out_stride, size_t npc_stride);

/* Batched dense evaluation: as pn_evaluate for each NPC (rest optional, shared by all). */
pn_result pn_evaluate_batch_dense(const pn_baked* b, const float* weights, uint32_t weight_stride,
                                  uint32_t k, uint32_t npc_count, const float* rest, size_t rest_stride,
                                  float* out, size_t out_stride, size_t npc_stride);

/* Collapse for a fixed s: sparse A and B (affected_count float3 each, packed) such that the
 * delta at volume v is A + v * B, for engines that keep two morph targets. count >=
 * affected_count. PN_TABLE_CUBIC_S_LINEAR_V: exact over the v range (the table is linear in v).
 * PN_TABLE_BICUBIC: the least-squares line through the table's delta over [v_min, v_max] for
 * this s (per vertex, integrated over v); its error is the bake report's collapse_error_mm
 * (docs/runtime.md). Outside the v range A + v B extrapolates, where pn_weights clamps. */
pn_result pn_collapse(const pn_baked* b, float s, uint32_t k, float* out_a, float* out_b, uint32_t count);

/* out[i] = a[i] + v * b[i] for `float_count` floats (evaluates a collapsed pair). */
void pn_evaluate_collapsed(const float* a, const float* b, float v, float* out, size_t float_count);

/* Breathing pose: per-joint rotation deltas as quaternions (x, y, z, w), joint_count entries
 * into out (count >= joint_count), for volume v (clamped like pn_weights) and gender in [0, 1]
 * (0 male, 1 female; values between blend the two). `intensity` scales the rotation angle
 * (1 = as learned; paper section 7.1 lets animators tune pose separately from shape). s is
 * accepted for symmetry; the paper's pose model does not depend on it. */
pn_result pn_pose(const pn_baked* b, float s, float v, float gender, float intensity, float* out_quat,
                  uint32_t count);

/* ---- Kernels --------------------------------------------------------------------------- */

typedef enum pn_isa {
    PN_ISA_SCALAR = 0,
    PN_ISA_SSE2 = 1,
    PN_ISA_AVX2 = 2, /* AVX2 + FMA */
    PN_ISA_NEON = 3,
    PN_ISA_AVX512 = 4, /* AVX-512 F + BW + VL (with FMA) */
    PN_ISA_WASM_SIMD128 = 5, /* WebAssembly SIMD128 (wasm builds made with it: runtime/wasm) */
    PN_ISA_AUTO = 255
} pn_isa;

/* The kernel set in use (detected once on first use). */
pn_isa pn_active_isa(void);
/* Whether this build and CPU can run `isa`. */
int pn_isa_supported(pn_isa isa);
/* Forces a kernel set (tests, benchmarks); PN_ISA_AUTO restores detection. Returns
 * PN_ERROR_INVALID_ARGUMENT when unsupported. Not for use while other threads evaluate. */
pn_result pn_set_isa(pn_isa isa);
const char* pn_isa_name(pn_isa isa);

#ifdef __cplusplus
}
#endif

#endif /* PNEUMA_H */
