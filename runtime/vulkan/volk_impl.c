/* volk's implementation (libvulkan-volk-dev ships it as volk.c next to volk.h): loads the
 * Vulkan loader with dlopen at run time, so nothing links libvulkan at build time. */
#define VOLK_IMPLEMENTATION
#include <volk.h>
