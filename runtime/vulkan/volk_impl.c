/* volk's implementation (libvulkan-volk-dev ships it as volk.c next to volk.h), with its
 * symbols renamed (pn_volk.h): it opens the Vulkan loader with dlopen at run time, so nothing
 * links libvulkan at build time. */
#include "pn_volk.h"
#include <volk.c>
