// Private declarations of pneuma::vulkan, shared by its .cpp files.
#pragma once

#include "pn_volk.h"

#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <new>

#include "pneuma/vulkan.h"

namespace pneuma::vk {

// Must match shaders/blend.comp.
constexpr uint32_t kWorkgroup = 64;
constexpr uint32_t kNpcsPerInvocation = 4;
constexpr uint32_t kModeVertex = 0, kModeSlot = 1;
constexpr uint32_t kFlagRest = 1, kFlagNormals = 4;
constexpr uint32_t kBindingCount = 5;  // meta, bases, weights, out, rest
constexpr uint32_t kBlockSlots = PN_BLOCK_SLOTS;  // 32: slots per AoSoA block of the bases

struct PushConstants {
    uint32_t mode, flags, item_base, item_end;
    uint32_t basis_count, k, slot_begin, bases_base, run_count;
    uint32_t npc_count, w_base, w_stride;
    uint32_t out_base, out_stride, out_npc_stride;
    uint32_t rest_base, rest_stride;
    uint32_t meta_scales, meta_runs, meta_run_slot;
};
static_assert(sizeof(PushConstants) == 80, "push constants must stay within the 128-byte minimum");

// Host memory through the caller's VkAllocationCallbacks (or malloc). Objects are plain structs
// created with host_new and destroyed with host_delete; no exceptions, no RTTI.
void* host_alloc(const VkAllocationCallbacks* cb, size_t size);
void host_free(const VkAllocationCallbacks* cb, void* p);

template <class T>
T* host_new(const VkAllocationCallbacks* cb) {
    void* p = host_alloc(cb, sizeof(T));
    return p ? new (p) T{} : nullptr;
}
template <class T>
void host_delete(const VkAllocationCallbacks* cb, T* p) {
    if (!p) return;
    p->~T();
    host_free(cb, p);
}
// Zeroed arrays of trivially destructible T.
template <class T>
T* host_array(const VkAllocationCallbacks* cb, size_t n) {
    void* p = host_alloc(cb, sizeof(T) * (n ? n : 1));
    if (p) memset(p, 0, sizeof(T) * (n ? n : 1));
    return (T*)p;
}

}  // namespace pneuma::vk

struct pn_vk_context {
    VkAllocationCallbacks host{};  // copy of the caller's callbacks (valid when has_host)
    bool has_host = false;
    const VkAllocationCallbacks* host_cb() const { return has_host ? &host : nullptr; }
    pn_vk_allocator device_alloc{};  // the caller's, or the built-in one (user = this)
    bool builtin_alloc = true;

    VkInstance instance = VK_NULL_HANDLE;
    VkPhysicalDevice physical = VK_NULL_HANDLE;
    VkDevice device = VK_NULL_HANDLE;
    uint32_t queue_family = 0;
    VolkDeviceTable vk{};
    VkPhysicalDeviceMemoryProperties memory{};
    VkDeviceSize storage_range = 0;  // bytes a storage descriptor may cover
    VkDeviceSize offset_alignment = 4;
    uint32_t max_groups_x = 65535, max_groups_y = 65535;

    VkDescriptorSetLayout set_layout = VK_NULL_HANDLE;
    VkPipelineLayout pipeline_layout = VK_NULL_HANDLE;
    VkPipeline pipeline[2] = {VK_NULL_HANDLE, VK_NULL_HANDLE};  // [storage]: float32, int16
    VkResult last = VK_SUCCESS;

    // Records a failing VkResult; returns true on success.
    bool ok(VkResult r) {
        if (r != VK_SUCCESS) last = r;
        return r == VK_SUCCESS;
    }
};

namespace pneuma::vk {

// A chunk of whole 32-slot blocks of the bases, bound as one descriptor: slots
// [slot_begin, slot_end) (slot_end <= affected_count), and the vertices [vertex_begin,
// vertex_end) whose dense output it writes. The vertex ranges of the chunks partition
// [0, vertex_count): each holds the affected vertices of the chunk's slots and the unaffected
// vertices between them (runs are sorted, so slots increase with the vertex index).
struct Chunk {
    uint32_t slot_begin, slot_end;
    uint32_t vertex_begin, vertex_end;
    VkDeviceSize offset, range;  // descriptor (offset aligned down) into the bases buffer
    uint32_t bases_base;         // element index of (slot_begin, basis 0, x) inside the descriptor
};

}  // namespace pneuma::vk

struct pn_vk_model {
    pn_vk_context* ctx;
    uint32_t vertex_count, affected_count, padded_count, run_count, basis_count, storage;
    bool has_normals;
    uint32_t elem;  // bytes per stored value
    pn_vk_buffer meta{}, bases{}, normals{}, staging{};
    VkDeviceSize meta_bytes, bases_bytes;     // payload sizes (buffers are at least 16 bytes)
    uint32_t meta_scales, meta_runs, meta_run_slot;  // uint indices in meta
    bool upload_recorded = false;
    uint32_t chunk_count;
    pneuma::vk::Chunk* chunks;
};

struct pn_vk_batch {
    pn_vk_context* ctx;
    pn_vk_model* model;
    pn_vk_batch_desc desc;
    uint32_t weight_stride;
    pn_vk_buffer own_weights{};  // when the caller gave no weights buffer
    pn_vk_range weights;         // effective weights range
    uint32_t npc_chunk;          // NPCs per descriptor set
    uint32_t npc_chunks;
    // Per NPC chunk: float indices of element 0 inside the bound ranges.
    uint32_t* w_base;
    uint32_t* out_base;
    uint32_t rest_base;
    VkDescriptorPool pool = VK_NULL_HANDLE;
    VkDescriptorSet* sets;  // [npc chunk][basis chunk]
};

namespace pneuma::vk {

// Built-in device allocator (one VkDeviceMemory per buffer).
VkResult builtin_create_buffer(void* user, const VkBufferCreateInfo* info, pn_vk_memory memory, VkBuffer* buffer,
                               void** mapped, void** allocation);
void builtin_destroy_buffer(void* user, VkBuffer buffer, void* allocation);

// Descriptor offset aligned down to the device's storage offset alignment, the element index
// of `byte_offset` inside it, and a range covering `bytes` from there.
struct Binding {
    VkDeviceSize offset, range;
    uint32_t first_element;
};
Binding bind_range(const pn_vk_context& c, VkDeviceSize byte_offset, VkDeviceSize bytes, uint32_t elem_size,
                   VkDeviceSize buffer_end);

}  // namespace pneuma::vk
