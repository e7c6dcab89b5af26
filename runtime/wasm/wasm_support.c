/* The few helpers the JavaScript wrapper (pneuma.mjs) needs beside the C API: 16-byte aligned
 * memory for the assets (placed once, at load time; the per-frame calls never allocate) and the
 * sizes and field pointers of the structs it lays out in wasm memory. */
#include <stdlib.h>

#include "pneuma/clip.h"
#include "pneuma/pneuma.h"

/* 16-byte aligned block of at least `size` bytes (the loaders' alignment), or 0. */
void* pnw_alloc(size_t size) { return aligned_alloc(16, (size + 15u) & ~(size_t)15u); }
void pnw_free(void* p) { free(p); }

/* sizeof the structs the wrapper allocates, by a fixed code (checked by tests/wasm/runtime_test.mjs
 * against the field lists it writes by offset). */
size_t pnw_sizeof(int what) {
    switch (what) {
        case 0: return sizeof(pn_baked);
        case 1: return sizeof(pn_clip);
        case 2: return sizeof(pn_clip_cursor);
        case 3: return sizeof(pn_breath_params);
        case 4: return sizeof(pn_breath_npc);
        case 5: return sizeof(pn_breath_output);
        case 6: return sizeof(pn_breath_event);
        case 7: return sizeof(pn_clip_info);
        case 8: return sizeof(pn_eval_job);
        default: return 0;
    }
}

/* The loaded asset's header (pn_baked_info, 64 bytes, docs/format.md), or 0. */
const pn_baked_info* pnw_baked_info(const pn_baked* b) { return b ? b->info : 0; }

/* The NPC's four control floats (chest_share, chest_share_weight, pose_intensity, volume_scale,
 * consecutive in pn_breath_npc), so the wrapper needs no field offsets of its own. */
float* pnw_npc_controls(pn_breath_npc* npc) { return &npc->chest_share; }

/* The loaded clip's header (pn_clip_info, 64 bytes, docs/format.md), or 0. */
const pn_clip_info* pnw_clip_info(const pn_clip* c) { return c ? c->info : 0; }
