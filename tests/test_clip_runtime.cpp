// Breath clip runtime: loading, the cursor sampler against the fitted curve (sequential,
// random, backwards), looping, per-NPC playback with events, crossfades and controls, and
// zero allocations during playback.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <thread>
#include <vector>

#include "alloc_counter.hpp"
#include "clip_support.hpp"

using namespace pneuma_test;
using pneuma::baker::evaluate_curve;

namespace {

// Wrapped time in double, like the runtime's looping.
double wrap(double t, double d) {
    double w = std::fmod(t, d);
    return w < 0 ? w + d : w;
}

}  // namespace

TEST_CASE("per-NPC state and cursor sizes") {
    MESSAGE("sizeof(pn_breath_npc) = " << sizeof(pn_breath_npc) << " bytes, pn_clip_cursor = " << sizeof(pn_clip_cursor)
                                       << ", pn_breath_gen = " << sizeof(pn_breath_gen));
    CHECK(sizeof(pn_breath_npc) <= 128);
    CHECK(sizeof(pn_clip_info) == 64);
    CHECK(sizeof(pn_curve_header) == 32);
    CHECK(sizeof(pn_clip_event) == 8);
}

TEST_CASE("the sampler equals the fitted curve at sequential, random and backward times") {
    ClipAsset a;
    REQUIRE(procedural_clip(a, PN_BREATH_REST, 40.f));
    const double d = a.clip.info->duration_s;
    double worst_seq = 0, worst_rand = 0, worst_back = 0, worst_cold = 0;
    // Forward at 60 Hz over three loops, one warm cursor.
    pn_clip_cursor cur;
    pn_clip_cursor_reset(&cur);
    for (int f = 0; f < 60 * 120; ++f) {
        const double t = f / 60.0;
        float v;
        pn_clip_sample(&a.clip, (float)t, 1, &cur, &v, nullptr);
        worst_seq = std::max(worst_seq, std::fabs(v - evaluate_curve(a.raw.volume, wrap((float)t, d))));
    }
    // Random seeks with the same cursor, and without a cursor.
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> U(0.0, d);
    for (int i = 0; i < 20000; ++i) {
        const float t = (float)U(rng);
        float v, vc;
        pn_clip_sample(&a.clip, t, 1, &cur, &v, nullptr);
        pn_clip_sample(&a.clip, t, 1, nullptr, &vc, nullptr);
        const double ref = evaluate_curve(a.raw.volume, t);
        worst_rand = std::max(worst_rand, std::fabs(v - ref));
        worst_cold = std::max(worst_cold, std::fabs(vc - ref));
    }
    // Backwards, 1 ms steps.
    for (int i = (int)(d * 1000); i >= 0; --i) {
        const float t = (float)(i / 1000.0);
        float v;
        pn_clip_sample(&a.clip, t, 1, &cur, &v, nullptr);
        worst_back = std::max(worst_back, std::fabs(v - evaluate_curve(a.raw.volume, wrap(t, d))));
    }
    MESSAGE("sampler vs fitted curve: sequential " << worst_seq << " L, random " << worst_rand << " L, backward "
                                                  << worst_back << " L, no cursor " << worst_cold << " L");
    CHECK(worst_seq < 2e-6);
    CHECK(worst_rand < 2e-6);
    CHECK(worst_back < 2e-6);
    CHECK(worst_cold < 2e-6);
}

