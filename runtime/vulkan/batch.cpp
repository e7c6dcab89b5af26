// A model bound to one evaluation's buffers (descriptor sets made once), and the per-frame
// recording: barriers, dispatches per chunk, weight updates. Nothing here allocates per frame.
#include "internal.h"

using namespace pneuma::vk;

namespace {

bool mult4(VkDeviceSize x) { return x % 4 == 0; }

// Bytes one NPC's output spans: (items - 1) * stride + 12, 0 when there are no items.
VkDeviceSize extent(uint32_t items, VkDeviceSize stride) { return items ? (VkDeviceSize)(items - 1) * stride + 12 : 0; }

uint32_t items_of(const pn_vk_model* m, uint32_t output) {
    return output == PN_VK_OUTPUT_DENSE ? m->vertex_count : m->affected_count;
}

// Largest n (>= 0) with (n - 1) * stride + first <= room, capped at cap.
uint32_t fit(VkDeviceSize room, VkDeviceSize first, VkDeviceSize stride, uint32_t cap) {
    if (first > room) return 0;
    if (stride == 0) return cap;
    const VkDeviceSize n = (room - first) / stride + 1;
    return n < cap ? (uint32_t)n : cap;
}

void destroy_batch(pn_vk_batch* b) {
    pn_vk_context* c = b->ctx;
    if (b->pool) c->vk.vkDestroyDescriptorPool(c->device, b->pool, c->host_cb());
    pn_vk_buffer_destroy(c, &b->own_weights);
    host_free(c->host_cb(), b->sets);
    host_free(c->host_cb(), b->w_base);
    host_free(c->host_cb(), b->out_base);
    host_delete(c->host_cb(), b);
}

void barrier(const pn_vk_context& c, VkCommandBuffer cmd, VkPipelineStageFlags src, VkAccessFlags src_access,
             VkPipelineStageFlags dst, VkAccessFlags dst_access) {
    VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
    mb.srcAccessMask = src_access;
    mb.dstAccessMask = dst_access;
    c.vk.vkCmdPipelineBarrier(cmd, src, dst, 0, 1, &mb, 0, nullptr, 0, nullptr);
}

}  // namespace

