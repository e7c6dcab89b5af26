/* volk with every symbol renamed to pn_volk_* (pn_volk_rename.h is generated from volk.h by
 * CMakeLists.txt), so pneuma::vulkan never defines a symbol named like a Vulkan function.
 * Include this instead of <volk.h>, before any Vulkan header. */
#ifndef PNEUMA_PN_VOLK_H
#define PNEUMA_PN_VOLK_H
#include "pn_volk_rename.h"
#include <volk.h>
#endif