TEST_CASE("wrapping and clamping of clip time") {
    ClipAsset a;
    REQUIRE(procedural_clip(a, PN_BREATH_REST, 20.f));
    const float d = pn_clip_duration(&a.clip);
    CHECK(pn_clip_wrap_time(&a.clip, d + 1.5f, 1) == doctest::Approx(1.5f).epsilon(1e-5));
    CHECK(pn_clip_wrap_time(&a.clip, -0.5f, 1) == doctest::Approx(d - 0.5f).epsilon(1e-5));
    CHECK(pn_clip_wrap_time(&a.clip, d, 1) == 0.f);
    CHECK(pn_clip_wrap_time(&a.clip, d + 3.f, 0) == d);
    CHECK(pn_clip_wrap_time(&a.clip, -1.f, 0) == 0.f);
    CHECK(pn_clip_wrap_time(&a.clip, NAN, 1) == 0.f);
    CHECK(pn_clip_wrap_time(&a.clip, INFINITY, 1) == 0.f);
    float v0, v1;
    pn_clip_sample(&a.clip, 3.25f, 1, nullptr, &v0, nullptr);
    pn_clip_sample(&a.clip, 3.25f + 4 * d, 1, nullptr, &v1, nullptr);
    CHECK(v1 == doctest::Approx(v0).epsilon(1e-3));
    // Share: the constant default when there is no share curve, clamped to [0, 1].
    float s;
    pn_clip_sample(&a.clip, 1.f, 1, nullptr, nullptr, &s);
    CHECK(s >= 0.f);
    CHECK(s <= 1.f);
}

TEST_CASE("NPC playback reports every event crossed, once, with its age") {
    ClipAsset a;
    REQUIRE(procedural_clip(a, PN_BREATH_REST, 30.f));
    const uint32_t n = pn_clip_event_count(&a.clip);
    const pn_clip_event* ev = pn_clip_events(&a.clip);
    REQUIRE(n > 10);
    const double d = pn_clip_duration(&a.clip);
    pn_breath_npc npc;
    pn_breath_npc_init(&npc, 1);
    REQUIRE(pn_breath_npc_play_clip(&npc, &a.clip, 0.f, 0.f, 1) == PN_OK);
    const double dt = 1.0 / 60.0;
    const int frames = (int)std::ceil(3 * d / dt);
    uint32_t total = 0, by_kind[PN_EVENT_KIND_COUNT] = {};
    double worst_time = 0;
    double now = 0;
    for (int f = 0; f < frames; ++f) {
        pn_breath_event out_ev[8];
        pn_breath_output out;
        REQUIRE(pn_breath_npc_update(&npc, nullptr, (float)dt, &out, out_ev, 8) == PN_OK);
        now += dt;
        REQUIRE(out.event_count <= 8);
        uint32_t mask = 0;
        for (uint32_t i = 0; i < out.event_count; ++i) {
            CHECK(out_ev[i].age_s >= -1e-4f);
            CHECK(out_ev[i].age_s <= dt + 1e-4);
            mask |= 1u << out_ev[i].kind;
            ++by_kind[out_ev[i].kind];
            // The event happened at (now - age), which must be an event time of the clip.
            const double when = wrap(now - out_ev[i].age_s + 1e-6, d) - 1e-6;
            double best = 1e9;
            for (uint32_t e = 0; e < n; ++e)
                if (ev[e].kind == out_ev[i].kind) best = std::min(best, std::fabs(ev[e].time_s - when));
            worst_time = std::max(worst_time, best);
        }
        CHECK(mask == out.event_mask);
        total += out.event_count;
    }
    // Frames cover [0, 3d] (a few ms over); each event is reported once per loop.
    uint32_t clip_kind[PN_EVENT_KIND_COUNT] = {};
    for (uint32_t e = 0; e < n; ++e) ++clip_kind[ev[e].kind];
    const double covered = frames * dt;
    uint32_t expected = 0;
    for (double lap = 0; lap < covered; lap += d)
        for (uint32_t e = 0; e < n; ++e) expected += lap + ev[e].time_s <= covered;
    CHECK(total == expected);
    CHECK(worst_time < 1e-3);
    CHECK(by_kind[PN_EVENT_INHALE] >= 3 * clip_kind[PN_EVENT_INHALE]);

    // A step longer than the clip reports each event exactly once.
    pn_breath_npc_play_clip(&npc, &a.clip, 1.f, 0.f, 1);
    pn_breath_output out;
    pn_breath_event many[512];
    REQUIRE(pn_breath_npc_update(&npc, nullptr, (float)(2.5 * d), &out, many, 512) == PN_OK);
    CHECK(out.event_count == n);
    // Seeking backwards reports nothing and resumes correctly.
    pn_breath_npc_seek(&npc, 0.f);
    REQUIRE(pn_breath_npc_update(&npc, nullptr, 0.f, &out, many, 512) == PN_OK);
    CHECK(out.event_count == (ev[0].time_s == 0.f ? 1u + (n > 1 && ev[1].time_s == 0.f) : 0u));
    REQUIRE(pn_breath_npc_update(&npc, nullptr, (float)d * 0.5f, &out, many, 512) == PN_OK);
    uint32_t first_half = 0;
    for (uint32_t e = 0; e < n; ++e) first_half += ev[e].time_s > 0.f && ev[e].time_s <= (float)d * 0.5f;
    CHECK(out.event_count == first_half);
}

