// An engine that links the real Vulkan loader and calls its prototypes directly also links
// pneuma::vulkan: the library exports no symbol named like a Vulkan function (its volk copy is
// renamed), so the engine's vkCreateInstance & co. still reach libvulkan. Exit 77 = no Vulkan
// (a skip), except under CI=true, where a skip is a failure (exit 1).
#include <vulkan/vulkan.h>  // with prototypes, as most engines include it

#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "pneuma/vulkan.h"

int main() {
    uint32_t version = 0;
    if (vkEnumerateInstanceVersion(&version) != VK_SUCCESS) return 1;  // the engine's direct call
    pn_vk_standalone* sa = nullptr;
    const pn_vk_result r = pn_vk_standalone_create(nullptr, &sa);
    if (r == PN_VK_ERROR_NO_VULKAN || r == PN_VK_ERROR_NO_DEVICE) {
        const char* ci = std::getenv("CI");
        const bool strict = ci && std::strcmp(ci, "true") == 0;
        std::printf("no Vulkan implementation: %s%s\n", pn_vk_result_message(r), strict ? " (CI=true, where a skip is a failure)" : "");
        return strict ? 1 : 77;
    }
    if (r != PN_VK_OK) return 2;
    pn_vk_context_desc cd;
    pn_vk_standalone_context_desc(sa, &cd);
    cd.get_instance_proc_addr = &vkGetInstanceProcAddr;  // the engine's loader, not the SDK's dlopen
    pn_vk_context* ctx = nullptr;
    const pn_vk_result rc = pn_vk_context_create(&cd, &ctx);
    VkPhysicalDeviceProperties props;
    vkGetPhysicalDeviceProperties(cd.physical_device, &props);  // engine call, after the SDK loaded its pointers
    std::printf("loader %u.%u, device %s, context %s\n", VK_API_VERSION_MAJOR(version), VK_API_VERSION_MINOR(version),
                props.deviceName, pn_vk_result_message(rc));
    pn_vk_context_destroy(ctx);
    pn_vk_standalone_destroy(sa);
    return rc == PN_VK_OK ? 0 : 3;
}
