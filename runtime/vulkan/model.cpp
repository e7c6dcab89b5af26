// A baked asset's static data on the GPU: bases, normal bases, basis scales and vertex runs in
// the .pnb layout (docs/format.md "Vulkan buffers"), uploaded once through a staging buffer,
// and the plan of block chunks that keeps every descriptor within maxStorageBufferRange.
#include "internal.h"

using namespace pneuma::vk;

namespace {

constexpr VkDeviceSize align16(VkDeviceSize x) { return (x + 15) & ~(VkDeviceSize)15; }

void destroy_model(pn_vk_model* m) {
    pn_vk_context* c = m->ctx;
    pn_vk_buffer_destroy(c, &m->meta);
    pn_vk_buffer_destroy(c, &m->bases);
    pn_vk_buffer_destroy(c, &m->normals);
    pn_vk_buffer_destroy(c, &m->staging);
    host_free(c->host_cb(), m->chunks);
    host_delete(c->host_cb(), m);
}

// Splits the bases into chunks of whole 32-slot blocks (a block holds all M bases of its 32
// slots: M * 96 values, at most 384 KiB for M = 1024 float32), as many blocks per chunk as one
// descriptor can span after the worst-case alignment slack. Every valid asset therefore binds
// on any conformant device (maxStorageBufferRange >= 128 MiB).
pn_vk_result plan_chunks(pn_vk_model* m, const pn_vertex_run* runs) {
    const pn_vk_context& c = *m->ctx;
    const VkDeviceSize block = (VkDeviceSize)m->basis_count * 3 * kBlockSlots * m->elem;
    const VkDeviceSize room = c.storage_range - c.offset_alignment;
    if (block > room) return PN_VK_ERROR_TOO_LARGE;
    const uint32_t blocks = m->padded_count / kBlockSlots;
    const VkDeviceSize fit = room / block;
    const uint32_t per_chunk = blocks == 0 ? 1 : (fit < blocks ? (uint32_t)fit : blocks);
    m->chunk_count = blocks == 0 ? 1 : (blocks + per_chunk - 1) / per_chunk;
    m->chunks = host_array<Chunk>(c.host_cb(), m->chunk_count);
    if (!m->chunks) return PN_VK_ERROR_OUT_OF_HOST_MEMORY;
    const VkDeviceSize buffer_end = m->bases.size;
    uint32_t r = 0, run_slot = 0;  // run containing the chunk's first slot, and that run's first slot
    for (uint32_t i = 0; i < m->chunk_count; ++i) {
        Chunk& ch = m->chunks[i];
        const uint32_t b0 = i * per_chunk, b1 = b0 + per_chunk < blocks ? b0 + per_chunk : blocks;
        ch.slot_begin = b0 * kBlockSlots;
        ch.slot_end = b1 * kBlockSlots < m->affected_count ? b1 * kBlockSlots : m->affected_count;
        // The vertex of slot_begin starts this chunk's vertex range (vertex 0 for the first).
        while (r < m->run_count && run_slot + runs[r].count <= ch.slot_begin) run_slot += runs[r++].count;
        ch.vertex_begin = i == 0 ? 0 : runs[r].first + (ch.slot_begin - run_slot);
        if (i > 0) m->chunks[i - 1].vertex_end = ch.vertex_begin;
        ch.vertex_end = m->vertex_count;
        const Binding bb = bind_range(c, (VkDeviceSize)b0 * block, (VkDeviceSize)(b1 - b0) * block, m->elem, buffer_end);
        ch.offset = bb.offset;
        ch.range = bb.range;
        ch.bases_base = bb.first_element;
    }
    return PN_VK_OK;
}

}  // namespace

