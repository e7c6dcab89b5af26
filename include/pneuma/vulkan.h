/* Pneuma Vulkan evaluator: the GPU path for baked breathing (target pneuma::vulkan).
 *
 * Evaluates the same .pnb bases as pn_evaluate / pn_evaluate_sparse / pn_evaluate_batch in a
 * compute shader, for one or many NPCs per dispatch. The SDK never owns the device: the engine
 * passes its VkInstance, VkPhysicalDevice, VkDevice and queue family, the SDK records into the
 * engine's command buffers and writes into the engine's buffers. Device memory for the SDK's
 * own buffers (static bases, optional weight buffers) comes from the engine's allocator
 * callbacks, or from a built-in one; host memory from VkAllocationCallbacks, or malloc.
 *
 * Vulkan is loaded at run time (volk): linking pneuma::vulkan adds no link-time dependency
 * on libvulkan, so an engine build without Vulkan still links the rest of Pneuma.
 *
 * Objects, from long-lived to per-frame:
 *   pn_vk_context  one per VkDevice: loaded functions, pipelines, device limits.
 *   pn_vk_model    one per baked asset: its bases uploaded once (pn_vk_cmd_upload_model).
 *   pn_vk_batch    a model bound to the buffers one evaluation reads and writes (weights,
 *                  output, optional rest positions). Make one per frame in flight when the
 *                  engine rotates output buffers. Created once; descriptors never change.
 *   pn_vk_cmd_evaluate  per frame: records barriers and dispatches; allocates nothing.
 * Per frame only the per-NPC weights change (write them through pn_vk_batch_weights or
 * pn_vk_cmd_write_weights). Weights come from pn_weights on the CPU (see docs/vulkan.md for
 * why), so any weight source (clips, collapse, artist overrides) works unchanged.
 *
 * Include your Vulkan header (vulkan.h with or without VK_NO_PROTOTYPES, or volk.h) before
 * this one when you use one; otherwise this header includes <vulkan/vulkan_core.h> for the
 * types. The instance must be created with apiVersion >= 1.1 (the shaders are SPIR-V 1.3).
 * Thread safety: objects are externally synchronized, like Vulkan objects; context creation
 * sets volk's global loader pointers and must not race with another context's creation. */
#ifndef PNEUMA_VULKAN_H
#define PNEUMA_VULKAN_H

#if !defined(VULKAN_H_) && !defined(VULKAN_CORE_H_)
#include <vulkan/vulkan_core.h>
#endif

#include "pneuma/pneuma.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum pn_vk_result {
    PN_VK_OK = 0,
    PN_VK_ERROR_NULL_ARGUMENT,      /* a required pointer or handle was null */
    PN_VK_ERROR_INVALID_ARGUMENT,   /* a count, stride, offset, K or flag is out of range */
    PN_VK_ERROR_NO_VULKAN,          /* no Vulkan loader (libvulkan.so.1) could be loaded */
    PN_VK_ERROR_NO_DEVICE,          /* the loader found no device that can run compute (standalone helper) */
    PN_VK_ERROR_VULKAN_CALL,        /* a Vulkan call failed: pn_vk_context_last_vk_result says which code */
    PN_VK_ERROR_OUT_OF_HOST_MEMORY, /* the host allocator returned null */
    PN_VK_ERROR_UNSUPPORTED_DEVICE, /* the device lacks Vulkan 1.1, compute on this queue family or 5 storage buffers per stage */
    PN_VK_ERROR_BUFFER_TOO_SMALL,   /* a caller buffer range is smaller than the size query says */
    PN_VK_ERROR_TOO_LARGE,          /* one NPC's output, the rest buffer or the model's run table exceeds the storage range */
    PN_VK_ERROR_NOT_UPLOADED,       /* the model's upload was never recorded (pn_vk_cmd_upload_model) */
    PN_VK_ERROR_NO_NORMALS,         /* normal deltas requested from an asset baked without normals */
    PN_VK_ERROR_LAYER_MISSING,      /* validation requested but VK_LAYER_KHRONOS_validation is not installed */
    PN_VK_ERROR_COUNT_
} pn_vk_result;

/* A static, human-readable message for every code; never null. */
const char* pn_vk_result_message(pn_vk_result r);

typedef struct pn_vk_context pn_vk_context;
typedef struct pn_vk_model pn_vk_model;
typedef struct pn_vk_batch pn_vk_batch;

