/* Links pneuma::vulkan from the installed package and runs it where Vulkan exists: prints the
 * device, or says why there is none (exit 0 either way: this checks the package, not a GPU). */
#include <stdio.h>

#include <pneuma/vulkan.h>

int main(void) {
    pn_vk_standalone* sa = NULL;
    const pn_vk_result r = pn_vk_standalone_create(NULL, &sa);
    if (r != PN_VK_OK) {
        printf("pneuma::vulkan linked; no device: %s\n", pn_vk_result_message(r));
        return r == PN_VK_ERROR_NO_VULKAN || r == PN_VK_ERROR_NO_DEVICE ? 0 : 1;
    }
    printf("pneuma::vulkan linked; device: %s\n", pn_vk_standalone_device_name(sa));
    pn_vk_standalone_destroy(sa);
    return 0;
}
