// Runtime benchmarks: the evaluation paths side by side on a 10,000-vertex character with
// M = 20 bases and 35% of its vertices affected, plus the machine's limits (triad bandwidth,
// FMA throughput, memcpy), and a roofline table printed after the runs. The same binary also
// times BreathSCAPE's per-frame Poisson solve against the runtime on the default model's bake
// (bench_scape.cpp, built with the baker), and prints their ratio with the targets.
//
// Which wins where: AVX-512 wins every kernel on x86-64 that has it, then AVX2+FMA; SSE2 is the baseline
// fallback; int16 storage halves the bytes of float32 and wins once the bases leave L1;
// batching wins when several NPCs share an asset (basis values converted once per 4 NPCs).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "pneuma/baker/baked_writer.hpp"
#include "pneuma/baker/io.hpp"
#include "pneuma/baker/synthetic_asset.hpp"
#include "pneuma/pneuma.h"

namespace pneuma_bench {
void triad(float* a, const float* b, const float* c, float s, size_t n);
float fma_peak(size_t iterations, float seed);
void triad_avx512(float* a, const float* b, const float* c, float s, size_t n);
float fma_peak_avx512(size_t iterations, float seed);
}  // namespace pneuma_bench

namespace {

struct Character {
    pneuma::baker::RawBaked raw;
    std::vector<float> rest;
    pneuma::baker::AlignedBytes bytes;
    pn_baked baked{};
    std::vector<float> dense_vertex_major;  // [v][m][3] for the naive loop
};

Character& character(uint32_t storage) {
    static std::map<uint32_t, Character> cache;
    auto it = cache.find(storage);
    if (it != cache.end()) return it->second;
    Character& c = cache[storage];
    pneuma::baker::SyntheticAssetOptions o;
    o.vertex_count = 10000;
    o.basis_count = 20;
    o.affected_fraction = 0.35f;
    c.raw = pneuma::baker::make_synthetic_baked(o, &c.rest);
    pneuma::baker::BakeWriteOptions wo;
    wo.storage = storage;
    wo.order_by_importance = false;
    std::vector<uint8_t> out;
    if (!pneuma::baker::write_baked(c.raw, wo, out)) std::abort();
    c.bytes = pneuma::baker::AlignedBytes(out.data(), out.size());
    if (pn_baked_load(c.bytes.data(), c.bytes.size(), &c.baked) != PN_OK) std::abort();
    const uint32_t N = c.raw.vertex_count, M = (uint32_t)c.raw.bases.size();
    c.dense_vertex_major.resize(size_t(N) * M * 3);
    for (uint32_t v = 0; v < N; ++v)
        for (uint32_t m = 0; m < M; ++m)
            for (int k = 0; k < 3; ++k) c.dense_vertex_major[(size_t(v) * M + m) * 3 + k] = c.raw.bases[m][size_t(v) * 3 + k];
    return c;
}

void set_counters(benchmark::State& st, double bytes, double madds, double items = 1) {
    st.counters["bytes"] = bytes;
    st.counters["madds"] = madds;
    st.SetItemsProcessed(int64_t(st.iterations() * items));
    st.SetBytesProcessed(int64_t(st.iterations() * bytes));
}

double basis_bytes(const pn_baked& b, uint32_t k) {
    return double(k) * 3 * b.info->padded_count * (b.info->storage == PN_STORAGE_INT16 ? 2 : 4);
}

bool use_isa(benchmark::State& st, pn_isa isa) {
    if (pn_set_isa(isa) != PN_OK) {
        st.SkipWithError("kernel set not supported on this CPU/build");
        return false;
    }
    return true;
}

// The naive baseline: dense float32, every vertex, vertex-major bases, no sparsity, no SIMD
// beyond what the compiler finds by itself.
void BM_NaiveDense(benchmark::State& st) {
    Character& c = character(PN_STORAGE_FLOAT32);
    const uint32_t N = c.raw.vertex_count, M = 20;
    std::vector<float> w(M), out(size_t(N) * 3);
    pn_weights(&c.baked, 0.6f, 1.f, w.data(), M);
    for (auto _ : st) {
        for (uint32_t v = 0; v < N; ++v) {
            float x = 0, y = 0, z = 0;
            const float* u = &c.dense_vertex_major[size_t(v) * M * 3];
            for (uint32_t m = 0; m < M; ++m) {
                x += w[m] * u[m * 3];
                y += w[m] * u[m * 3 + 1];
                z += w[m] * u[m * 3 + 2];
            }
            out[size_t(v) * 3] = c.rest[size_t(v) * 3] + x;
            out[size_t(v) * 3 + 1] = c.rest[size_t(v) * 3 + 1] + y;
            out[size_t(v) * 3 + 2] = c.rest[size_t(v) * 3 + 2] + z;
        }
        benchmark::DoNotOptimize(out.data());
        benchmark::ClobberMemory();
    }
    set_counters(st, double(N) * M * 12 + double(N) * 24, double(N) * M * 3);
}

// Sparse evaluation (affected deltas only) for a kernel set and storage.
void BM_Sparse(benchmark::State& st) {
    const pn_isa isa = (pn_isa)st.range(0);
    const uint32_t storage = (uint32_t)st.range(1), k = (uint32_t)st.range(2);
    if (!use_isa(st, isa)) return;
    Character& c = character(storage);
    const uint32_t A = pn_baked_affected_count(&c.baked);
    std::vector<float> w(20), out(size_t(A) * 3);
    pn_weights(&c.baked, 0.6f, 1.f, w.data(), 20);
    for (auto _ : st) {
        pn_evaluate_sparse(&c.baked, w.data(), k, 0, out.data(), 12, A);
        benchmark::DoNotOptimize(out.data());
        benchmark::ClobberMemory();
    }
    set_counters(st, basis_bytes(c.baked, k) + double(A) * 12, double(k) * 3 * A);
    pn_set_isa(PN_ISA_AUTO);
}

// Dense evaluation onto rest positions: the vertex buffer an engine uploads.
void BM_DenseRest(benchmark::State& st) {
    const pn_isa isa = (pn_isa)st.range(0);
    if (!use_isa(st, isa)) return;
    Character& c = character(PN_STORAGE_INT16);
    const uint32_t N = c.raw.vertex_count, A = pn_baked_affected_count(&c.baked);
    std::vector<float> w(20), out(size_t(N) * 3);
    pn_weights(&c.baked, 0.6f, 1.f, w.data(), 20);
    pn_eval_job job{&c.baked, w.data(), 20, 0, c.rest.data(), 12, out.data(), 12, N};
    for (auto _ : st) {
        pn_evaluate(&job);
        benchmark::DoNotOptimize(out.data());
        benchmark::ClobberMemory();
    }
    set_counters(st, basis_bytes(c.baked, 20) + double(N) * 24, 20.0 * 3 * A);
    pn_set_isa(PN_ISA_AUTO);
}

// Collapsed A + v B (fixed s) against a memcpy of the same output.
void BM_Collapsed(benchmark::State& st) {
    Character& c = character(PN_STORAGE_INT16);
    const uint32_t A = pn_baked_affected_count(&c.baked);
    std::vector<float> a(size_t(A) * 3), b(size_t(A) * 3), out(size_t(A) * 3);
    pn_collapse(&c.baked, 0.6f, 20, a.data(), b.data(), A);
    float v = 0.5f;
    for (auto _ : st) {
        pn_evaluate_collapsed(a.data(), b.data(), v, out.data(), out.size());
        benchmark::DoNotOptimize(out.data());
        benchmark::ClobberMemory();
    }
    set_counters(st, double(A) * 36, double(A) * 3);
}

void BM_MemcpyOutput(benchmark::State& st) {
    Character& c = character(PN_STORAGE_INT16);
    const uint32_t A = pn_baked_affected_count(&c.baked);
    std::vector<float> src(size_t(A) * 3, 1.f), out(size_t(A) * 3);
    for (auto _ : st) {
        std::memcpy(out.data(), src.data(), out.size() * 4);
        benchmark::DoNotOptimize(out.data());
        benchmark::ClobberMemory();
    }
    set_counters(st, double(A) * 24, 0);
}

// Batched: npc characters in one pass over the bases; items = NPCs.
void BM_Batch(benchmark::State& st) {
    const uint32_t npc = (uint32_t)st.range(0);
    Character& c = character(PN_STORAGE_INT16);
    const uint32_t A = pn_baked_affected_count(&c.baked);
    std::vector<float> w(size_t(npc) * 20), out(size_t(npc) * A * 3);
    for (uint32_t n = 0; n < npc; ++n) pn_weights(&c.baked, n / 64.f, 0.5f + n * 0.01f, &w[n * 20], 20);
    for (auto _ : st) {
        pn_evaluate_batch(&c.baked, w.data(), 20, 20, npc, out.data(), 12, size_t(A) * 12);
        benchmark::DoNotOptimize(out.data());
        benchmark::ClobberMemory();
    }
    set_counters(st, basis_bytes(c.baked, 20) + double(npc) * A * 12, double(npc) * 20 * 3 * A, npc);
}

// The same NPCs as separate single calls; items = NPCs.
void BM_SingleCalls(benchmark::State& st) {
    const uint32_t npc = (uint32_t)st.range(0);
    Character& c = character(PN_STORAGE_INT16);
    const uint32_t A = pn_baked_affected_count(&c.baked);
    std::vector<float> w(size_t(npc) * 20), out(size_t(npc) * A * 3);
    for (uint32_t n = 0; n < npc; ++n) pn_weights(&c.baked, n / 64.f, 0.5f + n * 0.01f, &w[n * 20], 20);
    for (auto _ : st) {
        for (uint32_t n = 0; n < npc; ++n) pn_evaluate_sparse(&c.baked, &w[n * 20], 20, 0, &out[size_t(n) * A * 3], 12, A);
        benchmark::DoNotOptimize(out.data());
        benchmark::ClobberMemory();
    }
    set_counters(st, npc * (basis_bytes(c.baked, 20) + double(A) * 12), double(npc) * 20 * 3 * A, npc);
}

void BM_Weights(benchmark::State& st) {
    Character& c = character(PN_STORAGE_INT16);
    float w[20];
    float s = 0.3f;
    for (auto _ : st) {
        pn_weights(&c.baked, s, 1.2f, w, 20);
        benchmark::DoNotOptimize(w);
        s = s > 0.9f ? 0.1f : s + 0.01f;
    }
    set_counters(st, 0, 0);
}

// Machine limits. Triad at the working-set size of the single-character kernel (the bases
// and output sit in L2 during a per-frame call) and at DRAM size, for reference.
void BM_Triad(benchmark::State& st) {
    if (!__builtin_cpu_supports("avx2") || !__builtin_cpu_supports("fma")) {
        st.SkipWithError("no AVX2+FMA");
        return;
    }
    const size_t n = (size_t)st.range(0) / 12;  // total bytes over 3 arrays
    std::vector<float> a(n), b(n, 1.f), c(n, 2.f);
    for (auto _ : st) {
        pneuma_bench::triad(a.data(), b.data(), c.data(), 0.5f, n);
        benchmark::DoNotOptimize(a.data());
        benchmark::ClobberMemory();
    }
    set_counters(st, double(n) * 12, double(n));
}

void BM_FmaPeak(benchmark::State& st) {
    if (!__builtin_cpu_supports("avx2") || !__builtin_cpu_supports("fma")) {
        st.SkipWithError("no AVX2+FMA");
        return;
    }
    const size_t iters = 100000;
    for (auto _ : st) benchmark::DoNotOptimize(pneuma_bench::fma_peak(iters, 1.f));
    set_counters(st, 0, double(iters) * 80);
}

// The same limits with 512-bit vectors (the AVX-512 kernels' roofline).
void BM_Triad512(benchmark::State& st) {
    if (!__builtin_cpu_supports("avx512f")) {
        st.SkipWithError("no AVX-512F");
        return;
    }
    const size_t n = (size_t)st.range(0) / 12;
    std::vector<float> a(n), b(n, 1.f), c(n, 2.f);
    for (auto _ : st) {
        pneuma_bench::triad_avx512(a.data(), b.data(), c.data(), 0.5f, n);
        benchmark::DoNotOptimize(a.data());
        benchmark::ClobberMemory();
    }
    set_counters(st, double(n) * 12, double(n));
}

void BM_FmaPeak512(benchmark::State& st) {
    if (!__builtin_cpu_supports("avx512f")) {
        st.SkipWithError("no AVX-512F");
        return;
    }
    const size_t iters = 100000;
    for (auto _ : st) benchmark::DoNotOptimize(pneuma_bench::fma_peak_avx512(iters, 1.f));
    set_counters(st, 0, double(iters) * 160);
}

constexpr int kI16 = PN_STORAGE_INT16, kF32 = PN_STORAGE_FLOAT32;

// "fastest" (the fastest of the repetitions) is computed for every benchmark: the machine
// limits always use it (a limit is a maximum, so load from other processes loosens the
// bounds less than with medians), the kernels use their medians in the table and both in
// the targets (the fastest repetition is the least disturbed on a shared machine).
double fastest(const std::vector<double>& v) { return v.empty() ? 0.0 : *std::min_element(v.begin(), v.end()); }

BENCHMARK(BM_NaiveDense)->ComputeStatistics("fastest", fastest);
BENCHMARK(BM_Sparse)
    ->ArgNames({"isa", "storage", "k"})
    ->Args({PN_ISA_SCALAR, kI16, 20})
    ->Args({PN_ISA_SSE2, kI16, 20})
    ->Args({PN_ISA_AVX2, kI16, 20})
    ->Args({PN_ISA_AVX512, kI16, 20})
    ->Args({PN_ISA_NEON, kI16, 20})
    ->Args({PN_ISA_SCALAR, kF32, 20})
    ->Args({PN_ISA_SSE2, kF32, 20})
    ->Args({PN_ISA_AVX2, kF32, 20})
    ->Args({PN_ISA_AVX512, kF32, 20})
    ->Args({PN_ISA_NEON, kF32, 20})
    ->Args({PN_ISA_AUTO, kI16, 5})
    ->ComputeStatistics("fastest", fastest);
BENCHMARK(BM_DenseRest)->ArgName("isa")->Arg(PN_ISA_SCALAR)->Arg(PN_ISA_SSE2)->Arg(PN_ISA_AVX2)->Arg(PN_ISA_AVX512)->Arg(PN_ISA_NEON)->ComputeStatistics("fastest", fastest);
BENCHMARK(BM_Collapsed)->ComputeStatistics("fastest", fastest);
BENCHMARK(BM_MemcpyOutput)->ComputeStatistics("fastest", fastest);
BENCHMARK(BM_Batch)->ArgName("npc")->Arg(1)->Arg(8)->Arg(64)->ComputeStatistics("fastest", fastest);
BENCHMARK(BM_SingleCalls)->ArgName("npc")->Arg(64)->ComputeStatistics("fastest", fastest);
BENCHMARK(BM_Weights)->ComputeStatistics("fastest", fastest);
BENCHMARK(BM_Triad)->ArgName("bytes")->Arg(512 << 10)->Arg(96 << 20)->ComputeStatistics("fastest", fastest);
BENCHMARK(BM_FmaPeak)->ComputeStatistics("fastest", fastest);
BENCHMARK(BM_Triad512)->ArgName("bytes")->Arg(512 << 10)->ComputeStatistics("fastest", fastest);
BENCHMARK(BM_FmaPeak512)->ComputeStatistics("fastest", fastest);

// Collects every run so the roofline table can be printed after the console output.
class Collector : public benchmark::ConsoleReporter {
public:
    struct Row {
        double seconds_per_call = 0, bytes = 0, madds = 0, items = 1;
        bool error = false;
    };
    std::map<std::string, Row> rows;       // kernels: median repetition; limits: fastest
    std::map<std::string, Row> fast_rows;  // every benchmark: fastest repetition
    std::vector<std::string> order;
    // PNEUMA_BENCH_TIME=cpu: the roofline uses CPU time instead of wall time (on a shared
    // machine, wall time also counts the slices other processes ran in).
    bool use_cpu_time = [] { const char* e = std::getenv("PNEUMA_BENCH_TIME"); return e && std::string(e) == "cpu"; }();
    void ReportRuns(const std::vector<Run>& runs) override {
        ConsoleReporter::ReportRuns(runs);
        for (const Run& r : runs) {
            const std::string name = r.run_name.str();
            const bool limit = name.rfind("BM_Triad", 0) == 0 || name.rfind("BM_FmaPeak", 0) == 0;
            const bool agg = r.run_type == Run::RT_Aggregate;
            if (agg && r.aggregate_name != "median" && r.aggregate_name != "fastest") continue;
            const bool to_fast = !agg || r.aggregate_name == "fastest";
            const bool to_main = !agg || r.aggregate_name == (limit ? "fastest" : "median");
            Row row;
            row.error = r.error_occurred;
            if (!row.error && r.iterations > 0) {
                // Aggregates keep the per-repetition iteration count, so this is the median (or
                // fastest) per call too.
                row.seconds_per_call = (use_cpu_time ? r.cpu_accumulated_time : r.real_accumulated_time) / double(r.iterations);
                auto get = [&](const char* k) { auto it = r.counters.find(k); return it == r.counters.end() ? 0.0 : double(it->second); };
                row.bytes = get("bytes");
                row.madds = get("madds");
            }
            if (!rows.count(name) && !fast_rows.count(name)) order.push_back(name);
            if (to_main) rows[name] = row;
            if (to_fast) fast_rows[name] = row;
        }
    }
};

std::string isa_label(const std::string& name) {
    static const char* names[] = {"scalar", "sse2", "avx2", "neon", "avx512"};
    std::string out = name;
    const size_t auto_at = out.find("isa:255");
    if (auto_at != std::string::npos) out.replace(auto_at, 7, "isa:auto");
    for (int i = 0; i < 5; ++i) {
        const std::string key = "isa:" + std::to_string(i);
        const size_t at = out.find(key);
        if (at != std::string::npos) out.replace(at, key.size(), std::string("isa:") + names[i]);
    }
    return out;
}

}  // namespace

