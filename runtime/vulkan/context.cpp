// The Vulkan context: loading Vulkan at run time (volk), checking the device, the compute
// pipelines, host and device memory, and the caller-facing buffer helpers.
#include "internal.h"

#include <stdlib.h>

namespace {

// SPIR-V of shaders/blend.comp, compiled at build time (glslc -mfmt=c, validated by spirv-val).
const uint32_t kBlendF32[] =
#include "blend_f32.spv.inc"
    ;
const uint32_t kBlendI16[] =
#include "blend_i16.spv.inc"
    ;

constexpr size_t kHostAlignment = 16;

const char* const kMessages[PN_VK_ERROR_COUNT_] = {
    "ok",
    "a required pointer or handle was null",
    "an argument (count, stride, offset, K or flag) is out of range",
    "no Vulkan loader (libvulkan.so.1) could be loaded",
    "no Vulkan device that can run compute shaders was found",
    "a Vulkan call failed (see pn_vk_context_last_vk_result)",
    "the host allocator returned null",
    "the device lacks Vulkan 1.1, compute on the queue family, or 5 storage buffers per shader stage",
    "a buffer range is smaller than the size query says",
    "one NPC's output, the rest buffer or the model's run table exceeds the device's storage buffer range",
    "the model's upload was never recorded (call pn_vk_cmd_upload_model first)",
    "normal deltas requested from an asset baked without normals",
    "validation requested but VK_LAYER_KHRONOS_validation is not installed",
};

uint32_t find_memory_type(const VkPhysicalDeviceMemoryProperties& mp, uint32_t bits, VkMemoryPropertyFlags required,
                          VkMemoryPropertyFlags preferred) {
    for (int pass = 0; pass < 2; ++pass) {
        const VkMemoryPropertyFlags want = pass == 0 ? required | preferred : required;
        for (uint32_t i = 0; i < mp.memoryTypeCount; ++i)
            if ((bits & (1u << i)) && (mp.memoryTypes[i].propertyFlags & want) == want) return i;
    }
    return UINT32_MAX;
}

struct BuiltinAllocation {
    VkDeviceMemory memory;
};

}  // namespace

