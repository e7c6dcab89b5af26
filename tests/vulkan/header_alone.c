/* pneuma/vulkan.h compiles alone, as C (the FFI-facing form of the API). */
#include "pneuma/vulkan.h"

const char* pneuma_vulkan_header_alone(void) { return pn_vk_result_message(PN_VK_OK); }