/* ---- Device memory ---------------------------------------------------------------------- */

typedef enum pn_vk_memory {
    PN_VK_MEMORY_DEVICE = 0,  /* device-local, never mapped (bases, outputs the GPU consumes) */
    PN_VK_MEMORY_UPLOAD = 1,  /* host-visible + host-coherent, mapped, written by the CPU (staging, weights) */
    PN_VK_MEMORY_READBACK = 2 /* host-visible + host-coherent (cached when available), mapped, read by the CPU */
} pn_vk_memory;

/* Engine allocator hooks (VMA or the engine's own). create_buffer creates a VkBuffer from
 * `info`, binds memory of kind `memory`, and for UPLOAD/READBACK returns a persistent mapping
 * of host-coherent memory in *mapped. *allocation is any handle the engine wants back in
 * destroy_buffer. Return VK_SUCCESS or the failing VkResult. */
typedef struct pn_vk_allocator {
    void* user;
    VkResult (*create_buffer)(void* user, const VkBufferCreateInfo* info, pn_vk_memory memory, VkBuffer* buffer,
                              void** mapped, void** allocation);
    void (*destroy_buffer)(void* user, VkBuffer buffer, void* allocation);
} pn_vk_allocator;

/* A buffer created through the context's allocator (pn_vk_buffer_create). */
typedef struct pn_vk_buffer {
    VkBuffer buffer;
    VkDeviceSize size;
    void* mapped;     /* non-null for UPLOAD and READBACK */
    void* allocation; /* the allocator's handle */
} pn_vk_buffer;

/* A range of a caller buffer: `size` bytes from `offset`. The buffer needs
 * VK_BUFFER_USAGE_STORAGE_BUFFER_BIT (plus TRANSFER_DST for pn_vk_cmd_write_weights).
 * offset must be a multiple of 4; the SDK handles minStorageBufferOffsetAlignment itself. */
typedef struct pn_vk_range {
    VkBuffer buffer;
    VkDeviceSize offset;
    VkDeviceSize size;
} pn_vk_range;

/* ---- Context ---------------------------------------------------------------------------- */

typedef struct pn_vk_context_desc {
    VkInstance instance;           /* created with apiVersion >= 1.1 */
    VkPhysicalDevice physical_device;
    VkDevice device;
    uint32_t queue_family;         /* family (compute-capable) of the queues that run the recorded commands */
    /* The loader entry point the engine uses; null loads the system loader (libvulkan.so.1). */
    PFN_vkGetInstanceProcAddr get_instance_proc_addr;
    const VkAllocationCallbacks* host_allocator; /* SDK host memory and Vulkan objects; null = malloc */
    const pn_vk_allocator* device_allocator;     /* null = built-in: one VkDeviceMemory per buffer */
    VkPipelineCache pipeline_cache;              /* optional */
    /* 0 = the device's maxStorageBufferRange. A smaller value (>= 256) makes the SDK bind in
       smaller chunks, as on a device with that limit (tests). */
    VkDeviceSize max_storage_range;
} pn_vk_context_desc;

/* Loads Vulkan functions, checks the device (Vulkan 1.1, compute on queue_family, 5 storage
 * buffers per stage) and creates the compute pipelines. The device must outlive the context. */
pn_vk_result pn_vk_context_create(const pn_vk_context_desc* desc, pn_vk_context** out);
/* Destroys pipelines and layouts (not the device). Destroy models and batches first. Null is a no-op. */
void pn_vk_context_destroy(pn_vk_context* ctx);
/* The VkResult of the last failing Vulkan call made through this context (VK_SUCCESS if none). */
VkResult pn_vk_context_last_vk_result(const pn_vk_context* ctx);
/* The storage range the context binds within (device limit or the desc override), bytes. */
VkDeviceSize pn_vk_context_storage_range(const pn_vk_context* ctx);

/* Creates a buffer of `size` bytes (> 0) through the context's allocator; usage is or'ed with
 * STORAGE_BUFFER | TRANSFER_SRC | TRANSFER_DST. Convenience for outputs and weights. */
pn_vk_result pn_vk_buffer_create(pn_vk_context* ctx, VkDeviceSize size, VkBufferUsageFlags usage, pn_vk_memory memory,
                                 pn_vk_buffer* out);
/* Destroys a buffer from pn_vk_buffer_create and zeroes *buf. Null or empty is a no-op. */
void pn_vk_buffer_destroy(pn_vk_context* ctx, pn_vk_buffer* buf);