TEST_CASE("non-looping clips hold their last value and stop reporting events") {
    ClipAsset a;
    REQUIRE(procedural_clip(a, PN_BREATH_DEEP, 20.f));
    pn_breath_npc npc;
    pn_breath_npc_init(&npc, 1);
    REQUIRE(pn_breath_npc_play_clip(&npc, &a.clip, 0.f, 0.f, 0) == PN_OK);
    pn_breath_output out;
    for (int i = 0; i < 30 * 60; ++i) REQUIRE(pn_breath_npc_update(&npc, nullptr, 1 / 60.f, &out, nullptr, 0) == PN_OK);
    float last;
    pn_clip_sample(&a.clip, pn_clip_duration(&a.clip), 0, nullptr, &last, nullptr);
    CHECK(out.v == doctest::Approx(last - a.clip.info->rest_level_l).epsilon(1e-5));
    REQUIRE(pn_breath_npc_update(&npc, nullptr, 1.f, &out, nullptr, 0) == PN_OK);
    CHECK(out.event_count == 0);
}

TEST_CASE("a loopable clip loops without a seam, and per-NPC offsets shift the time") {
    // A clip whose last sample equals its first (as the importer's trimming guarantees).
    ClipAsset a;
    std::vector<double> y;
    const double rate = 100, period = 4.0;
    for (int k = 0; k <= 1200; ++k) {
        const double t = k / rate, ph = std::fmod(t, period) / period;
        y.push_back(ph < 0.4 ? 0.25 * (1 - std::cos(M_PI * ph / 0.4)) : 0.5 * std::exp(-6 * (ph - 0.4)) - 0.5 * std::exp(-3.6) * (ph - 0.4) / 0.6);
    }
    REQUIRE(pneuma::baker::fit_curve(y, rate, 0.005, a.raw.volume));
    a.raw.info.duration_s = 12.f;
    a.raw.info.flags = PN_CLIP_FLAG_LOOPABLE;
    a.raw.info.default_share = 0.6f;
    REQUIRE(load_clip(a));
    const float d = 12.f;
    double max_step_inside = 0, seam_step = 0;
    float prev;
    pn_clip_sample(&a.clip, 0.f, 1, nullptr, &prev, nullptr);
    for (int f = 1; f <= 2 * 720; ++f) {
        const float t = f / 60.f;
        float v;
        pn_clip_sample(&a.clip, t, 1, nullptr, &v, nullptr);
        const double step = std::fabs(v - prev);
        const bool at_seam = std::fabs(std::fmod(t, d)) < 1.5f / 60.f;
        if (at_seam) seam_step = std::max(seam_step, step);
        else max_step_inside = std::max(max_step_inside, step);
        prev = v;
    }
    float end_v, start_v;
    pn_clip_sample(&a.clip, d, 0, nullptr, &end_v, nullptr);
    pn_clip_sample(&a.clip, 0.f, 0, nullptr, &start_v, nullptr);
    CHECK(std::fabs(end_v - start_v) <= 0.01);
    CHECK(seam_step <= max_step_inside + 0.01);
    // Two NPCs on the same clip with an offset are the same signal shifted in time.
    pn_breath_npc p, q;
    pn_breath_npc_init(&p, 1);
    pn_breath_npc_init(&q, 2);
    pn_breath_npc_play_clip(&p, &a.clip, 0.f, 0.f, 1);
    pn_breath_npc_play_clip(&q, &a.clip, 2.5f, 0.f, 1);
    pn_breath_output op, oq;
    pn_breath_npc_update(&q, nullptr, 0.f, &oq, nullptr, 0);
    for (int i = 0; i < 150; ++i) pn_breath_npc_update(&p, nullptr, 1 / 60.f, &op, nullptr, 0);
    CHECK(op.v == doctest::Approx(oq.v).epsilon(1e-4));
}