extern "C" {

VkDeviceSize pn_vk_batch_output_bytes(const pn_vk_model* m, uint32_t output, uint32_t npcs, VkDeviceSize out_stride,
                                      VkDeviceSize out_npc_stride) {
    if (!m || npcs == 0 || output > PN_VK_OUTPUT_SPARSE) return 0;
    const VkDeviceSize e = extent(items_of(m, output), out_stride);
    return e ? (VkDeviceSize)(npcs - 1) * out_npc_stride + e : 0;
}

pn_vk_result pn_vk_batch_create(pn_vk_context* ctx, const pn_vk_batch_desc* d, pn_vk_batch** out) {
    if (!out) return PN_VK_ERROR_NULL_ARGUMENT;
    *out = nullptr;
    if (!ctx || !d || !d->model || !d->out.buffer) return PN_VK_ERROR_NULL_ARGUMENT;
    pn_vk_model* m = d->model;
    if (m->ctx != ctx) return PN_VK_ERROR_INVALID_ARGUMENT;
    if (d->max_npcs == 0 || d->output > PN_VK_OUTPUT_SPARSE || (d->flags & ~(uint32_t)PN_VK_BATCH_NORMALS))
        return PN_VK_ERROR_INVALID_ARGUMENT;
    if ((d->flags & PN_VK_BATCH_NORMALS) && !m->has_normals) return PN_VK_ERROR_NO_NORMALS;
    const uint32_t ws = d->weight_stride ? d->weight_stride : m->basis_count;
    if (ws < m->basis_count) return PN_VK_ERROR_INVALID_ARGUMENT;
    const uint32_t items = items_of(m, d->output);
    if (d->out_stride < 12 || !mult4(d->out_stride) || !mult4(d->out_npc_stride) || !mult4(d->out.offset))
        return PN_VK_ERROR_INVALID_ARGUMENT;
    const VkDeviceSize per_npc = extent(items, d->out_stride);
    if (d->max_npcs > 1 && d->out_npc_stride < per_npc) return PN_VK_ERROR_INVALID_ARGUMENT;  // NPCs would overlap
    if (d->out.size < pn_vk_batch_output_bytes(m, d->output, d->max_npcs, d->out_stride, d->out_npc_stride))
        return PN_VK_ERROR_BUFFER_TOO_SMALL;
    const bool has_rest = d->rest.buffer != VK_NULL_HANDLE;
    if (has_rest) {
        if (d->output != PN_VK_OUTPUT_DENSE || d->rest_stride < 12 || !mult4(d->rest_stride) || !mult4(d->rest.offset))
            return PN_VK_ERROR_INVALID_ARGUMENT;
        if (d->rest.size < extent(m->vertex_count, d->rest_stride)) return PN_VK_ERROR_BUFFER_TOO_SMALL;
    }
    const VkDeviceSize wbytes = ((VkDeviceSize)(d->max_npcs - 1) * ws + m->basis_count) * 4;
    if (d->weights.buffer) {
        if (!mult4(d->weights.offset)) return PN_VK_ERROR_INVALID_ARGUMENT;
        if (d->weights.size < wbytes) return PN_VK_ERROR_BUFFER_TOO_SMALL;
    }

    // NPCs per descriptor set: every bound range stays within the storage range (minus the
    // worst-case alignment slack) and the workgroup count in y within the device limit.
    const VkDeviceSize room = ctx->storage_range - ctx->offset_alignment;
    uint32_t chunk = d->max_npcs;
    const VkDeviceSize gy = (VkDeviceSize)ctx->max_groups_y * kNpcsPerInvocation;
    if (gy < chunk) chunk = (uint32_t)gy;
    chunk = fit(room, per_npc, d->out_npc_stride, chunk);
    chunk = fit(room, (VkDeviceSize)m->basis_count * 4, (VkDeviceSize)ws * 4, chunk);
    if (chunk == 0 || (has_rest && extent(m->vertex_count, d->rest_stride) > room)) return PN_VK_ERROR_TOO_LARGE;
    if (d->out_stride / 4 > UINT32_MAX || (chunk > 1 && d->out_npc_stride / 4 > UINT32_MAX) || (has_rest && d->rest_stride / 4 > UINT32_MAX))
        return PN_VK_ERROR_TOO_LARGE;

    pn_vk_batch* b = host_new<pn_vk_batch>(ctx->host_cb());
    if (!b) return PN_VK_ERROR_OUT_OF_HOST_MEMORY;
    b->ctx = ctx;
    b->model = m;
    b->desc = *d;
    b->weight_stride = ws;
    b->npc_chunk = chunk;
    b->npc_chunks = (d->max_npcs + chunk - 1) / chunk;
    b->weights = d->weights;
    pn_vk_result r = PN_VK_OK;
    if (!d->weights.buffer) {
        r = pn_vk_buffer_create(ctx, (VkDeviceSize)d->max_npcs * ws * 4, 0, PN_VK_MEMORY_UPLOAD, &b->own_weights);
        if (r == PN_VK_OK) {
            b->weights = {b->own_weights.buffer, 0, b->own_weights.size};
            memset(b->own_weights.mapped, 0, (size_t)b->own_weights.size);
        }
    }
    const uint32_t set_count = b->npc_chunks * m->chunk_count;
    if (r == PN_VK_OK) {
        b->sets = host_array<VkDescriptorSet>(ctx->host_cb(), set_count);
        b->w_base = host_array<uint32_t>(ctx->host_cb(), b->npc_chunks);
        b->out_base = host_array<uint32_t>(ctx->host_cb(), b->npc_chunks);
        if (!b->sets || !b->w_base || !b->out_base) r = PN_VK_ERROR_OUT_OF_HOST_MEMORY;
    }
    if (r == PN_VK_OK) {
        VkDescriptorPoolSize ps{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, set_count * kBindingCount};
        VkDescriptorPoolCreateInfo pi{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
        pi.maxSets = set_count;
        pi.poolSizeCount = 1;
        pi.pPoolSizes = &ps;
        if (!ctx->ok(ctx->vk.vkCreateDescriptorPool(ctx->device, &pi, ctx->host_cb(), &b->pool))) r = PN_VK_ERROR_VULKAN_CALL;
    }
    for (uint32_t s = 0; r == PN_VK_OK && s < set_count; ++s) {
        VkDescriptorSetAllocateInfo ai{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
        ai.descriptorPool = b->pool;
        ai.descriptorSetCount = 1;
        ai.pSetLayouts = &ctx->set_layout;
        if (!ctx->ok(ctx->vk.vkAllocateDescriptorSets(ctx->device, &ai, &b->sets[s]))) r = PN_VK_ERROR_VULKAN_CALL;
    }
    if (r != PN_VK_OK) {
        destroy_batch(b);
        return r;
    }

    const pn_vk_buffer& bases = (d->flags & PN_VK_BATCH_NORMALS) ? m->normals : m->bases;
    const VkDeviceSize out_end = d->out.offset + d->out.size, w_end = b->weights.offset + b->weights.size;
    Binding rest{0, 4, 0};
    if (has_rest) {
        rest = bind_range(*ctx, d->rest.offset, extent(m->vertex_count, d->rest_stride), 4, d->rest.offset + d->rest.size);
        b->rest_base = rest.first_element;
    }
    for (uint32_t j = 0; j < b->npc_chunks; ++j) {
        const uint32_t n = (j + 1) * chunk <= d->max_npcs ? chunk : d->max_npcs - j * chunk;
        const Binding o = bind_range(*ctx, d->out.offset + (VkDeviceSize)j * chunk * d->out_npc_stride,
                                     (VkDeviceSize)(n - 1) * d->out_npc_stride + per_npc, 4, out_end);
        const Binding w = bind_range(*ctx, b->weights.offset + (VkDeviceSize)j * chunk * ws * 4,
                                     ((VkDeviceSize)(n - 1) * ws + m->basis_count) * 4, 4, w_end);
        b->out_base[j] = o.first_element;
        b->w_base[j] = w.first_element;
        for (uint32_t ci = 0; ci < m->chunk_count; ++ci) {
            const Chunk& ch = m->chunks[ci];
            VkDescriptorBufferInfo info[kBindingCount] = {
                {m->meta.buffer, 0, m->meta.size},
                {bases.buffer, ch.offset, ch.range},
                {b->weights.buffer, w.offset, w.range},
                {d->out.buffer, o.offset, o.range},
                has_rest ? VkDescriptorBufferInfo{d->rest.buffer, rest.offset, rest.range}
                         : VkDescriptorBufferInfo{m->meta.buffer, 0, m->meta.size},  // unused, must be valid
            };
            VkWriteDescriptorSet wr[kBindingCount];
            for (uint32_t i = 0; i < kBindingCount; ++i) {
                wr[i] = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
                wr[i].dstSet = b->sets[j * m->chunk_count + ci];
                wr[i].dstBinding = i;
                wr[i].descriptorCount = 1;
                wr[i].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
                wr[i].pBufferInfo = &info[i];
            }
            ctx->vk.vkUpdateDescriptorSets(ctx->device, kBindingCount, wr, 0, nullptr);
        }
    }
    *out = b;
    return PN_VK_OK;
}

void pn_vk_batch_destroy(pn_vk_batch* b) {
    if (b) destroy_batch(b);
}

float* pn_vk_batch_weights(pn_vk_batch* b) { return b ? (float*)b->own_weights.mapped : nullptr; }

uint32_t pn_vk_batch_set_count(const pn_vk_batch* b) { return b ? b->npc_chunks * b->model->chunk_count : 0; }

pn_vk_result pn_vk_cmd_evaluate(pn_vk_batch* b, VkCommandBuffer cmd, uint32_t npc_count, uint32_t k,
                                const pn_vk_sync* sync) {
    if (!b || !cmd) return PN_VK_ERROR_NULL_ARGUMENT;
    const pn_vk_model& m = *b->model;
    const pn_vk_context& c = *b->ctx;
    if (npc_count > b->desc.max_npcs || k > m.basis_count) return PN_VK_ERROR_INVALID_ARGUMENT;
    if (!m.upload_recorded) return PN_VK_ERROR_NOT_UPLOADED;
    if (npc_count == 0) return PN_VK_OK;
    const pn_vk_sync none{};
    const pn_vk_sync& s = sync ? *sync : none;
    if (s.before_stages)
        barrier(c, cmd, s.before_stages, s.before_access, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT);
    c.vk.vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, c.pipeline[m.storage == PN_STORAGE_INT16 ? 1 : 0]);

    const bool dense = b->desc.output == PN_VK_OUTPUT_DENSE;
    const bool normals = (b->desc.flags & PN_VK_BATCH_NORMALS) != 0;
    PushConstants pc{};
    pc.flags = normals ? kFlagNormals : 0;
    pc.mode = dense ? kModeVertex : kModeSlot;
    if (dense && b->desc.rest.buffer) pc.flags |= kFlagRest;
    pc.basis_count = m.basis_count;
    pc.k = k;
    pc.run_count = m.run_count;
    pc.w_stride = b->weight_stride;
    pc.out_stride = (uint32_t)(b->desc.out_stride / 4);
    pc.out_npc_stride = b->npc_chunk > 1 ? (uint32_t)(b->desc.out_npc_stride / 4) : 0;
    pc.rest_base = b->rest_base;
    pc.rest_stride = (uint32_t)(b->desc.rest_stride / 4);
    pc.meta_scales = m.meta_scales;
    pc.meta_runs = m.meta_runs;
    pc.meta_run_slot = m.meta_run_slot;
    const uint32_t max_items = c.max_groups_x * kWorkgroup;  // per dispatch along x

    // Pass ci evaluates block chunk ci: dense, its vertex range (every vertex of the range
    // written, rest or zero where unaffected); sparse, its slots. Every output float is written
    // by exactly one invocation of one dispatch and never read, so the passes need no barrier
    // between them (only models larger than the storage range have more than one chunk).
    for (uint32_t ci = 0; ci < m.chunk_count; ++ci) {
        const Chunk& ch = m.chunks[ci];
        pc.slot_begin = ch.slot_begin;
        pc.bases_base = ch.bases_base;
        const uint32_t first = dense ? ch.vertex_begin : ch.slot_begin;
        const uint32_t end = dense ? ch.vertex_end : ch.slot_end;
        for (uint32_t j = 0; j * b->npc_chunk < npc_count; ++j) {
            const uint32_t n0 = j * b->npc_chunk;
            pc.npc_count = npc_count - n0 < b->npc_chunk ? npc_count - n0 : b->npc_chunk;
            pc.w_base = b->w_base[j];
            pc.out_base = b->out_base[j];
            c.vk.vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, c.pipeline_layout, 0, 1,
                                         &b->sets[j * m.chunk_count + ci], 0, nullptr);
            for (uint32_t i0 = first; i0 < end; i0 += max_items) {
                pc.item_base = i0;
                pc.item_end = end - i0 < max_items ? end : i0 + max_items;
                c.vk.vkCmdPushConstants(cmd, c.pipeline_layout, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(pc), &pc);
                c.vk.vkCmdDispatch(cmd, (pc.item_end - i0 + kWorkgroup - 1) / kWorkgroup,
                                   (pc.npc_count + kNpcsPerInvocation - 1) / kNpcsPerInvocation, 1);
            }
        }
    }
    barrier(c, cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_WRITE_BIT,
            s.after_stages ? s.after_stages : (VkPipelineStageFlags)VK_PIPELINE_STAGE_ALL_COMMANDS_BIT,
            s.after_stages ? s.after_access : (VkAccessFlags)VK_ACCESS_MEMORY_READ_BIT);
    return PN_VK_OK;
}

pn_vk_result pn_vk_cmd_write_weights(pn_vk_batch* b, VkCommandBuffer cmd, const float* weights, uint32_t npc_count) {
    if (!b || !cmd || (npc_count && !weights)) return PN_VK_ERROR_NULL_ARGUMENT;
    if (npc_count > b->desc.max_npcs) return PN_VK_ERROR_INVALID_ARGUMENT;
    if (npc_count == 0) return PN_VK_OK;
    const pn_vk_context& c = *b->ctx;
    // Earlier evaluations may still read these weights: execution dependency before the write.
    barrier(c, cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, VK_PIPELINE_STAGE_TRANSFER_BIT, 0);
    // NPC n's weights at n * weight_stride floats, in `weights` and in the buffer; the last NPC
    // needs only basis_count of them (the range may end there).
    const VkDeviceSize bytes = ((VkDeviceSize)(npc_count - 1) * b->weight_stride + b->model->basis_count) * 4;
    constexpr VkDeviceSize kMaxUpdate = 65536;  // vkCmdUpdateBuffer's limit per call
    for (VkDeviceSize done = 0; done < bytes; done += kMaxUpdate) {
        const VkDeviceSize n = bytes - done < kMaxUpdate ? bytes - done : kMaxUpdate;
        c.vk.vkCmdUpdateBuffer(cmd, b->weights.buffer, b->weights.offset + done, n, (const char*)weights + done);
    }
    barrier(c, cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
            VK_ACCESS_SHADER_READ_BIT);
    return PN_VK_OK;
}

}  // extern "C"
