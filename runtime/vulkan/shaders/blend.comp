// Blends the first-K baked delta bases for up to NPCS_PER_INVOCATION characters per invocation:
// delta(i) = sum over m in [m_begin, m_end) of (w_m * scale_m) * U_m(i). This is eq. 8 of the
// paper after baking (x(s, v) = x_rest + sum_m w_m(s, v) U_m, DESIGN.md "Why the runtime can skip
// the solve"), the same sum runtime/kernels_impl.h computes on the CPU.
//
// Compiled twice: PN_INT16 = 0 (float32 planes) and 1 (int16 planes read as packed uint words,
// so no 16-bit storage feature is needed). Buffer layout: docs/format.md, "Vulkan buffers".
#version 450

#ifndef PN_INT16
#define PN_INT16 0
#endif

#define WORKGROUP 64u
#define NPCS_PER_INVOCATION 4u

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

// Modes and flags (must match runtime/vulkan/internal.h).
#define MODE_VERTEX 0u // one invocation per vertex, dense output, every vertex written
#define MODE_SLOT 1u   // one invocation per affected slot (sparse output, or scatter onto dense)
#define FLAG_REST 1u       // add the rest attribute (MODE_VERTEX)
#define FLAG_ACCUMULATE 2u // add onto the output (later basis chunks)
#define FLAG_NORMALS 4u    // use the normal scales
#define FLAG_SCATTER 8u    // MODE_SLOT writes at the slot's vertex (dense output)

layout(push_constant) uniform Params {
    uint mode;
    uint flags;
    uint item_base;      // first vertex (MODE_VERTEX) or slot (MODE_SLOT) of this dispatch
    uint item_end;       // one past the last
    uint padded;         // plane length (pn_baked_info.padded_count)
    uint run_count;
    uint m_begin;        // bases of this pass
    uint m_end;
    uint plane_x;        // element index of (m_begin, x plane, slot 0) in binding 1 (2, 3 for y, z)
    uint plane_y;
    uint plane_z;
    uint npc_count;      // NPCs in this dispatch
    uint w_base;         // float index of NPC 0's weight 0 in binding 4
    uint w_stride;       // floats between NPCs' weights
    uint out_base;       // float index of NPC 0, element 0 in binding 5
    uint out_stride;     // floats between elements
    uint out_npc_stride; // floats between NPCs
    uint rest_base;      // float index of vertex 0 in binding 6
    uint rest_stride;
    uint meta_scales;    // uint index in binding 0 of basis_info[0] (4 words per basis)
    uint meta_runs;      // uint index of runs[0] (first, count)
    uint meta_run_slot;  // uint index of run_slot[0] (first slot of each run)
} pc;

layout(std430, set = 0, binding = 0) readonly buffer Meta { uint meta[]; };
#if PN_INT16
layout(std430, set = 0, binding = 1) readonly buffer PlaneX { uint px[]; };
layout(std430, set = 0, binding = 2) readonly buffer PlaneY { uint py[]; };
layout(std430, set = 0, binding = 3) readonly buffer PlaneZ { uint pz[]; };
// int16 element e of a plane binding: half (e & 1) of little-endian word e >> 1, sign-extended.
float q16(uint word, uint e) { return float(bitfieldExtract(int(word), int((e & 1u) * 16u), 16)); }
vec3 basis_value(uint e) { return vec3(q16(px[(e + pc.plane_x) >> 1], e + pc.plane_x),
                                       q16(py[(e + pc.plane_y) >> 1], e + pc.plane_y),
                                       q16(pz[(e + pc.plane_z) >> 1], e + pc.plane_z)); }
#else
layout(std430, set = 0, binding = 1) readonly buffer PlaneX { float px[]; };
layout(std430, set = 0, binding = 2) readonly buffer PlaneY { float py[]; };
layout(std430, set = 0, binding = 3) readonly buffer PlaneZ { float pz[]; };
vec3 basis_value(uint e) { return vec3(px[e + pc.plane_x], py[e + pc.plane_y], pz[e + pc.plane_z]); }
#endif
layout(std430, set = 0, binding = 4) readonly buffer Weights { float weights[]; };
layout(std430, set = 0, binding = 5) buffer Out { float outv[]; };
layout(std430, set = 0, binding = 6) readonly buffer Rest { float rest[]; };

// Effective weights (w * scale) of this workgroup's NPCs for one chunk of WORKGROUP bases.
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
    uint slot = 0u, element = item;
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
            if ((pc.flags & FLAG_SCATTER) != 0u) {
                uint lo = 0u, hi = pc.run_count;
                while (lo < hi) {
                    const uint mid = (lo + hi) >> 1;
                    if (run_slot(mid) <= slot) lo = mid + 1u; else hi = mid;
                }
                const uint r = lo - 1u;
                element = run_first(r) + (slot - run_slot(r));
            }
        }
    }

    vec3 acc[NPCS_PER_INVOCATION];
    for (uint g = 0u; g < NPCS_PER_INVOCATION; ++g) acc[g] = vec3(0.0);

    const uint scale_field = (pc.flags & FLAG_NORMALS) != 0u ? 1u : 0u;
    for (uint m0 = pc.m_begin; m0 < pc.m_end; m0 += WORKGROUP) {
        const uint n = min(WORKGROUP, pc.m_end - m0);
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
            uint e = (m0 - pc.m_begin) * 3u * pc.padded + slot;
            for (uint j = 0u; j < n; ++j, e += 3u * pc.padded) {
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
        const uint o = pc.out_base + npc * pc.out_npc_stride + element * pc.out_stride;
        vec3 v = base + acc[g];
        if ((pc.flags & FLAG_ACCUMULATE) != 0u) v = vec3(outv[o], outv[o + 1u], outv[o + 2u]) + acc[g];
        outv[o] = v.x;
        outv[o + 1u] = v.y;
        outv[o + 2u] = v.z;
    }
}