TEST_CASE("crossfades are continuous and end on the new source, controls act separately") {
    ClipAsset a, b;
    REQUIRE(procedural_clip(a, PN_BREATH_DEEP, 30.f, 3));
    REQUIRE(procedural_clip(b, PN_BREATH_REST, 30.f, 4));
    pn_breath_params rest;
    pn_breath_params_preset(PN_BREATH_REST, &rest);

    pn_breath_npc npc;
    pn_breath_npc_init(&npc, 9);
    REQUIRE(pn_breath_npc_play_clip(&npc, &a.clip, 0.f, 0.f, 1) == PN_OK);
    pn_breath_output out, prev;
    const float dt = 1 / 60.f;
    REQUIRE(pn_breath_npc_update(&npc, nullptr, dt, &prev, nullptr, 0) == PN_OK);
    double worst_jump = 0;
    // clip a -> clip b over 1.5 s
    for (int i = 0; i < 120; ++i) {
        if (i == 30) REQUIRE(pn_breath_npc_play_clip(&npc, &b.clip, 5.f, 1.5f, 1) == PN_OK);
        REQUIRE(pn_breath_npc_update(&npc, nullptr, dt, &out, nullptr, 0) == PN_OK);
        worst_jump = std::max(worst_jump, (double)std::fabs(out.v - prev.v));
        prev = out;
    }
    CHECK((npc.flags & PN_NPC_FADING) == 0);
    float vb;
    pn_clip_sample(&b.clip, npc.time, 1, nullptr, &vb, nullptr);
    CHECK(out.v == doctest::Approx(vb - b.clip.info->rest_level_l).epsilon(1e-5));
    // clip b -> procedural over 1 s; afterwards equal to a generator run alone from the switch.
    pn_breath_gen alone = npc.gen;
    REQUIRE(pn_breath_npc_play_procedural(&npc, 1.f) == PN_OK);
    CHECK(pn_breath_npc_update(&npc, nullptr, dt, &out, nullptr, 0) == PN_ERROR_NULL_ARGUMENT);  // needs params
    float gv = 0, gs = 0;
    for (int i = 0; i < 180; ++i) {
        REQUIRE(pn_breath_npc_update(&npc, &rest, dt, &out, nullptr, 0) == PN_OK);
        pn_breath_gen_step(&alone, &rest, dt, &gv, &gs, nullptr, nullptr, 0);
        worst_jump = std::max(worst_jump, (double)std::fabs(out.v - prev.v));
        prev = out;
    }
    CHECK(out.v == doctest::Approx(gv).epsilon(1e-6));
    CHECK(out.s == doctest::Approx(gs).epsilon(1e-6));
    // procedural -> clip a
    REQUIRE(pn_breath_npc_play_clip(&npc, &a.clip, 0.f, 2.f, 1) == PN_OK);
    for (int i = 0; i < 240; ++i) {
        REQUIRE(pn_breath_npc_update(&npc, &rest, dt, &out, nullptr, 0) == PN_OK);
        worst_jump = std::max(worst_jump, (double)std::fabs(out.v - prev.v));
        prev = out;
    }
    MESSAGE("largest per-frame change of v through three crossfades: " << worst_jump << " L");
    // Deep breathing peaks near 0.8 L/s: 1/60 s moves at most ~0.02 L; a cut would jump ~1 L.
    CHECK(worst_jump < 0.05);

    // Switches mid-fade. The state holds two sources: the older one with the larger blend
    // weight is kept, so the output steps by at most half the difference between the two.
    auto run = [&](pn_breath_npc& m, int frames, float& worst, pn_breath_output& last) {
        for (int i = 0; i < frames; ++i) {
            REQUIRE(pn_breath_npc_update(&m, &rest, dt, &out, nullptr, 0) == PN_OK);
            worst = std::max(worst, std::fabs(out.v - last.v));
            last = out;
        }
    };
    // |clip a - generator| at the NPC's current state: what a switch may step by, at most half.
    auto spread = [&](const pn_breath_npc& m) {
        float va, vg, sg;
        pn_clip_sample(&a.clip, m.time, 1, nullptr, &va, nullptr);
        pn_breath_gen g = m.gen;
        pn_breath_gen_step(&g, &rest, 0.f, &vg, &sg, nullptr, nullptr, 0);
        return std::fabs(va - a.clip.info->rest_level_l - vg);
    };
    auto switch_step = [&](pn_breath_npc& m, pn_breath_output& last) {
        REQUIRE(pn_breath_npc_update(&m, &rest, dt, &out, nullptr, 0) == PN_OK);
        const float step = std::fabs(out.v - last.v);
        last = out;
        return step;
    };
    {
        // procedural -> a (2 s); at 70% a -> b: a dominates and stays as the source fading out.
        pn_breath_npc m;
        pn_breath_npc_init(&m, 21);
        REQUIRE(pn_breath_npc_play_clip(&m, &a.clip, 0.f, 2.f, 1) == PN_OK);
        pn_breath_output last;
        REQUIRE(pn_breath_npc_update(&m, &rest, 0.f, &last, nullptr, 0) == PN_OK);
        float worst = 0;
        run(m, 84, worst, last);
        CHECK((m.flags & PN_NPC_FADING) != 0);
        const float w = m.fade * m.fade * (3 - 2 * m.fade), d1 = spread(m);
        REQUIRE(pn_breath_npc_play_clip(&m, &b.clip, 2.f, 1.f, 1) == PN_OK);
        CHECK(m.from_clip == &a.clip);
        const float step = switch_step(m, last);
        MESSAGE("switch at blend weight " << w << ": step " << step << " L, sources " << d1 << " L apart");
        CHECK(step <= (1 - w) * d1 + 0.03f);
        run(m, 89, worst, last);
        CHECK((m.flags & PN_NPC_FADING) == 0);
        pn_clip_sample(&b.clip, m.time, 1, nullptr, &vb, nullptr);
        CHECK(out.v == doctest::Approx(vb - b.clip.info->rest_level_l).epsilon(1e-5));
        MESSAGE("a -> b at 70% of procedural -> a: largest per-frame change besides the switch " << worst << " L");
        CHECK(worst < 0.05);
    }
    {
        // procedural -> a (2 s); at 30% a -> b: the generator dominates and stays.
        pn_breath_npc m;
        pn_breath_npc_init(&m, 22);
        REQUIRE(pn_breath_npc_play_clip(&m, &a.clip, 0.f, 2.f, 1) == PN_OK);
        pn_breath_output last;
        REQUIRE(pn_breath_npc_update(&m, &rest, 0.f, &last, nullptr, 0) == PN_OK);
        float worst = 0;
        run(m, 36, worst, last);
        const float w = m.fade * m.fade * (3 - 2 * m.fade), d1 = spread(m);
        REQUIRE(pn_breath_npc_play_clip(&m, &b.clip, 2.f, 1.f, 1) == PN_OK);
        CHECK(m.from_clip == nullptr);
        CHECK((m.flags & PN_NPC_FADING) != 0);
        const float step = switch_step(m, last);
        MESSAGE("switch at blend weight " << w << ": step " << step << " L, sources " << d1 << " L apart");
        CHECK(step <= w * d1 + 0.03f);
        run(m, 89, worst, last);
        CHECK((m.flags & PN_NPC_FADING) == 0);
        CHECK(m.clip == &b.clip);
        MESSAGE("a -> b at 30% of procedural -> a: largest per-frame change besides the switch " << worst << " L");
        CHECK(worst < 0.05);
    }
    {
        // procedural -> a (2 s), then back to procedural at 40%: the fade reverses, no step.
        pn_breath_npc m;
        pn_breath_npc_init(&m, 23);
        REQUIRE(pn_breath_npc_play_clip(&m, &a.clip, 0.f, 2.f, 1) == PN_OK);
        pn_breath_output last;
        REQUIRE(pn_breath_npc_update(&m, &rest, 0.f, &last, nullptr, 0) == PN_OK);
        float worst = 0;
        run(m, 48, worst, last);
        const float before = last.v;
        const float fade = m.fade;
        REQUIRE(pn_breath_npc_play_procedural(&m, 2.f) == PN_OK);
        CHECK(m.clip == nullptr);
        CHECK(m.from_clip == &a.clip);
        CHECK(m.fade == doctest::Approx(1.f - fade));
        REQUIRE(pn_breath_npc_update(&m, &rest, 0.f, &out, nullptr, 0) == PN_OK);
        CHECK(out.v == doctest::Approx(before).epsilon(1e-5));
        run(m, 120, worst, last);
        CHECK((m.flags & PN_NPC_FADING) == 0);
        CHECK(m.from_clip == nullptr);
        MESSAGE("procedural -> a, back at 40%: largest per-frame change " << worst << " L");
        CHECK(worst < 0.05);
    }

    // Chest share control: weight 0 = source, 1 = control, between = blend.
    float src_s;
    pn_breath_npc_update(&npc, &rest, 0.f, &out, nullptr, 0);
    src_s = out.s;
    npc.chest_share = 0.1f;
    npc.chest_share_weight = 1.f;
    pn_breath_npc_update(&npc, &rest, 0.f, &out, nullptr, 0);
    CHECK(out.s == doctest::Approx(0.1f));
    npc.chest_share_weight = 0.5f;
    pn_breath_npc_update(&npc, &rest, 0.f, &out, nullptr, 0);
    CHECK(out.s == doctest::Approx(0.5f * (src_s + 0.1f)));
    // Pose intensity is passed through, independent of the shape; volume scale scales v only.
    const float v_before = out.v;
    npc.pose_intensity = 0.25f;
    npc.volume_scale = 2.f;
    pn_breath_npc_update(&npc, &rest, 0.f, &out, nullptr, 0);
    CHECK(out.pose_intensity == 0.25f);
    CHECK(out.v == doctest::Approx(2.f * v_before));
    CHECK(out.s == doctest::Approx(0.5f * (src_s + 0.1f)));
}

