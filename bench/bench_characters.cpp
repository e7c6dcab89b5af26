// The runtime on real bakes (issue 18, item 3): the default body (the model's own template, exact
// path) and CesiumMan (../shared/data/characters, transfer path), each baked with the shipped
// default model twice, compressed (the bake's default: the character's own principal bases, the
// fewest within 0.05 mm) and uncompressed (--no-compress: the model's 20 components), so the
// ratio between the two comes from one run. Per call: pn_weights for one (s, v), then
// pn_evaluate_sparse of every moving vertex's delta, int16 bases, one thread, the fastest kernel
// set the CPU has. The label gives the bases, moving vertices and the .pnb's size.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "pneuma/baker/bake.hpp"
#include "pneuma/baker/io.hpp"
#include "pneuma/baker/learned_view.hpp"
#include "pneuma/pneuma.h"
#include "share_path.hpp"

namespace {

using namespace pneuma::baker;

constexpr float kS = 0.6f, kV = 1.f;  // as in bench_runtime.cpp and bench_scape.cpp

struct Bake {
    std::string error;  // why the case is skipped
    AlignedBytes pnb;
    pn_baked baked{};
};

const BreathingModelView* default_model(std::string& error) {
    static std::string why;
    static std::unique_ptr<BreathingModelView> m = [] {
        auto v = std::make_unique<BreathingModelView>();
        const std::string path = pneuma::tool::share_path("PNEUMA_DEFAULT_MODEL", "default_model.pnml");
        if (Status s = load_model_view(path, *v); !s) {
            why = "no default model (" + s.message() + "): build the target pneuma_default_model, or set PNEUMA_DEFAULT_MODEL";
            v.reset();
        }
        return v;
    }();
    error = why;
    return m.get();
}

std::string cesium_path() {
    const char* e = std::getenv("PNEUMA_SHARED_DATA");
    return (std::filesystem::path(e && *e ? e : PNEUMA_SHARED_DATA) / "characters" / "CesiumMan.glb").string();
}

// Baked once per (character, compressed), on the first case that needs it (the default body
// bakes in about 2 s, CesiumMan in about 3 s on the shared 2-vCPU machine; only the loops are timed).
Bake& bake(int character, bool compressed) {
    static std::map<int, Bake> cache;
    const int key = character * 2 + (compressed ? 1 : 0);
    if (auto it = cache.find(key); it != cache.end()) return it->second;
    Bake& b = cache[key];
    const BreathingModelView* m = default_model(b.error);
    if (!m) return b;
    Character ch;
    if (character == 0) {
        ch = character_from_vertices("default body", m->vertices, m->triangles);
    } else if (Status s = import_character(cesium_path(), {}, ch); !s) {
        b.error = s.message() + " (set PNEUMA_SHARED_DATA to the folder holding characters/CesiumMan.glb)";
        return b;
    }
    BakeOptions o;
    o.compress = compressed;
    BakeResult r;
    if (Status s = bake_character(*m, ch, o, {}, r); !s) {
        b.error = s.message();
        return b;
    }
    b.pnb = AlignedBytes(r.pnb.data(), r.pnb.size());
    if (pn_result e = pn_baked_load(b.pnb.data(), b.pnb.size(), &b.baked); e != PN_OK) b.error = pn_result_message(e);
    return b;
}

void BM_Character(benchmark::State& st) {
    const int character = (int)st.range(0);
    Bake& b = bake(character, st.range(1) != 0);
    if (!b.error.empty()) {
        st.SkipWithError(b.error.c_str());
        return;
    }
    const uint32_t M = pn_baked_basis_count(&b.baked), A = pn_baked_affected_count(&b.baked);
    st.SetLabel(std::string(character == 0 ? "default body" : "CesiumMan") + ", " + std::to_string(M) + " bases, " +
                std::to_string(A) + " moving vertices, " + pn_isa_name(pn_active_isa()) + ", .pnb " +
                std::to_string(b.pnb.size()) + " bytes");
    std::vector<float> w(M), out(size_t(A) * 3);
    for (auto _ : st) {
        pn_weights(&b.baked, kS, kV, w.data(), M);
        pn_evaluate_sparse(&b.baked, w.data(), M, 0, out.data(), 12, A);
        benchmark::DoNotOptimize(out.data());
        benchmark::ClobberMemory();
    }
    st.counters["bases"] = M;
    st.counters["pnb_bytes"] = (double)b.pnb.size();
}

BENCHMARK(BM_Character)
    ->ArgNames({"character", "compressed"})
    ->Args({0, 0})
    ->Args({0, 1})
    ->Args({1, 0})
    ->Args({1, 1})
    ->Unit(benchmark::kMicrosecond);

}  // namespace