int main(int argc, char** argv) {
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
    Collector rep;
    benchmark::RunSpecifiedBenchmarks(&rep);
    benchmark::Shutdown();

    auto find = [&](const std::string& n) -> const Collector::Row* {
        auto it = rep.rows.find(n);
        return it == rep.rows.end() || it->second.error ? nullptr : &it->second;
    };
    const Collector::Row* tri = find("BM_Triad/bytes:524288");
    const Collector::Row* dram = find("BM_Triad/bytes:100663296");
    const Collector::Row* fma = find("BM_FmaPeak");
    const Collector::Row* tri512 = find("BM_Triad512/bytes:524288");
    const Collector::Row* fma512 = find("BM_FmaPeak512");
    if (!tri || !fma) {
        std::printf("\n(roofline table needs BM_Triad/bytes:524288 and BM_FmaPeak in the same run)\n");
        return 0;
    }
    struct Limits {
        double bw = 0, madd_rate = 0;
        double bound(const Collector::Row& r) const { return std::max(r.bytes / bw, r.madds / madd_rate); }
    };
    const Limits l2{tri->bytes / tri->seconds_per_call, fma->madds / fma->seconds_per_call};
    // The widest ISA's limits: the larger of the 256- and 512-bit measurements (a bound must
    // not be looser than the fastest code this machine runs).
    const bool have512 = tri512 && fma512;
    const Limits l5 = have512 ? Limits{std::max(l2.bw, tri512->bytes / tri512->seconds_per_call),
                                       std::max(l2.madd_rate, fma512->madds / fma512->seconds_per_call)}
                              : l2;
    std::printf("\nMachine limits (AVX2): triad %.1f GB/s at 512 KiB (kernel working set), %s; FMA %.1f G multiply-adds/s\n",
                l2.bw / 1e9, dram ? (std::to_string(dram->bytes / dram->seconds_per_call / 1e9).substr(0, 5) + " GB/s at 96 MiB (DRAM)").c_str() : "DRAM triad not run",
                l2.madd_rate / 1e9);
    if (have512)
        std::printf("Machine limits (AVX-512): triad %.1f GB/s at 512 KiB; FMA %.1f G multiply-adds/s (widest: max of both)\n",
                    tri512->bytes / tri512->seconds_per_call / 1e9, fma512->madds / fma512->seconds_per_call / 1e9);
    else
        std::printf("Machine limits (AVX-512): not measured (CPU without AVX-512F); the widest bound is the AVX2 one\n");
    std::printf("Times: %s (PNEUMA_BENCH_TIME=cpu selects CPU time); kernels: median repetition, limits: fastest.\n",
                rep.use_cpu_time ? "CPU time per call" : "wall time per call");
    std::printf("Roofline bound = max(bytes / triad bandwidth, multiply-adds / FMA rate); fraction = bound / measured;\n"
                "'avx2' columns use the AVX2 limits, 'widest' columns the widest ISA's limits.\n\n");
    std::printf("%-44s %12s %8s %8s %11s %6s %11s %6s\n", "benchmark", "time/call", "KiB", "Mmadds", "bound avx2", "frac",
                "bound wide", "frac");
    for (const std::string& n : rep.order) {
        const Collector::Row& r = rep.rows[n];
        if (r.error || n.rfind("BM_Triad", 0) == 0 || n.rfind("BM_FmaPeak", 0) == 0 || n.rfind("BM_Weights", 0) == 0 ||
            n.rfind("BM_Scape", 0) == 0)  // BreathSCAPE's rows: their ratios below
            continue;
        const double b2 = l2.bound(r), b5 = l5.bound(r);
        std::printf("%-44s %10.2f us %8.1f %8.3f %8.2f us %5.0f%% %8.2f us %5.0f%%\n", isa_label(n).c_str(),
                    r.seconds_per_call * 1e6, r.bytes / 1024, r.madds / 1e6, b2 * 1e6, 100 * b2 / r.seconds_per_call,
                    b5 * 1e6, 100 * b5 / r.seconds_per_call);
    }
    // Targets of the runtime issue, as ratios within this one run: once with the kernels'
    // medians, once with their fastest repetitions (the limits are the fastest in both).
    auto targets = [&](const std::map<std::string, Collector::Row>& R, const char* label) {
        auto find = [&](const std::string& n) -> const Collector::Row* {
            auto it = R.find(n);
            return it == R.end() || it->second.error ? nullptr : &it->second;
        };
        // The best single-character path is the fastest full (k = 20) sparse evaluation over the
        // SIMD sets and storages.
        auto t = [&](const char* n) { const Collector::Row* r = find(n); return r ? r->seconds_per_call : 0.0; };
        const double naive = t("BM_NaiveDense");
        std::string best_name;
        double best = 0;
        for (const char* n : {"BM_Sparse/isa:2/storage:1/k:20", "BM_Sparse/isa:2/storage:0/k:20", "BM_Sparse/isa:4/storage:1/k:20",
                              "BM_Sparse/isa:4/storage:0/k:20"}) {
            const double x = t(n);
            if (x > 0 && (best == 0 || x < best)) best = x, best_name = n;
        }
        std::printf("\nTargets (ratios measured in this run, %s):\n", label);
        if (best > 0) {
            const Collector::Row& r = R.at(best_name);
            std::printf("  best single-character path (%s): %.0f%% of its roofline bound at the widest ISA's limits, %.0f%% at the AVX2 limits (target >= 70%%)\n",
                        isa_label(best_name).c_str(), 100 * l5.bound(r) / best, 100 * l2.bound(r) / best);
            std::printf("  every full sparse path at the widest limits:");
            for (const char* n : {"BM_Sparse/isa:2/storage:1/k:20", "BM_Sparse/isa:4/storage:1/k:20", "BM_Sparse/isa:2/storage:0/k:20",
                                  "BM_Sparse/isa:4/storage:0/k:20"})
                if (const Collector::Row* f = find(n))
                    std::printf(" %s %.0f%%", isa_label(n).c_str() + 10, 100 * l5.bound(*f) / f->seconds_per_call);
            std::printf("\n");
            std::printf("  best single-character path vs naive dense loop: %.1fx faster (target >= 10x)\n", naive / best);
        }
        if (t("BM_Collapsed") > 0 && t("BM_MemcpyOutput") > 0)
            std::printf("  collapsed A + v*B vs memcpy of its output: %.2fx the memcpy time (target <= 1.5x)\n", t("BM_Collapsed") / t("BM_MemcpyOutput"));
        if (t("BM_Batch/npc:64") > 0 && t("BM_SingleCalls/npc:64") > 0)
            std::printf("  batched 64 NPCs vs 64 single calls: %.2fx less per NPC (target >= 1.5x)\n", t("BM_SingleCalls/npc:64") / t("BM_Batch/npc:64"));
        // bench_scape.cpp: BreathSCAPE's per-frame solve against the runtime on the same bake.
        const double fast = t("BM_ScapeRuntime/isa:255/bases:0"), scalar = t("BM_ScapeRuntime/isa:0/bases:0");
        const double nine = t("BM_ScapeRuntime/isa:255/bases:9");
        for (const char* n : {"BM_ScapeFrame", "BM_ScapeReconstruct"}) {
            const double scape = t(n);
            if (scape <= 0 || fast <= 0) continue;
            std::printf("  %s (%.0f us) vs the runtime on its bake: %.0fx the fastest kernel set (%.2f us)", n, scape * 1e6, scape / fast, fast * 1e6);
            if (scalar > 0) std::printf(", %.0fx the scalar one (%.1f us)", scape / scalar, scalar * 1e6);
            std::printf(" (target >= 500x)");
            if (nine > 0) std::printf("; %.0fx the fastest set on 9 bases (%.2f us)", scape / nine, nine * 1e6);
            std::printf("\n");
        }
    };
    targets(rep.rows, "kernel medians");
    targets(rep.fast_rows, "kernels' fastest repetitions");
    return 0;
}