TEST_CASE("bad arguments to the NPC API are rejected, not crashed on") {
    ClipAsset a;
    REQUIRE(procedural_clip(a, PN_BREATH_REST, 15.f));
    pn_breath_npc npc;
    pn_breath_npc_init(&npc, 1);
    pn_breath_output out;
    pn_breath_params p;
    pn_breath_params_preset(PN_BREATH_REST, &p);
    CHECK(pn_breath_npc_update(nullptr, &p, 0.f, &out, nullptr, 0) == PN_ERROR_NULL_ARGUMENT);
    CHECK(pn_breath_npc_update(&npc, &p, -1.f, &out, nullptr, 0) == PN_ERROR_BAD_VALUE);
    CHECK(pn_breath_npc_update(&npc, &p, NAN, &out, nullptr, 0) == PN_ERROR_BAD_VALUE);
    CHECK(pn_breath_npc_update(&npc, nullptr, 0.1f, &out, nullptr, 0) == PN_ERROR_NULL_ARGUMENT);
    pn_breath_params bad = p;
    bad.rate_bpm = NAN;
    CHECK(pn_breath_npc_update(&npc, &bad, 0.1f, &out, nullptr, 0) == PN_ERROR_BAD_VALUE);
    bad = p;
    bad.tidal_volume_l = 50.f;
    CHECK(pn_breath_params_validate(&bad) == PN_ERROR_BAD_VALUE);
    CHECK(pn_breath_npc_play_clip(&npc, nullptr, 0.f, 0.f, 1) == PN_ERROR_NULL_ARGUMENT);
    CHECK(pn_breath_npc_play_clip(&npc, &a.clip, NAN, 0.f, 1) == PN_ERROR_BAD_VALUE);
    CHECK(pn_breath_npc_play_clip(&npc, &a.clip, 0.f, -1.f, 1) == PN_ERROR_BAD_VALUE);
    CHECK(pn_breath_params_preset((pn_breath_state)99, &p) == PN_ERROR_INVALID_ARGUMENT);
    // Sampling an unloaded clip yields zeros.
    pn_clip empty{};
    float v = 1, s = 1;
    pn_clip_sample(&empty, 1.f, 1, nullptr, &v, &s);
    CHECK(v == 0.f);
    CHECK(s == 0.f);
    CHECK(pn_clip_duration(nullptr) == 0.f);
}