namespace pneuma::vk {

void* host_alloc(const VkAllocationCallbacks* cb, size_t size) {
    if (cb) return cb->pfnAllocation(cb->pUserData, size, kHostAlignment, VK_SYSTEM_ALLOCATION_SCOPE_OBJECT);
    return aligned_alloc(kHostAlignment, (size + kHostAlignment - 1) / kHostAlignment * kHostAlignment);
}

void host_free(const VkAllocationCallbacks* cb, void* p) {
    if (!p) return;
    if (cb)
        cb->pfnFree(cb->pUserData, p);
    else
        free(p);
}

VkResult builtin_create_buffer(void* user, const VkBufferCreateInfo* info, pn_vk_memory memory, VkBuffer* buffer,
                               void** mapped, void** allocation) {
    pn_vk_context& c = *(pn_vk_context*)user;
    *buffer = VK_NULL_HANDLE;
    *mapped = nullptr;
    *allocation = nullptr;
    VkResult r = c.vk.vkCreateBuffer(c.device, info, c.host_cb(), buffer);
    if (r != VK_SUCCESS) return r;
    VkMemoryRequirements req;
    c.vk.vkGetBufferMemoryRequirements(c.device, *buffer, &req);
    VkMemoryPropertyFlags required = 0, preferred = 0;
    switch (memory) {
        case PN_VK_MEMORY_DEVICE: preferred = VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT; break;
        case PN_VK_MEMORY_UPLOAD: required = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT; break;
        case PN_VK_MEMORY_READBACK:
            required = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
            preferred = VK_MEMORY_PROPERTY_HOST_CACHED_BIT;
            break;
    }
    const uint32_t type = find_memory_type(c.memory, req.memoryTypeBits, required, preferred);
    BuiltinAllocation* a = type == UINT32_MAX ? nullptr : host_new<BuiltinAllocation>(c.host_cb());
    if (!a) {
        c.vk.vkDestroyBuffer(c.device, *buffer, c.host_cb());
        *buffer = VK_NULL_HANDLE;
        return type == UINT32_MAX ? VK_ERROR_FEATURE_NOT_PRESENT : VK_ERROR_OUT_OF_HOST_MEMORY;
    }
    VkMemoryAllocateInfo ai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    ai.allocationSize = req.size;
    ai.memoryTypeIndex = type;
    r = c.vk.vkAllocateMemory(c.device, &ai, c.host_cb(), &a->memory);
    if (r == VK_SUCCESS) r = c.vk.vkBindBufferMemory(c.device, *buffer, a->memory, 0);
    if (r == VK_SUCCESS && memory != PN_VK_MEMORY_DEVICE) r = c.vk.vkMapMemory(c.device, a->memory, 0, VK_WHOLE_SIZE, 0, mapped);
    if (r != VK_SUCCESS) {
        if (a->memory) c.vk.vkFreeMemory(c.device, a->memory, c.host_cb());
        host_delete(c.host_cb(), a);
        c.vk.vkDestroyBuffer(c.device, *buffer, c.host_cb());
        *buffer = VK_NULL_HANDLE;
        *mapped = nullptr;
        return r;
    }
    *allocation = a;
    return VK_SUCCESS;
}

void builtin_destroy_buffer(void* user, VkBuffer buffer, void* allocation) {
    pn_vk_context& c = *(pn_vk_context*)user;
    c.vk.vkDestroyBuffer(c.device, buffer, c.host_cb());
    if (BuiltinAllocation* a = (BuiltinAllocation*)allocation) {
        c.vk.vkFreeMemory(c.device, a->memory, c.host_cb());  // unmaps implicitly
        host_delete(c.host_cb(), a);
    }
}

Binding bind_range(const pn_vk_context& c, VkDeviceSize byte_offset, VkDeviceSize bytes, uint32_t elem_size,
                   VkDeviceSize buffer_end) {
    const VkDeviceSize a = c.offset_alignment;
    Binding b;
    b.offset = byte_offset / a * a;
    b.first_element = (uint32_t)((byte_offset - b.offset) / elem_size);
    VkDeviceSize range = (byte_offset - b.offset) + bytes;
    range = (range + 3) / 4 * 4;
    if (range < 4) range = 4;  // an empty payload still needs a valid, non-empty descriptor
    if (b.offset + range > buffer_end) range = buffer_end - b.offset;
    b.range = range;
    return b;
}

}  // namespace pneuma::vk

using namespace pneuma::vk;