extern "C" {

pn_vk_result pn_vk_model_create(pn_vk_context* ctx, const pn_baked* baked, pn_vk_model** out) {
    if (!out) return PN_VK_ERROR_NULL_ARGUMENT;
    *out = nullptr;
    if (!ctx || !baked || !baked->info || !baked->bases || !baked->basis_info) return PN_VK_ERROR_NULL_ARGUMENT;
    const pn_baked_info& info = *baked->info;
    pn_vk_model* m = host_new<pn_vk_model>(ctx->host_cb());
    if (!m) return PN_VK_ERROR_OUT_OF_HOST_MEMORY;
    m->ctx = ctx;
    m->vertex_count = info.vertex_count;
    m->affected_count = info.affected_count;
    m->padded_count = info.padded_count;
    m->run_count = info.run_count;
    m->basis_count = info.basis_count;
    m->storage = info.storage;
    m->has_normals = info.has_normals && baked->normals;
    m->elem = info.storage == PN_STORAGE_INT16 ? 2 : 4;

    // meta: basis_info[M] (4 words each) | runs[R] (2 words) | run_slot[R + 1]
    m->meta_scales = 0;
    m->meta_runs = 4 * m->basis_count;
    m->meta_run_slot = m->meta_runs + 2 * m->run_count;
    m->meta_bytes = ((VkDeviceSize)m->meta_run_slot + m->run_count + 1) * 4;
    m->bases_bytes = (VkDeviceSize)m->basis_count * 3 * m->padded_count * m->elem;
    if (m->meta_bytes > ctx->storage_range) {
        destroy_model(m);
        return PN_VK_ERROR_TOO_LARGE;
    }

    const VkBufferUsageFlags dst = VK_BUFFER_USAGE_TRANSFER_DST_BIT;
    const VkDeviceSize bases_alloc = align16(m->bases_bytes) ? align16(m->bases_bytes) : 16;
    const VkDeviceSize staging = align16(m->meta_bytes) + align16(m->bases_bytes) * (m->has_normals ? 2 : 1);
    pn_vk_result r = pn_vk_buffer_create(ctx, align16(m->meta_bytes), dst, PN_VK_MEMORY_DEVICE, &m->meta);
    if (r == PN_VK_OK) r = pn_vk_buffer_create(ctx, bases_alloc, dst, PN_VK_MEMORY_DEVICE, &m->bases);
    if (r == PN_VK_OK && m->has_normals) r = pn_vk_buffer_create(ctx, bases_alloc, dst, PN_VK_MEMORY_DEVICE, &m->normals);
    if (r == PN_VK_OK) r = pn_vk_buffer_create(ctx, staging, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, PN_VK_MEMORY_UPLOAD, &m->staging);
    if (r == PN_VK_OK) r = plan_chunks(m, baked->runs);
    if (r != PN_VK_OK) {
        destroy_model(m);
        return r;
    }

    // Fill the staging buffer: the .pnb sections verbatim, plus the run prefix (derived).
    uint8_t* s = (uint8_t*)m->staging.mapped;
    memcpy(s, baked->basis_info, (size_t)m->basis_count * sizeof(pn_basis_info));
    if (m->run_count) memcpy(s + 4 * m->meta_runs, baked->runs, (size_t)m->run_count * sizeof(pn_vertex_run));
    uint32_t* run_slot = (uint32_t*)(s + 4 * (size_t)m->meta_run_slot);
    uint32_t slot = 0;
    for (uint32_t i = 0; i < m->run_count; ++i) {
        run_slot[i] = slot;
        slot += baked->runs[i].count;
    }
    run_slot[m->run_count] = slot;
    uint8_t* p = s + align16(m->meta_bytes);
    if (m->bases_bytes) memcpy(p, baked->bases, (size_t)m->bases_bytes);
    if (m->has_normals && m->bases_bytes) memcpy(p + align16(m->bases_bytes), baked->normals, (size_t)m->bases_bytes);
    *out = m;
    return PN_VK_OK;
}

pn_vk_result pn_vk_cmd_upload_model(pn_vk_model* m, VkCommandBuffer cmd) {
    if (!m || !cmd) return PN_VK_ERROR_NULL_ARGUMENT;
    if (!m->staging.buffer) return PN_VK_ERROR_INVALID_ARGUMENT;  // staging already released
    pn_vk_context& c = *m->ctx;
    VkBufferCopy meta{0, 0, m->meta_bytes};
    c.vk.vkCmdCopyBuffer(cmd, m->staging.buffer, m->meta.buffer, 1, &meta);
    if (m->bases_bytes) {
        VkBufferCopy b{align16(m->meta_bytes), 0, m->bases_bytes};
        c.vk.vkCmdCopyBuffer(cmd, m->staging.buffer, m->bases.buffer, 1, &b);
        if (m->has_normals) {
            b.srcOffset += align16(m->bases_bytes);
            c.vk.vkCmdCopyBuffer(cmd, m->staging.buffer, m->normals.buffer, 1, &b);
        }
    }
    VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
    mb.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
    mb.dstAccessMask = VK_ACCESS_SHADER_READ_BIT;
    c.vk.vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 1, &mb, 0,
                              nullptr, 0, nullptr);
    m->upload_recorded = true;
    return PN_VK_OK;
}

void pn_vk_model_release_staging(pn_vk_model* m) {
    if (m) pn_vk_buffer_destroy(m->ctx, &m->staging);
}

void pn_vk_model_destroy(pn_vk_model* m) {
    if (m) destroy_model(m);
}

uint32_t pn_vk_model_chunk_count(const pn_vk_model* m) { return m ? m->chunk_count : 0; }

VkDeviceSize pn_vk_model_device_bytes(const pn_vk_model* m) {
    return m ? m->meta.size + m->bases.size + m->normals.size : 0;
}

}  // extern "C"