TEST_CASE("loading, sampling and NPC playback allocate nothing") {
    ClipAsset a, b;
    REQUIRE(procedural_clip(a, PN_BREATH_REST, 30.f));
    REQUIRE(procedural_clip(b, PN_BREATH_EXERTION, 30.f));
    pn_breath_params params[3];
    pn_breath_params_preset(PN_BREATH_REST, &params[0]);
    pn_breath_params_preset(PN_BREATH_EXERTION, &params[1]);
    pn_breath_params_preset(PN_BREATH_SPEECH, &params[2]);
    const pn_speech_phrase phrases[] = {{1.f, 2.f}, {4.f, 3.f}, {9.f, 1.5f}};
    params[2].phrases = phrases;
    params[2].phrase_count = 3;
    pn_breath_npc npcs[8];
    for (uint32_t i = 0; i < 8; ++i) pn_breath_npc_init(&npcs[i], i);
    pn_breath_event ev[16];
    pn_breath_output out;
    double sink = 0;
    AllocationScope scope;
    pn_clip loaded;
    CHECK(pn_clip_load(a.bytes.data(), a.bytes.size(), &loaded) == PN_OK);
    for (int f = 0; f < 3000; ++f) {
        for (uint32_t i = 0; i < 8; ++i) {
            pn_breath_npc& n = npcs[i];
            if (f == 100 + (int)i * 10) pn_breath_npc_play_clip(&n, i % 2 ? &a.clip : &b.clip, 0.7f * i, 0.5f, 1);
            if (f == 1500 + (int)i) pn_breath_npc_play_procedural(&n, 1.f);
            if (f == 2000) pn_breath_npc_seek(&n, 3.f);
            pn_breath_npc_update(&n, &params[i % 3], 1 / 60.f, &out, ev, 16);
            sink += out.v;
        }
        float v, s;
        pn_clip_cursor cur;
        pn_clip_cursor_reset(&cur);
        pn_clip_sample(&loaded, f * 0.01f, 1, &cur, &v, &s);
        sink += v;
    }
    const long allocations = scope.stop();
    CHECK(std::isfinite(sink));
    CHECK(allocations == 0);
    if (!malloc_hooks_active()) MESSAGE("malloc hooks inactive (sanitizer build): only operator new counted");
}

