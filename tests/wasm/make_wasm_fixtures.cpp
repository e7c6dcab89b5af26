// Writes the native side of the WebAssembly tests (tests/wasm/runtime_test.mjs): assets made by
// the native baker_core, and what the native runtime's scalar reference computes on them, so
// that node can run the same inputs through the wasm build and compare.
//   pneuma_wasm_fixtures OUT_DIR [RECORDING.csv]
// OUT_DIR/fixtures.json lists every case; float results are little-endian float32 .bin files.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "../support.hpp"
#include "pneuma/baker/clip.hpp"
#include "pneuma/baker/io.hpp"
#include "pneuma/clip.h"

namespace {

using nlohmann::json;
namespace pb = pneuma::baker;

struct Writer {
    std::string dir;
    bool ok = true;
    void bytes(const std::string& name, std::span<const uint8_t> b) {
        if (pb::Status s = pb::write_file_atomic(dir + "/" + name, b); !s) {
            std::fprintf(stderr, "%s\n", s.message().c_str());
            ok = false;
        }
    }
    void floats(const std::string& name, const std::vector<float>& f) {
        bytes(name, std::span<const uint8_t>((const uint8_t*)f.data(), f.size() * 4));
    }
    void text(const std::string& name, const std::string& t) {
        bytes(name, std::span<const uint8_t>((const uint8_t*)t.data(), t.size()));
    }
};

const float kPoints[][2] = {{-0.5f, -5.f}, {0.f, -1.f}, {0.33f, 0.7f}, {1.f, 3.f}, {2.f, 9.f}};

// Random assets (as tests/test_simd.cpp makes them) with edge affected counts, both storages:
// native scalar sparse, dense (rest + delta), normal and batch results.
json evaluation_cases(Writer& w) {
    json list = json::array();
    pn_set_isa(PN_ISA_SCALAR);
    int id = 0;
    for (uint32_t storage : {PN_STORAGE_INT16, PN_STORAGE_FLOAT32})
        for (uint32_t affected : {0u, 1u, 3u, 31u, 32u, 33u, 65u, 1000u}) {
            pneuma_test::Asset a;
            const uint32_t N = 1200, M = 7;
            if (!pneuma_test::make_random_asset(a, N, affected, M, storage, affected * 31 + storage, true, true)) {
                std::fprintf(stderr, "make_random_asset failed\n");
                w.ok = false;
                return list;
            }
            const std::string name = "random_" + std::to_string(id++);
            w.bytes(name + ".pnb", a.bytes.span());
            w.floats(name + "_rest.bin", a.rest);
            json cases = json::array();
            std::vector<float> out;
            for (auto& p : kPoints)
                for (uint32_t k : {M, 3u, 0u}) {
                    std::vector<float> wts(M), sp(size_t(affected) * 3), de(size_t(N) * 3), nn(size_t(affected) * 3);
                    pn_weights(&a.baked, p[0], p[1], wts.data(), M);
                    pn_evaluate_sparse(&a.baked, wts.data(), k, 0, sp.data(), 12, affected);
                    pn_evaluate_sparse(&a.baked, wts.data(), k, PN_EVAL_NORMALS, nn.data(), 12, affected);
                    pn_eval_job job{&a.baked, wts.data(), k, 0, a.rest.data(), 12, de.data(), 12, N};
                    pn_evaluate(&job);
                    // tests/test_simd.cpp's stated bound, with each basis's own size (no floor);
                    // the dense check adds the rest's rounding (runtime_test.mjs).
                    double bound = 0;
                    for (uint32_t m = 0; m < k; ++m) bound += std::fabs(wts[m]) * a.baked.basis_info[m].max_abs_m;
                    bound = 1e-6 * bound + 1e-12;
                    json c = {{"s", p[0]}, {"v", p[1]}, {"k", k}, {"bound", bound}, {"offset", out.size()}};
                    for (auto* v : {&wts, &sp, &nn, &de}) out.insert(out.end(), v->begin(), v->end());
                    cases.push_back(c);
                }
            w.floats(name + "_expected.bin", out);
            list.push_back({{"asset", name + ".pnb"}, {"rest", name + "_rest.bin"}, {"expected", name + "_expected.bin"},
                            {"vertices", N}, {"affected", affected}, {"bases", M}, {"storage", storage}, {"cases", cases}});
        }
    pn_set_isa(PN_ISA_AUTO);
    return list;
}

// A synthetic character with joints: weights, pose (both genders, intensities) over the range.
json pose_case(Writer& w) {
    pb::SyntheticAssetOptions o;
    o.vertex_count = 500;
    o.basis_count = 5;
    o.joint_count = 4;
    o.seed = 11;
    pneuma_test::Asset a;
    if (!pneuma_test::build(a, o)) return w.ok = false, json();
    w.bytes("synthetic.pnb", a.bytes.span());
    std::vector<float> out;
    json cases = json::array();
    const uint32_t J = pn_baked_joint_count(&a.baked);
    for (float v : {-2.f, -0.5f, 0.f, 1.f, 2.5f, 6.f})
        for (float g : {0.f, 0.5f, 1.f})
            for (float intensity : {0.f, 1.f, 1.7f}) {
                std::vector<float> q(size_t(J) * 4);
                pn_pose(&a.baked, 0.5f, v, g, intensity, q.data(), J);
                cases.push_back({{"v", v}, {"gender", g}, {"intensity", intensity}, {"offset", out.size()}});
                out.insert(out.end(), q.begin(), q.end());
            }
    w.floats("synthetic_pose.bin", out);
    json names = json::array();
    for (uint32_t j = 0; j < J; ++j) names.push_back(pn_baked_joint_name(&a.baked, j));
    return {{"asset", "synthetic.pnb"}, {"expected", "synthetic_pose.bin"}, {"joints", names}, {"cases", cases}};
}

// One NPC per scenario for 20 s at 60 Hz (v, s, pose intensity, event mask per frame): the
// procedural generator in two states, and a clip with a crossfade back to procedural.
json npc_cases(Writer& w, const std::string& clip_path) {
    pb::AlignedBytes clip_bytes;
    pn_clip clip{};
    if (!pb::read_file(clip_path, clip_bytes) || pn_clip_load(clip_bytes.data(), clip_bytes.size(), &clip) != PN_OK)
        return w.ok = false, json();
    json list = json::array();
    for (int scenario = 0; scenario < 3; ++scenario) {
        pn_breath_params p;
        pn_breath_params_preset(scenario == 1 ? PN_BREATH_EXERTION : PN_BREATH_REST, &p);
        pn_breath_npc npc;
        pn_breath_npc_init(&npc, 7 + scenario);
        npc.chest_share = 0.2f;
        npc.chest_share_weight = scenario == 2 ? 0.5f : 0.f;
        if (scenario == 2) pn_breath_npc_play_clip(&npc, &clip, 1.5f, 0.f, 1);
        std::vector<float> out;
        for (int f = 0; f < 1200; ++f) {
            if (scenario == 2 && f == 600) pn_breath_npc_play_procedural(&npc, 0.8f);
            pn_breath_output o;
            pn_breath_npc_update(&npc, &p, 1.f / 60.f, &o, nullptr, 0);
            out.insert(out.end(), {o.v, o.s, o.pose_intensity, (float)o.event_mask});
        }
        const std::string name = "npc_" + std::to_string(scenario) + ".bin";
        w.floats(name, out);
        list.push_back({{"state", scenario == 1 ? "exertion" : "rest"}, {"seed", 7 + scenario}, {"clip", scenario == 2},
                        {"share_weight", npc.chest_share_weight}, {"expected", name}});
    }
    return list;
}

// A spirometer flow recording as CSV text: 60 s at 100 Hz, 15 breaths/min, 0.5 L tidal volume,
// half-sine inspiration over 1.5 s, passive exponential expiration, a small offset and ripple
// (tests/doc_commands.py's session3.csv).
std::string flow_csv() {
    std::string csv = "time_s,flow (L/s)\n";
    char line[64];
    const double period = 4.0, ti = 1.5, vt = 0.5, tau = 0.5;
    for (int k = 0; k < 6000; ++k) {
        const double t = k / 100.0, ph = std::fmod(t, period);
        const double flow = ph < ti ? vt * M_PI / (2 * ti) * std::sin(M_PI * ph / ti)
                                    : -vt / tau * std::exp(-(ph - ti) / tau) / (1 - std::exp(-(period - ti) / tau));
        std::snprintf(line, sizeof line, "%.2f,%.5f\n", t, flow + 0.01 + 0.004 * std::sin(37.0 * t));
        csv += line;
    }
    return csv;
}

// The importer (pneuma-bake clip's calls) and the keyed-samples export, natively.
json clip_tool_cases(Writer& w, const std::string& recording) {
    json list = json::array();
    struct Rec {
        std::string name, text;
        float rate;
    };
    std::vector<Rec> recs = {{"flow.csv", flow_csv(), 0.f}};
    if (!recording.empty()) {
        pb::AlignedBytes b;
        if (pb::read_file(recording, b)) recs.push_back({"recording.csv", std::string((const char*)b.data(), b.size()), 100.f});
    }
    for (const Rec& r : recs) {
        w.text(r.name, r.text);
        pb::ClipImportOptions io;
        io.sample_rate_hz = r.rate;
        pb::ImportedRecording rec;
        pb::RawClip clip;
        std::vector<uint8_t> bytes;
        if (pb::Status s = pb::import_recording(r.text, r.name, io, rec); !s || !pb::build_clip(rec, r.name, {}, clip) ||
                                                                           !pb::write_clip(clip, bytes)) {
            std::fprintf(stderr, "native import of %s failed: %s\n", r.name.c_str(), s.message().c_str());
            w.ok = false;
            continue;
        }
        w.bytes(r.name + ".pnc", bytes);
        list.push_back({{"kind", "import"}, {"csv", r.name}, {"rate", r.rate}, {"native", r.name + ".pnc"}});
    }
    // Keyed samples: 12 s at 100 Hz, v and s varying, two events.
    pb::SampledTrajectory t;
    for (int k = 0; k <= 1200; ++k) {
        const double x = k / 100.0;
        t.volume_l.push_back(0.4 * std::sin(2 * M_PI * x / 4.0) + 0.1 * std::sin(2 * M_PI * x / 1.7));
        t.share.push_back(0.5 + 0.3 * std::sin(2 * M_PI * x / 12.0));
    }
    t.events = {{3.f, PN_EVENT_INHALE}, {5.f, PN_EVENT_EXHALE}, {7.f, PN_EVENT_INHALE}};
    t.source = "samples";
    t.generator = "pneuma studio (keyed trajectory)";  // what clip_tools.cpp passes
    pb::RawClip clip;
    std::vector<uint8_t> bytes;
    if (pb::Status s = pb::build_clip_from_samples(t, {}, clip); !s || !pb::write_clip(clip, bytes)) {
        std::fprintf(stderr, "native build_clip_from_samples failed: %s\n", s.message().c_str());
        w.ok = false;
    } else {
        // float64, as the page passes them
        w.bytes("samples_v.bin", std::span<const uint8_t>((const uint8_t*)t.volume_l.data(), t.volume_l.size() * 8));
        w.bytes("samples_s.bin", std::span<const uint8_t>((const uint8_t*)t.share.data(), t.share.size() * 8));
        w.bytes("samples.pnc", bytes);
        list.push_back({{"kind", "samples"}, {"v", "samples_v.bin"}, {"s", "samples_s.bin"}, {"rate", 100},
                        {"events", {{3, 0}, {5, 1}, {7, 0}}}, {"native", "samples.pnc"}});
    }
    return list;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 2) {
        std::fprintf(stderr, "usage: pneuma_wasm_fixtures OUT_DIR [RECORDING.csv]\n");
        return 2;
    }
    Writer w{argv[1]};
    std::error_code ec;
    std::filesystem::create_directories(w.dir, ec);
    json j;
    j["evaluation"] = evaluation_cases(w);
    j["pose"] = pose_case(w);
    j["npc"] = npc_cases(w, std::string(PNEUMA_TEST_DATA) + "/golden_clip_v1.pnc");
    j["clip_tools"] = clip_tool_cases(w, argc > 2 ? argv[2] : "");
    {  // the README benchmark's character (10,000 vertices, 20 bases, 35% moving) for bench/wasm_bench.mjs
        pneuma_test::Asset a;
        if (!pneuma_test::build(a, pb::SyntheticAssetOptions{})) w.ok = false;
        else w.bytes("bench_10k.pnb", a.bytes.span());
    }
    w.text("fixtures.json", j.dump(1));
    if (!w.ok) return 1;
    std::printf("wrote the wasm test fixtures into %s\n", w.dir.c_str());
    return 0;
}
