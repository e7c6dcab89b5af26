// A self-made instance and device for tools, tests, samples and benchmarks. An engine never
// needs this: it passes its own device to pn_vk_context_create.
#include "internal.h"

#include <stdlib.h>

using namespace pneuma::vk;

struct pn_vk_standalone {
    VkInstance instance = VK_NULL_HANDLE;
    VkDebugUtilsMessengerEXT messenger = VK_NULL_HANDLE;
    VkPhysicalDevice physical = VK_NULL_HANDLE;
    VkDevice device = VK_NULL_HANDLE;
    uint32_t queue_family = 0;
    VkQueue queue = VK_NULL_HANDLE;
    VolkDeviceTable vk{};
    VkCommandPool pool = VK_NULL_HANDLE;
    VkCommandBuffer cmd = VK_NULL_HANDLE;
    VkFence fence = VK_NULL_HANDLE;
    VkQueryPool timestamps = VK_NULL_HANDLE;
    double timestamp_ns = 0;  // nanoseconds per tick
    uint64_t timestamp_mask = 0;
    char name[VK_MAX_PHYSICAL_DEVICE_NAME_SIZE] = {};
};

namespace {

constexpr const char* kValidationLayer = "VK_LAYER_KHRONOS_validation";

bool has_extension(const char* layer, const char* name) {
    uint32_t n = 0;
    if (vkEnumerateInstanceExtensionProperties(layer, &n, nullptr) != VK_SUCCESS || n == 0) return false;
    VkExtensionProperties* props = host_array<VkExtensionProperties>(nullptr, n);
    if (!props) return false;
    bool found = false;
    if (vkEnumerateInstanceExtensionProperties(layer, &n, props) == VK_SUCCESS)
        for (uint32_t i = 0; i < n && !found; ++i) found = strcmp(props[i].extensionName, name) == 0;
    host_free(nullptr, props);
    return found;
}

bool has_layer(const char* name) {
    uint32_t n = 0;
    if (vkEnumerateInstanceLayerProperties(&n, nullptr) != VK_SUCCESS || n == 0) return false;
    VkLayerProperties* props = host_array<VkLayerProperties>(nullptr, n);
    if (!props) return false;
    bool found = false;
    if (vkEnumerateInstanceLayerProperties(&n, props) == VK_SUCCESS)
        for (uint32_t i = 0; i < n && !found; ++i) found = strcmp(props[i].layerName, name) == 0;
    host_free(nullptr, props);
    return found;
}

int type_rank(VkPhysicalDeviceType t) {
    switch (t) {
        case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return 0;
        case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return 1;
        case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return 2;
        case VK_PHYSICAL_DEVICE_TYPE_CPU: return 3;
        default: return 4;
    }
}

// A compute-capable queue family of `pd`, preferring graphics+compute (family 0 on most drivers), or UINT32_MAX.
uint32_t compute_family(VkPhysicalDevice pd) {
    uint32_t n = 0;
    vkGetPhysicalDeviceQueueFamilyProperties(pd, &n, nullptr);
    VkQueueFamilyProperties fam[64];
    if (n > 64) n = 64;
    vkGetPhysicalDeviceQueueFamilyProperties(pd, &n, fam);
    for (uint32_t i = 0; i < n; ++i)
        if (fam[i].queueFlags & VK_QUEUE_COMPUTE_BIT) return i;
    return UINT32_MAX;
}

void destroy(pn_vk_standalone* s) {
    if (s->device) {
        s->vk.vkDeviceWaitIdle(s->device);
        if (s->timestamps) s->vk.vkDestroyQueryPool(s->device, s->timestamps, nullptr);
        if (s->fence) s->vk.vkDestroyFence(s->device, s->fence, nullptr);
        if (s->pool) s->vk.vkDestroyCommandPool(s->device, s->pool, nullptr);
        s->vk.vkDestroyDevice(s->device, nullptr);
    }
    if (s->messenger) vkDestroyDebugUtilsMessengerEXT(s->instance, s->messenger, nullptr);
    if (s->instance) vkDestroyInstance(s->instance, nullptr);
    host_delete(nullptr, s);
}

pn_vk_result create(const pn_vk_standalone_desc& d, pn_vk_standalone* s) {
    if (volkInitialize() != VK_SUCCESS) return PN_VK_ERROR_NO_VULKAN;
    if (volkGetInstanceVersion() < VK_API_VERSION_1_1) return PN_VK_ERROR_NO_DEVICE;

    const char* layers[1];
    uint32_t layer_count = 0;
    const char* exts[2];
    uint32_t ext_count = 0;
    bool features = false;
    if (d.enable_validation) {
        if (!has_layer(kValidationLayer)) return PN_VK_ERROR_LAYER_MISSING;
        layers[layer_count++] = kValidationLayer;
        if (has_extension(kValidationLayer, VK_EXT_VALIDATION_FEATURES_EXTENSION_NAME)) {
            exts[ext_count++] = VK_EXT_VALIDATION_FEATURES_EXTENSION_NAME;
            features = true;
        }
    }
    const bool debug = d.debug_callback && (has_extension(nullptr, VK_EXT_DEBUG_UTILS_EXTENSION_NAME) ||
                                            (d.enable_validation && has_extension(kValidationLayer, VK_EXT_DEBUG_UTILS_EXTENSION_NAME)));
    if (debug) exts[ext_count++] = VK_EXT_DEBUG_UTILS_EXTENSION_NAME;

    VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
    app.pApplicationName = "pneuma";
    app.pEngineName = "pneuma";
    app.apiVersion = VK_API_VERSION_1_1;
    VkDebugUtilsMessengerCreateInfoEXT mi{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
    mi.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
    mi.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                     VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
    mi.pfnUserCallback = d.debug_callback;
    mi.pUserData = d.debug_user;
    const VkValidationFeatureEnableEXT enables[] = {VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT};
    VkValidationFeaturesEXT vf{VK_STRUCTURE_TYPE_VALIDATION_FEATURES_EXT};
    vf.enabledValidationFeatureCount = 1;
    vf.pEnabledValidationFeatures = enables;
    VkInstanceCreateInfo ii{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
    ii.pApplicationInfo = &app;
    ii.enabledLayerCount = layer_count;
    ii.ppEnabledLayerNames = layers;
    ii.enabledExtensionCount = ext_count;
    ii.ppEnabledExtensionNames = exts;
    // Messages during vkCreateInstance go to the chained messenger; synchronization validation
    // rides on the same chain.
    const void** tail = &ii.pNext;
    if (debug) {
        *tail = &mi;
        tail = &mi.pNext;
    }
    if (features) *tail = &vf;
    VkResult r = vkCreateInstance(&ii, nullptr, &s->instance);
    if (r == VK_ERROR_INCOMPATIBLE_DRIVER) return PN_VK_ERROR_NO_DEVICE;  // no ICD at all
    if (r == VK_ERROR_LAYER_NOT_PRESENT) return PN_VK_ERROR_LAYER_MISSING;
    if (r != VK_SUCCESS) return PN_VK_ERROR_VULKAN_CALL;
    volkLoadInstanceOnly(s->instance);
    if (debug) {
        mi.pNext = nullptr;
        if (vkCreateDebugUtilsMessengerEXT(s->instance, &mi, nullptr, &s->messenger) != VK_SUCCESS) return PN_VK_ERROR_VULKAN_CALL;
    }

    uint32_t n = 0;
    if (vkEnumeratePhysicalDevices(s->instance, &n, nullptr) != VK_SUCCESS || n == 0) return PN_VK_ERROR_NO_DEVICE;
    VkPhysicalDevice devs[16];
    if (n > 16) n = 16;
    if (vkEnumeratePhysicalDevices(s->instance, &n, devs) < 0) return PN_VK_ERROR_NO_DEVICE;
    const char* pick = getenv("PNEUMA_VK_DEVICE");
    int best = -1, best_rank = 99;
    for (uint32_t i = 0; i < n; ++i) {
        VkPhysicalDeviceProperties p;
        vkGetPhysicalDeviceProperties(devs[i], &p);
        if (p.apiVersion < VK_API_VERSION_1_1 || compute_family(devs[i]) == UINT32_MAX) continue;
        const int rank = pick && *pick ? (atoi(pick) == (int)i ? 0 : 50) : type_rank(p.deviceType);
        if (rank < best_rank) best = (int)i, best_rank = rank;
    }
    if (best < 0) return PN_VK_ERROR_NO_DEVICE;
    s->physical = devs[best];
    s->queue_family = compute_family(s->physical);
    VkPhysicalDeviceProperties props;
    vkGetPhysicalDeviceProperties(s->physical, &props);
    memcpy(s->name, props.deviceName, sizeof(s->name));
    s->name[sizeof(s->name) - 1] = 0;

    const float priority = 1.f;
    VkDeviceQueueCreateInfo qi{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
    qi.queueFamilyIndex = s->queue_family;
    qi.queueCount = 1;
    qi.pQueuePriorities = &priority;
    VkDeviceCreateInfo di{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
    di.queueCreateInfoCount = 1;
    di.pQueueCreateInfos = &qi;
    if (vkCreateDevice(s->physical, &di, nullptr, &s->device) != VK_SUCCESS) return PN_VK_ERROR_VULKAN_CALL;
    volkLoadDeviceTable(&s->vk, s->device);
    s->vk.vkGetDeviceQueue(s->device, s->queue_family, 0, &s->queue);

    VkCommandPoolCreateInfo pi{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
    pi.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
    pi.queueFamilyIndex = s->queue_family;
    if (s->vk.vkCreateCommandPool(s->device, &pi, nullptr, &s->pool) != VK_SUCCESS) return PN_VK_ERROR_VULKAN_CALL;
    VkCommandBufferAllocateInfo ai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    ai.commandPool = s->pool;
    ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    ai.commandBufferCount = 1;
    if (s->vk.vkAllocateCommandBuffers(s->device, &ai, &s->cmd) != VK_SUCCESS) return PN_VK_ERROR_VULKAN_CALL;
    VkFenceCreateInfo fi{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    if (s->vk.vkCreateFence(s->device, &fi, nullptr, &s->fence) != VK_SUCCESS) return PN_VK_ERROR_VULKAN_CALL;

    uint32_t fn = 0;
    vkGetPhysicalDeviceQueueFamilyProperties(s->physical, &fn, nullptr);
    VkQueueFamilyProperties fam[64];
    if (fn > 64) fn = 64;
    vkGetPhysicalDeviceQueueFamilyProperties(s->physical, &fn, fam);
    const uint32_t bits = fam[s->queue_family].timestampValidBits;
    if (bits && props.limits.timestampPeriod > 0) {
        VkQueryPoolCreateInfo qpi{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
        qpi.queryType = VK_QUERY_TYPE_TIMESTAMP;
        qpi.queryCount = 2;
        if (s->vk.vkCreateQueryPool(s->device, &qpi, nullptr, &s->timestamps) == VK_SUCCESS) {
            s->timestamp_ns = props.limits.timestampPeriod;
            s->timestamp_mask = bits >= 64 ? ~0ull : ((1ull << bits) - 1);
        }
    }
    return PN_VK_OK;
}

}  // namespace

extern "C" {

pn_vk_result pn_vk_standalone_create(const pn_vk_standalone_desc* desc, pn_vk_standalone** out) {
    if (!out) return PN_VK_ERROR_NULL_ARGUMENT;
    *out = nullptr;
    const pn_vk_standalone_desc none{};
    pn_vk_standalone* s = host_new<pn_vk_standalone>(nullptr);
    if (!s) return PN_VK_ERROR_OUT_OF_HOST_MEMORY;
    const pn_vk_result r = create(desc ? *desc : none, s);
    if (r != PN_VK_OK) {
        destroy(s);
        return r;
    }
    *out = s;
    return PN_VK_OK;
}

void pn_vk_standalone_destroy(pn_vk_standalone* sa) {
    if (sa) destroy(sa);
}

void pn_vk_standalone_context_desc(const pn_vk_standalone* sa, pn_vk_context_desc* out) {
    if (!out) return;
    *out = {};
    if (!sa) return;
    out->instance = sa->instance;
    out->physical_device = sa->physical;
    out->device = sa->device;
    out->queue_family = sa->queue_family;
}

const char* pn_vk_standalone_device_name(const pn_vk_standalone* sa) { return sa ? sa->name : ""; }

VkCommandBuffer pn_vk_standalone_begin(pn_vk_standalone* sa) {
    if (!sa) return VK_NULL_HANDLE;
    sa->vk.vkResetCommandBuffer(sa->cmd, 0);
    VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    sa->vk.vkBeginCommandBuffer(sa->cmd, &bi);
    if (sa->timestamps) {
        sa->vk.vkCmdResetQueryPool(sa->cmd, sa->timestamps, 0, 2);
        sa->vk.vkCmdWriteTimestamp(sa->cmd, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, sa->timestamps, 0);
    }
    return sa->cmd;
}

pn_vk_result pn_vk_standalone_submit_wait(pn_vk_standalone* sa, uint64_t* gpu_ns) {
    if (gpu_ns) *gpu_ns = 0;
    if (!sa) return PN_VK_ERROR_NULL_ARGUMENT;
    if (sa->timestamps) sa->vk.vkCmdWriteTimestamp(sa->cmd, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, sa->timestamps, 1);
    if (sa->vk.vkEndCommandBuffer(sa->cmd) != VK_SUCCESS) return PN_VK_ERROR_VULKAN_CALL;
    VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
    si.commandBufferCount = 1;
    si.pCommandBuffers = &sa->cmd;
    if (sa->vk.vkQueueSubmit(sa->queue, 1, &si, sa->fence) != VK_SUCCESS) return PN_VK_ERROR_VULKAN_CALL;
    const VkResult w = sa->vk.vkWaitForFences(sa->device, 1, &sa->fence, VK_TRUE, UINT64_MAX);
    sa->vk.vkResetFences(sa->device, 1, &sa->fence);
    if (w != VK_SUCCESS) return PN_VK_ERROR_VULKAN_CALL;
    if (sa->timestamps && gpu_ns) {
        uint64_t t[2] = {0, 0};
        if (sa->vk.vkGetQueryPoolResults(sa->device, sa->timestamps, 0, 2, sizeof(t), t, sizeof(uint64_t),
                                         VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT) == VK_SUCCESS)
            *gpu_ns = (uint64_t)((double)((t[1] - t[0]) & sa->timestamp_mask) * sa->timestamp_ns);
    }
    return PN_VK_OK;
}

}  // extern "C"