TEST_CASE("one clip and one params struct, many threads, identical results") {
    ClipAsset a;
    REQUIRE(procedural_clip(a, PN_BREATH_REST, 30.f));
    pn_breath_params p;
    pn_breath_params_preset(PN_BREATH_EXERTION, &p);
    // Each thread plays its own NPCs (clip, then a crossfade to the generator) on the shared,
    // read-only clip and params; the result must not depend on who else is playing.
    auto play = [&](uint32_t first, std::vector<float>& trace) {
        for (uint32_t i = first; i < first + 4; ++i) {
            pn_breath_npc npc;
            pn_breath_npc_init(&npc, i);
            pn_breath_npc_play_clip(&npc, &a.clip, 0.5f * i, 0.f, 1);
            pn_breath_output out;
            for (int f = 0; f < 1200; ++f) {
                if (f == 600) pn_breath_npc_play_procedural(&npc, 1.f);
                pn_breath_npc_update(&npc, &p, 1 / 60.f, &out, nullptr, 0);
                trace.push_back(out.v);
                trace.push_back(out.s);
            }
        }
    };
    constexpr int kThreads = 4;
    std::vector<std::vector<float>> expected(kThreads), got(kThreads);
    for (int t = 0; t < kThreads; ++t) play(uint32_t(t * 4), expected[t]);
    std::vector<std::thread> threads;
    for (int t = 0; t < kThreads; ++t) threads.emplace_back([&, t] { play(uint32_t(t * 4), got[t]); });
    for (auto& th : threads) th.join();
    for (int t = 0; t < kThreads; ++t) CHECK(got[t] == expected[t]);
}
