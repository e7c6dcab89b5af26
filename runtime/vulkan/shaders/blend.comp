// Blends the first-K baked delta bases for up to NPCS_PER_INVOCATION characters per invocation:
// delta(i) = sum over m < k of (w_m * scale_m) * U_m(i). This is eq. 8 of the
// paper after baking (x(s, v) = x_rest + sum_m w_m(s, v) U_m, DESIGN.md "Why the runtime can skip
// the solve"), the same sum runtime/kernels_impl.h computes on the CPU.
//
// Compiled twice: PN_INT16 = 0 (float32 bases) and 1 (int16 bases read as packed uint words,
// so no 16-bit storage feature is needed). Buffer layout: docs/format.md, "Vulkan buffers".
// Within a 32-slot block the 32 invocations of consecutive slots read 32 consecutive values of
// one component: 128 bytes (float32) or 64 bytes (int16) in one coalesced load.
#version 450

#ifndef PN_INT16
#define PN_INT16 0
#endif

#define WORKGROUP 64u
#define NPCS_PER_INVOCATION 4u

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

// Modes and flags (must match runtime/vulkan/internal.h).
#define MODE_VERTEX 0u // one invocation per vertex, dense output, every vertex of the range written
#define MODE_SLOT 1u   // one invocation per affected slot, sparse output
#define FLAG_REST 1u    // add the rest attribute (MODE_VERTEX)
#define FLAG_NORMALS 4u // use the normal scales

// Bases are blocked AoSoA (docs/format.md, BPOS): value (slot i, basis m, component c) is
// element ((i / 32) * M * 3 + m * 3 + c) * 32 + i % 32. A dispatch sees one chunk of whole
// blocks, starting at slot `slot_begin` (a multiple of 32) at element `bases_base` of binding 1.
#define BLOCK 32u

layout(push_constant) uniform Params {
    uint mode;
    uint flags;
    uint item_base;      // first vertex (MODE_VERTEX) or slot (MODE_SLOT) of this dispatch
    uint item_end;       // one past the last
    uint basis_count;    // M: bases per block (pn_baked_info.basis_count)
    uint k;              // bases blended: the first k (level of detail)
    uint slot_begin;     // first slot of the bound chunk (multiple of 32)
    uint bases_base;     // element index of (slot_begin, basis 0, x) in binding 1
    uint run_count;
    uint npc_count;      // NPCs in this dispatch
    uint w_base;         // float index of NPC 0's weight 0 in binding 2
    uint w_stride;       // floats between NPCs' weights
    uint out_base;       // float index of NPC 0, element 0 in binding 3
    uint out_stride;     // floats between elements
    uint out_npc_stride; // floats between NPCs
    uint rest_base;      // float index of vertex 0 in binding 4
    uint rest_stride;
    uint meta_scales;    // uint index in binding 0 of basis_info[0] (4 words per basis)
    uint meta_runs;      // uint index of runs[0] (first, count)
    uint meta_run_slot;  // uint index of run_slot[0] (first slot of each run)
} pc;

layout(std430, set = 0, binding = 0) readonly buffer Meta { uint meta[]; };
#if PN_INT16
layout(std430, set = 0, binding = 1) readonly buffer Bases { uint bases[]; };
// int16 element e: half (e & 1) of little-endian word e >> 1, sign-extended.
float q16(uint e) { return float(bitfieldExtract(int(bases[e >> 1]), int((e & 1u) * 16u), 16)); }
vec3 basis_value(uint e) { return vec3(q16(e), q16(e + BLOCK), q16(e + 2u * BLOCK)); }
#else
layout(std430, set = 0, binding = 1) readonly buffer Bases { float bases[]; };
vec3 basis_value(uint e) { return vec3(bases[e], bases[e + BLOCK], bases[e + 2u * BLOCK]); }
#endif
layout(std430, set = 0, binding = 2) readonly buffer Weights { float weights[]; };
layout(std430, set = 0, binding = 3) buffer Out { float outv[]; };
layout(std430, set = 0, binding = 4) readonly buffer Rest { float rest[]; };