/* ---- Model: the static bases on the GPU ----------------------------------------------- */

/* Creates the model's device buffers (bases, normal bases, basis scales and the vertex runs,
 * in the .pnb layout: docs/format.md "Vulkan buffers") and fills a staging buffer. The pn_baked
 * bytes may be freed afterwards: the model keeps only counts. Allocates host memory. */
pn_vk_result pn_vk_model_create(pn_vk_context* ctx, const pn_baked* baked, pn_vk_model** out);
/* Records the one-time upload: staging -> device copies and a barrier that makes them visible to
 * compute shader reads. Record it before (or in the same command buffer as) the first evaluation. */
pn_vk_result pn_vk_cmd_upload_model(pn_vk_model* model, VkCommandBuffer cmd);
/* Frees the staging buffer. Call once the upload's command buffer has completed. */
void pn_vk_model_release_staging(pn_vk_model* model);
/* Destroys the model (its buffers must no longer be in use). Null is a no-op. */
void pn_vk_model_destroy(pn_vk_model* model);
/* Chunks (of whole 32-slot blocks) the bases are bound in: 1 unless the bases exceed the storage range. */
uint32_t pn_vk_model_chunk_count(const pn_vk_model* model);
/* Device bytes the model holds (bases, normal bases and tables; staging not included). */
VkDeviceSize pn_vk_model_device_bytes(const pn_vk_model* model);

/* ---- Batch: one evaluation's buffers ---------------------------------------------------- */

typedef enum pn_vk_output {
    PN_VK_OUTPUT_DENSE = 0, /* vertex_count float3 per NPC: rest + delta (rest given) or delta (0 where unaffected) */
    PN_VK_OUTPUT_SPARSE = 1 /* affected_count float3 per NPC, in slot order (pn_baked_affected_indices) */
} pn_vk_output;

typedef enum pn_vk_batch_flags {
    PN_VK_BATCH_DEFAULT = 0,
    PN_VK_BATCH_NORMALS = 1 /* evaluate the normal delta bases (PN_EVAL_NORMALS) instead of positions */
} pn_vk_batch_flags;

typedef struct pn_vk_batch_desc {
    pn_vk_model* model;
    uint32_t max_npcs;      /* NPCs per evaluation, >= 1 */
    uint32_t output;        /* pn_vk_output */
    uint32_t flags;         /* pn_vk_batch_flags */
    /* Weights: NPC n's weights are the floats at weights.offset + 4 * n * weight_stride (first
       k used). weight_stride in floats, >= basis_count; 0 = basis_count. A null weights.buffer
       makes the batch own a mapped UPLOAD buffer: write it through pn_vk_batch_weights. */
    pn_vk_range weights;
    uint32_t weight_stride;
    /* Output: element i (vertex or slot) of NPC n is 3 floats at
       out.offset + n * out_npc_stride + i * out_stride bytes (both multiples of 4, out_stride
       >= 12; out_npc_stride >= the per-NPC extent when max_npcs > 1). Size query:
       pn_vk_batch_output_bytes. An interleaved vertex buffer works: point offset at the
       attribute and give the vertex size as out_stride. */
    pn_vk_range out;
    VkDeviceSize out_stride;
    VkDeviceSize out_npc_stride;
    /* Optional rest attribute (DENSE only), shared by all NPCs: vertex_count float3 at
       rest.offset + v * rest_stride. When set, out = rest + delta for every vertex. */
    pn_vk_range rest;
    VkDeviceSize rest_stride;
} pn_vk_batch_desc;

/* Bytes an output range needs for `npcs` NPCs with these strides (0 when npcs is 0). */
VkDeviceSize pn_vk_batch_output_bytes(const pn_vk_model* model, uint32_t output, uint32_t npcs, VkDeviceSize out_stride,
                                      VkDeviceSize out_npc_stride);

/* Validates the ranges and creates the descriptor sets (one per NPC chunk x block chunk; one
 * in total unless a range exceeds the storage limit). Allocates host memory. */
pn_vk_result pn_vk_batch_create(pn_vk_context* ctx, const pn_vk_batch_desc* desc, pn_vk_batch** out);
/* Destroys the batch (not the caller's buffers), once no submitted command uses it. Null is a no-op. */
void pn_vk_batch_destroy(pn_vk_batch* batch);
/* The mapped weights (max_npcs x weight_stride floats) when the batch owns its weight buffer;
 * null when the caller passed one. Write before submitting the evaluation that reads them. */