namespace {

void destroy_objects(pn_vk_context* c) {
    if (c->device && c->vk.vkDestroyPipeline) {
        for (VkPipeline p : c->pipeline)
            if (p) c->vk.vkDestroyPipeline(c->device, p, c->host_cb());
        if (c->pipeline_layout) c->vk.vkDestroyPipelineLayout(c->device, c->pipeline_layout, c->host_cb());
        if (c->set_layout) c->vk.vkDestroyDescriptorSetLayout(c->device, c->set_layout, c->host_cb());
    }
}

pn_vk_result create_pipelines(pn_vk_context* c, VkPipelineCache cache) {
    VkDescriptorSetLayoutBinding bindings[kBindingCount];
    for (uint32_t i = 0; i < kBindingCount; ++i) {
        bindings[i] = {};
        bindings[i].binding = i;
        bindings[i].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
        bindings[i].descriptorCount = 1;
        bindings[i].stageFlags = VK_SHADER_STAGE_COMPUTE_BIT;
    }
    VkDescriptorSetLayoutCreateInfo li{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
    li.bindingCount = kBindingCount;
    li.pBindings = bindings;
    if (!c->ok(c->vk.vkCreateDescriptorSetLayout(c->device, &li, c->host_cb(), &c->set_layout))) return PN_VK_ERROR_VULKAN_CALL;
    VkPushConstantRange pcr{VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(PushConstants)};
    VkPipelineLayoutCreateInfo pli{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
    pli.setLayoutCount = 1;
    pli.pSetLayouts = &c->set_layout;
    pli.pushConstantRangeCount = 1;
    pli.pPushConstantRanges = &pcr;
    if (!c->ok(c->vk.vkCreatePipelineLayout(c->device, &pli, c->host_cb(), &c->pipeline_layout)))
        return PN_VK_ERROR_VULKAN_CALL;
    const uint32_t* code[2] = {kBlendF32, kBlendI16};
    const size_t size[2] = {sizeof(kBlendF32), sizeof(kBlendI16)};
    for (int i = 0; i < 2; ++i) {
        VkShaderModuleCreateInfo mi{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
        mi.codeSize = size[i];
        mi.pCode = code[i];
        VkShaderModule module = VK_NULL_HANDLE;
        if (!c->ok(c->vk.vkCreateShaderModule(c->device, &mi, c->host_cb(), &module))) return PN_VK_ERROR_VULKAN_CALL;
        VkComputePipelineCreateInfo pi{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
        pi.stage.sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
        pi.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
        pi.stage.module = module;
        pi.stage.pName = "main";
        pi.layout = c->pipeline_layout;
        const bool ok = c->ok(c->vk.vkCreateComputePipelines(c->device, cache, 1, &pi, c->host_cb(), &c->pipeline[i]));
        c->vk.vkDestroyShaderModule(c->device, module, c->host_cb());
        if (!ok) return PN_VK_ERROR_VULKAN_CALL;
    }
    return PN_VK_OK;
}

}  // namespace

extern "C" {

const char* pn_vk_result_message(pn_vk_result r) {
    if ((unsigned)r >= (unsigned)PN_VK_ERROR_COUNT_) return "unknown pn_vk_result";
    return kMessages[r];
}

pn_vk_result pn_vk_context_create(const pn_vk_context_desc* desc, pn_vk_context** out) {
    if (!out) return PN_VK_ERROR_NULL_ARGUMENT;
    *out = nullptr;
    if (!desc || !desc->instance || !desc->physical_device || !desc->device) return PN_VK_ERROR_NULL_ARGUMENT;
    if (desc->max_storage_range != 0 && desc->max_storage_range < 256) return PN_VK_ERROR_INVALID_ARGUMENT;
    const pn_vk_allocator* da = desc->device_allocator;
    if (da && (!da->create_buffer || !da->destroy_buffer)) return PN_VK_ERROR_NULL_ARGUMENT;

    // Loader entry point: the engine's, or the system loader opened at run time.
    if (desc->get_instance_proc_addr)
        volkInitializeCustom(desc->get_instance_proc_addr);
    else if (volkInitialize() != VK_SUCCESS)
        return PN_VK_ERROR_NO_VULKAN;
    volkLoadInstanceOnly(desc->instance);
    if (!vkGetPhysicalDeviceProperties || !vkGetDeviceProcAddr || !vkGetPhysicalDeviceQueueFamilyProperties)
        return PN_VK_ERROR_NO_VULKAN;

    VkPhysicalDeviceProperties props;
    vkGetPhysicalDeviceProperties(desc->physical_device, &props);
    if (props.apiVersion < VK_API_VERSION_1_1 || props.limits.maxPerStageDescriptorStorageBuffers < kBindingCount ||
        props.limits.maxPushConstantsSize < sizeof(PushConstants))
        return PN_VK_ERROR_UNSUPPORTED_DEVICE;
    uint32_t families = 0;
    vkGetPhysicalDeviceQueueFamilyProperties(desc->physical_device, &families, nullptr);
    VkQueueFamilyProperties fam[64];
    if (families > 64) families = 64;
    vkGetPhysicalDeviceQueueFamilyProperties(desc->physical_device, &families, fam);
    if (desc->queue_family >= families || !(fam[desc->queue_family].queueFlags & VK_QUEUE_COMPUTE_BIT))
        return PN_VK_ERROR_UNSUPPORTED_DEVICE;

    pn_vk_context* c = host_new<pn_vk_context>(desc->host_allocator);
    if (!c) return PN_VK_ERROR_OUT_OF_HOST_MEMORY;
    if (desc->host_allocator) {
        c->host = *desc->host_allocator;
        c->has_host = true;
    }
    c->instance = desc->instance;
    c->physical = desc->physical_device;
    c->device = desc->device;
    c->queue_family = desc->queue_family;
    vkGetPhysicalDeviceMemoryProperties(c->physical, &c->memory);
    c->storage_range = props.limits.maxStorageBufferRange;
    if (desc->max_storage_range && desc->max_storage_range < c->storage_range) c->storage_range = desc->max_storage_range;
    c->storage_range &= ~(VkDeviceSize)3;
    c->offset_alignment = props.limits.minStorageBufferOffsetAlignment < 4 ? 4 : props.limits.minStorageBufferOffsetAlignment;
    c->max_groups_x = props.limits.maxComputeWorkGroupCount[0];
    c->max_groups_y = props.limits.maxComputeWorkGroupCount[1];
    if (da) {
        c->device_alloc = *da;
        c->builtin_alloc = false;
    } else {
        c->device_alloc = {c, &builtin_create_buffer, &builtin_destroy_buffer};
    }
    volkLoadDeviceTable(&c->vk, c->device);
    if (!c->vk.vkCmdDispatch || !c->vk.vkCreateComputePipelines) {
        host_delete(desc->host_allocator, c);
        return PN_VK_ERROR_NO_VULKAN;
    }
    const pn_vk_result r = create_pipelines(c, desc->pipeline_cache);
    if (r != PN_VK_OK) {
        destroy_objects(c);
        host_delete(desc->host_allocator, c);
        return r;
    }
    *out = c;
    return PN_VK_OK;
}

void pn_vk_context_destroy(pn_vk_context* ctx) {
    if (!ctx) return;
    destroy_objects(ctx);
    const VkAllocationCallbacks host = ctx->host;
    const bool has_host = ctx->has_host;
    host_delete(has_host ? &host : nullptr, ctx);
}

VkResult pn_vk_context_last_vk_result(const pn_vk_context* ctx) { return ctx ? ctx->last : VK_ERROR_UNKNOWN; }

VkDeviceSize pn_vk_context_storage_range(const pn_vk_context* ctx) { return ctx ? ctx->storage_range : 0; }

pn_vk_result pn_vk_buffer_create(pn_vk_context* ctx, VkDeviceSize size, VkBufferUsageFlags usage, pn_vk_memory memory,
                                 pn_vk_buffer* out) {
    if (!out) return PN_VK_ERROR_NULL_ARGUMENT;
    *out = {};
    if (!ctx) return PN_VK_ERROR_NULL_ARGUMENT;
    if (size == 0 || (unsigned)memory > PN_VK_MEMORY_READBACK) return PN_VK_ERROR_INVALID_ARGUMENT;
    VkBufferCreateInfo bi{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
    bi.size = size;
    bi.usage = usage | VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
    bi.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
    const VkResult r =
        ctx->device_alloc.create_buffer(ctx->device_alloc.user, &bi, memory, &out->buffer, &out->mapped, &out->allocation);
    if (!ctx->ok(r)) {
        *out = {};
        return r == VK_ERROR_OUT_OF_HOST_MEMORY ? PN_VK_ERROR_OUT_OF_HOST_MEMORY : PN_VK_ERROR_VULKAN_CALL;
    }
    if (memory != PN_VK_MEMORY_DEVICE && !out->mapped) {  // the allocator broke its contract
        ctx->device_alloc.destroy_buffer(ctx->device_alloc.user, out->buffer, out->allocation);
        *out = {};
        ctx->last = VK_ERROR_MEMORY_MAP_FAILED;
        return PN_VK_ERROR_VULKAN_CALL;
    }
    out->size = size;
    return PN_VK_OK;
}

void pn_vk_buffer_destroy(pn_vk_context* ctx, pn_vk_buffer* buf) {
    if (!ctx || !buf || !buf->buffer) return;
    ctx->device_alloc.destroy_buffer(ctx->device_alloc.user, buf->buffer, buf->allocation);
    *buf = {};
}

}  // extern "C"
