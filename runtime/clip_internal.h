// Private declarations shared by clip.cpp and breath.cpp.
#pragma once

#include "pneuma/clip.h"

namespace pneuma::detail {

// Index of the first event with time >= t (binary search; events are sorted).
uint32_t clip_first_event_at_or_after(const pn_clip& c, float t);

}  // namespace pneuma::detail