// Effective weights (w * scale) of this workgroup's NPCs for one group of WORKGROUP bases.
shared float s_w[NPCS_PER_INVOCATION][WORKGROUP];

uint run_first(uint r) { return meta[pc.meta_runs + 2u * r]; }
uint run_count_of(uint r) { return meta[pc.meta_runs + 2u * r + 1u]; }
uint run_slot(uint r) { return meta[pc.meta_run_slot + r]; }

void main() {
    const uint item = pc.item_base + gl_GlobalInvocationID.x;
    const uint npc0 = gl_WorkGroupID.y * NPCS_PER_INVOCATION;
    bool in_range = item < pc.item_end;

    // Which slot this invocation blends, and which output element it writes.
    bool affected = false;
    uint slot = 0u;
    if (in_range) {
        if (pc.mode == MODE_VERTEX) {
            // Last run starting at or before the vertex (runs are sorted and disjoint).
            uint lo = 0u, hi = pc.run_count;
            while (lo < hi) {
                const uint mid = (lo + hi) >> 1;
                if (run_first(mid) <= item) lo = mid + 1u; else hi = mid;
            }
            if (lo > 0u) {
                const uint r = lo - 1u;
                const uint off = item - run_first(r);
                if (off < run_count_of(r)) { affected = true; slot = run_slot(r) + off; }
            }
        } else {
            affected = true;
            slot = item;
        }
    }

    vec3 acc[NPCS_PER_INVOCATION];
    for (uint g = 0u; g < NPCS_PER_INVOCATION; ++g) acc[g] = vec3(0.0);

    // The chunk's blocks start at slot_begin; basis m of slot `slot` starts 96 elements after
    // basis m - 1 inside the slot's block.
    const uint local = slot - pc.slot_begin;
    const uint block_elems = pc.basis_count * 3u * BLOCK;
    const uint scale_field = (pc.flags & FLAG_NORMALS) != 0u ? 1u : 0u;
    for (uint m0 = 0u; m0 < pc.k; m0 += WORKGROUP) {
        const uint n = min(WORKGROUP, pc.k - m0);
        barrier();
        {
            const uint j = gl_LocalInvocationID.x;
            // int16 planes carry a per-basis scale; float planes are used as stored (the CPU path
            // ignores pn_basis_info.scale for float32 too).
            const float scale = j >= n ? 0.0 : (PN_INT16 != 0 ? uintBitsToFloat(meta[pc.meta_scales + 4u * (m0 + j) + scale_field]) : 1.0);
            for (uint g = 0u; g < NPCS_PER_INVOCATION; ++g) {
                const uint npc = npc0 + g;
                s_w[g][j] = (j < n && npc < pc.npc_count) ? weights[pc.w_base + npc * pc.w_stride + m0 + j] * scale : 0.0;
            }
        }
        barrier();
        if (affected) {
            uint e = pc.bases_base + (local / BLOCK) * block_elems + m0 * 3u * BLOCK + local % BLOCK;
            for (uint j = 0u; j < n; ++j, e += 3u * BLOCK) {
                const vec3 b = basis_value(e);
                for (uint g = 0u; g < NPCS_PER_INVOCATION; ++g) acc[g] += s_w[g][j] * b;
            }
        }
    }

    if (!in_range) return;
    vec3 base = vec3(0.0);
    if (pc.mode == MODE_VERTEX && (pc.flags & FLAG_REST) != 0u) {
        const uint r = pc.rest_base + item * pc.rest_stride;
        base = vec3(rest[r], rest[r + 1u], rest[r + 2u]);
    }
    for (uint g = 0u; g < NPCS_PER_INVOCATION; ++g) {
        const uint npc = npc0 + g;
        if (npc >= pc.npc_count) break;
        const uint o = pc.out_base + npc * pc.out_npc_stride + item * pc.out_stride;
        const vec3 v = base + acc[g];
        outv[o] = v.x;
        outv[o + 1u] = v.y;
        outv[o + 2u] = v.z;
    }
}
