// Breath clip benchmarks: sampling cost per NPC per frame (warm cursor, cold cursor), the
// per-NPC update playing a clip, crossfading, and running the procedural generator.
//
// Setup: a 60 s procedural rest clip (0.01 L tolerance, 163 volume control points) shared by
// a crowd of NPCs, each with its own cursor / pn_breath_npc and a per-NPC time offset; one
// "frame" advances every NPC by 1/60 s. The counter per_npc is seconds per NPC per frame.
// Targets (issue 6): warm-cursor sampling <= 20 ns per NPC per frame.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <vector>

#include "pneuma/baker/clip.hpp"
#include "pneuma/baker/io.hpp"
#include "pneuma/clip.h"

namespace {

struct Clip {
    std::vector<uint8_t> file;
    pneuma::baker::AlignedBytes bytes;
    pn_clip clip{};
};

const pn_clip& clip(pn_breath_state state) {
    static Clip c[PN_BREATH_STATE_COUNT_];
    Clip& k = c[state];
    if (k.clip.info) return k.clip;
    pneuma::baker::BreathBakeOptions o;
    pn_breath_params_preset(state, &o.params);
    o.seconds = 60.f;
    o.seed = 11;
    pneuma::baker::RawClip raw;
    if (!pneuma::baker::bake_breath(o, raw) || !pneuma::baker::write_clip(raw, k.file)) std::abort();
    k.bytes = pneuma::baker::AlignedBytes(k.file.data(), k.file.size());
    if (pn_clip_load(k.bytes.data(), k.bytes.size(), &k.clip) != PN_OK) std::abort();
    return k.clip;
}

constexpr float kDt = 1.f / 60.f;

void per_npc(benchmark::State& state, size_t npcs) {
    state.counters["per_npc"] = benchmark::Counter(double(npcs), benchmark::Counter::kIsIterationInvariantRate |
                                                                    benchmark::Counter::kInvert);
    state.SetItemsProcessed(int64_t(state.iterations() * npcs));
}

// pn_clip_sample with each NPC's own warm cursor, forward in time: the cached segment (knot
// spacing ~0.37 s here) holds for ~22 frames at 60 fps, so most samples decode nothing.
void BM_ClipSampleWarm(benchmark::State& state) {
    const pn_clip& c = clip(PN_BREATH_REST);
    const size_t n = size_t(state.range(0));
    std::vector<pn_clip_cursor> cur(n);
    std::vector<float> t(n), v(n);
    for (size_t i = 0; i < n; ++i) {
        pn_clip_cursor_reset(&cur[i]);
        t[i] = 0.37f * float(i);  // per-NPC offset
        pn_clip_sample(&c, t[i], 1, &cur[i], &v[i], nullptr);
    }
    for (auto _ : state) {
        for (size_t i = 0; i < n; ++i) {
            t[i] += kDt;
            if (t[i] >= 60.f) t[i] -= 60.f;
            pn_clip_sample(&c, t[i], 1, &cur[i], &v[i], nullptr);
        }
        benchmark::DoNotOptimize(v.data());
        benchmark::ClobberMemory();
    }
    per_npc(state, n);
}

// The same without a cursor: every sample decodes its segment's four control points.
void BM_ClipSampleNoCursor(benchmark::State& state) {
    const pn_clip& c = clip(PN_BREATH_REST);
    const size_t n = size_t(state.range(0));
    std::vector<float> t(n), v(n);
    for (size_t i = 0; i < n; ++i) t[i] = 0.37f * float(i);
    for (auto _ : state) {
        for (size_t i = 0; i < n; ++i) {
            t[i] += kDt;
            if (t[i] >= 60.f) t[i] -= 60.f;
            pn_clip_sample(&c, t[i], 1, nullptr, &v[i], nullptr);
        }
        benchmark::DoNotOptimize(v.data());
        benchmark::ClobberMemory();
    }
    per_npc(state, n);
}

// Random seeks with a cursor (segment changes nearly every sample).
void BM_ClipSampleRandomSeek(benchmark::State& state) {
    const pn_clip& c = clip(PN_BREATH_REST);
    const size_t n = 4096;
    std::vector<float> t(n);
    uint32_t x = 12345;
    for (float& ti : t) {
        x ^= x << 13, x ^= x >> 17, x ^= x << 5;
        ti = float(x % 60000u) * 1e-3f;
    }
    pn_clip_cursor cur;
    pn_clip_cursor_reset(&cur);
    float v = 0;
    for (auto _ : state) {
        for (size_t i = 0; i < n; ++i) {
            pn_clip_sample(&c, t[i], 1, &cur, &v, nullptr);
            benchmark::DoNotOptimize(v);
        }
    }
    per_npc(state, n);
}

void npc_crowd(std::vector<pn_breath_npc>& npc, size_t n, const pn_clip* c) {
    npc.resize(n);
    for (size_t i = 0; i < n; ++i) {
        pn_breath_npc_init(&npc[i], uint32_t(i + 1));
        if (c && pn_breath_npc_play_clip(&npc[i], c, 0.37f * float(i), 0.f, 1) != PN_OK) std::abort();
    }
}

// pn_breath_npc_update playing a clip: time advance, wrap, warm-cursor sample, share,
// controls and event reporting.
void BM_NpcUpdateClip(benchmark::State& state) {
    const pn_clip& c = clip(PN_BREATH_REST);
    const size_t n = size_t(state.range(0));
    std::vector<pn_breath_npc> npc;
    npc_crowd(npc, n, &c);
    pn_breath_output out{};
    pn_breath_event ev[4];
    for (auto _ : state) {
        for (size_t i = 0; i < n; ++i) {
            pn_breath_npc_update(&npc[i], nullptr, kDt, &out, ev, 4);
            benchmark::DoNotOptimize(out);
        }
    }
    per_npc(state, n);
}

// pn_breath_npc_update with the procedural generator, per named state.
void BM_NpcUpdateProcedural(benchmark::State& state) {
    const pn_breath_state st = pn_breath_state(state.range(0));
    const size_t n = size_t(state.range(1));
    pn_breath_params p;
    pn_breath_params_preset(st, &p);
    static const pn_speech_phrase phrases[] = {{1.f, 3.f}, {5.f, 2.5f}, {8.5f, 4.f}, {14.f, 3.f}};
    if (st == PN_BREATH_SPEECH) p.phrases = phrases, p.phrase_count = 4;
    std::vector<pn_breath_npc> npc;
    npc_crowd(npc, n, nullptr);
    pn_breath_output out{};
    pn_breath_event ev[4];
    for (auto _ : state) {
        for (size_t i = 0; i < n; ++i) {
            pn_breath_npc_update(&npc[i], &p, kDt, &out, ev, 4);
            benchmark::DoNotOptimize(out);
        }
    }
    state.SetLabel(st == PN_BREATH_SINUSOID ? "sinusoid" : st == PN_BREATH_REST ? "rest" : st == PN_BREATH_EXERTION ? "exertion" : st == PN_BREATH_SPEECH ? "speech" : "other");
    per_npc(state, n);
}

// The update while always crossfading clip -> procedural (both sources evaluated).
void BM_NpcUpdateCrossfade(benchmark::State& state) {
    const pn_clip& c = clip(PN_BREATH_DEEP);
    const size_t n = size_t(state.range(0));
    pn_breath_params p;
    pn_breath_params_preset(PN_BREATH_REST, &p);
    std::vector<pn_breath_npc> npc;
    npc_crowd(npc, n, &c);
    for (auto& k : npc) pn_breath_npc_play_procedural(&k, 1e6f);  // a fade that never ends
    pn_breath_output out{};
    for (auto _ : state) {
        for (size_t i = 0; i < n; ++i) {
            pn_breath_npc_update(&npc[i], &p, kDt, &out, nullptr, 0);
            benchmark::DoNotOptimize(out);
        }
    }
    per_npc(state, n);
}

}  // namespace

BENCHMARK(BM_ClipSampleWarm)->ArgName("npc")->Arg(1)->Arg(1000)->Arg(10000);
BENCHMARK(BM_ClipSampleNoCursor)->ArgName("npc")->Arg(1000);
BENCHMARK(BM_ClipSampleRandomSeek);
BENCHMARK(BM_NpcUpdateClip)->ArgName("npc")->Arg(1000)->Arg(10000);
BENCHMARK(BM_NpcUpdateProcedural)
    ->ArgNames({"state", "npc"})
    ->Args({PN_BREATH_SINUSOID, 1000})
    ->Args({PN_BREATH_REST, 1000})
    ->Args({PN_BREATH_REST, 10000})
    ->Args({PN_BREATH_EXERTION, 1000})
    ->Args({PN_BREATH_SPEECH, 1000});
BENCHMARK(BM_NpcUpdateCrossfade)->ArgName("npc")->Arg(1000);

BENCHMARK_MAIN();