float* pn_vk_batch_weights(pn_vk_batch* batch);
/* Descriptor sets the batch uses (NPC chunks x block chunks). */
uint32_t pn_vk_batch_set_count(const pn_vk_batch* batch);

/* Synchronization around an evaluation, as a global memory barrier each side.
 * before: how the output (and any GPU-written weights or rest) was last used in this queue,
 *   e.g. VERTEX_INPUT / VERTEX_ATTRIBUTE_READ for last frame's draw; 0 = nothing to wait for.
 * after: how the output is used next, e.g. VERTEX_INPUT / VERTEX_ATTRIBUTE_READ, TRANSFER /
 *   TRANSFER_READ or HOST / HOST_READ; 0 = ALL_COMMANDS / MEMORY_READ (always correct). */
typedef struct pn_vk_sync {
    VkPipelineStageFlags before_stages;
    VkAccessFlags before_access;
    VkPipelineStageFlags after_stages;
    VkAccessFlags after_access;
} pn_vk_sync;

/* Per frame. Records the evaluation of the first `npc_count` NPCs (<= max_npcs) with the first
 * k bases (k <= basis_count: level of detail) into `cmd` (recording, outside a render pass):
 * the before barrier, one dispatch per chunk (chunks write disjoint outputs: no barrier between
 * them), the after barrier. Binds its own compute pipeline, descriptor set 0 and push
 * constants: rebind yours afterwards. Allocates nothing. npc_count 0 records nothing. */
pn_vk_result pn_vk_cmd_evaluate(pn_vk_batch* batch, VkCommandBuffer cmd, uint32_t npc_count, uint32_t k,
                                const pn_vk_sync* sync /* null = defaults */);

/* Per frame, for a device-local weights buffer: records vkCmdUpdateBuffer of npc_count x
 * weight_stride floats from `weights` (copied into the command buffer now) with barriers
 * (earlier compute reads -> transfer write -> compute reads). The weights range needs
 * TRANSFER_DST usage. Allocates nothing. */
pn_vk_result pn_vk_cmd_write_weights(pn_vk_batch* batch, VkCommandBuffer cmd, const float* weights, uint32_t npc_count);

/* ---- Standalone device: for tools, tests, samples and benchmarks only ------------------- */
/* An engine passes its own device to pn_vk_context_create; this helper creates an instance,
 * picks a physical device (PNEUMA_VK_DEVICE=index overrides; else discrete > integrated >
 * virtual > CPU), creates a device with one compute queue, a command buffer and a fence. */

typedef struct pn_vk_standalone pn_vk_standalone;

typedef struct pn_vk_standalone_desc {
    int enable_validation; /* enable VK_LAYER_KHRONOS_validation with synchronization validation */
    /* Optional debug messenger (VK_EXT_debug_utils, when the loader offers it): receives every
       message of severity warning or error from layers and the loader. */
    PFN_vkDebugUtilsMessengerCallbackEXT debug_callback;
    void* debug_user;
} pn_vk_standalone_desc;

/* Creates the instance and device. PN_VK_ERROR_NO_VULKAN when there is no loader,
 * PN_VK_ERROR_NO_DEVICE when there is no usable device: callers skip on those two. */
pn_vk_result pn_vk_standalone_create(const pn_vk_standalone_desc* desc, pn_vk_standalone** out);
void pn_vk_standalone_destroy(pn_vk_standalone* sa);
/* Fills the instance/device/queue family fields of a context desc (others zeroed). */
void pn_vk_standalone_context_desc(const pn_vk_standalone* sa, pn_vk_context_desc* out);
/* The physical device's name (e.g. "llvmpipe (LLVM 15.0.6, 256 bits)"). */
const char* pn_vk_standalone_device_name(const pn_vk_standalone* sa);
/* Resets and begins the helper's command buffer, wrapped in GPU timestamps when supported. */
VkCommandBuffer pn_vk_standalone_begin(pn_vk_standalone* sa);
/* Ends, submits and waits for the command buffer. *gpu_ns (optional) receives the GPU time
 * between the timestamps, or 0 when the queue has no timestamps. */
pn_vk_result pn_vk_standalone_submit_wait(pn_vk_standalone* sa, uint64_t* gpu_ns);

#ifdef __cplusplus
}
#endif

#endif /* PNEUMA_VULKAN_H */
