// libFuzzer harness: the .pnc (breath clip) loader, and sampling and NPC playback on whatever
// it accepts (forward, backward, looping, clamped, crossfading, long steps).
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "pneuma/clip.h"

#include "container_input.hpp"

namespace {

void exercise(void* bytes, size_t size) {
    pn_clip c;
    if (pn_clip_load(bytes, size, &c) != PN_OK) return;
    const float d = pn_clip_duration(&c);
    pn_clip_cursor cur;
    pn_clip_cursor_reset(&cur);
    float v = 0, s = 0;
    for (int i = -4; i <= 68; ++i) {
        const float t = d * (float)i / 64.f;
        pn_clip_sample(&c, t, 1, &cur, &v, &s);
        pn_clip_sample(&c, -t, 0, &cur, &v, &s);
        pn_clip_sample(&c, t, 0, nullptr, &v, nullptr);
        if (!std::isfinite(v) || !(s >= 0.f && s <= 1.f)) std::abort();
    }
    pn_breath_params p;
    pn_breath_params_preset(PN_BREATH_REST, &p);
    pn_breath_npc npc;
    pn_breath_npc_init(&npc, 7);
    pn_breath_output out;
    pn_breath_event ev[8];
    pn_breath_npc_play_clip(&npc, &c, 0.3f * d, 0.f, 1);
    for (int f = 0; f < 64; ++f) pn_breath_npc_update(&npc, &p, d / 50.f, &out, ev, 8);
    pn_breath_npc_update(&npc, &p, 3.f * d, &out, ev, 8);
    pn_breath_npc_seek(&npc, 0.1f * d);
    pn_breath_npc_play_procedural(&npc, 0.5f);
    pn_breath_npc_update(&npc, &p, 0.25f, &out, ev, 8);
    pn_breath_npc_play_clip(&npc, &c, 0.f, 0.5f, 0);
    for (int f = 0; f < 8; ++f) pn_breath_npc_update(&npc, &p, d / 4.f, &out, ev, 8);
    uint64_t meta = 0;
    pn_clip_metadata(&c, &meta);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    return fuzz_container_input(data, size, [](void* bytes, size_t n) { exercise(bytes, n); });
}
