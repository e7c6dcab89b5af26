// The cost the runtime saves: BreathSCAPE's per-frame solve (paper eq. 4) against the runtime's
// evaluation of the same character's bake, on the shipped default model (issue 14, item 5).
//
// The character is the model's own template, baked by the exact path with default options
// (bake_character(view, character_from_vertices(...), {}, {}, result)): the .pnb an engine would
// ship for it. Both sides produce the character's vertex positions for one (s, v), one thread.
//
// The competitor is made as fast as it honestly is: the Poisson system is factored once at
// set-up, every buffer is reused, and a frame allocates nothing (BM_ScapeFrame). Per frame it
// must blend the model's M gradient bases for (s, v), build the right-hand side from the
// template's edges, and back-substitute: that is what the runtime replaces. It is not allowed
// to precompute one right-hand side (or one solution) per basis, because by the linearity of the
// solve that is the bake itself (U_m = Poisson(G_m)), and blending those is the runtime. At
// set-up it is checked to compute what the runtime computes (competitor_error_mm).
// BM_ScapeReconstruct times the library's BreathScape::reconstruct as it is (the reference the
// tests compare against: eq. 4 with the model's mean shape and pose, the breathing pose E(g, v)
// turning the parts, one solve), which allocates its buffers per call and blends in double per
// triangle.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "pneuma/baker/bake.hpp"
#include "pneuma/baker/breathscape.hpp"
#include "pneuma/baker/io.hpp"
#include "pneuma/baker/learned_view.hpp"
#include "pneuma/baker/model_file.hpp"
#include "pneuma/baker/poisson.hpp"
#include "pneuma/pneuma.h"
#include "share_path.hpp"

namespace {

using namespace pneuma::baker;

constexpr float kS = 0.6f, kV = 1.f;  // the (s, v) every case evaluates, as in bench_runtime.cpp

// Loaded and baked once, on the first case that runs (reading the 17.7 MB model and baking take
// about 4 s on the shared 2-vCPU machine; Google Benchmark times only the loops).
struct Scape {
    std::string path, error;  // error: why the cases are skipped
    LearnedModel model;
    BreathScape reference;
    DisplacementPoisson held;  // the system the bake solved its bases U_m in
    std::vector<float> rest;
    AlignedBytes pnb, pnb20;
    pn_baked baked{}, baked20{};  // the bake (compressed, the default) and the same with --no-compress (20 bases)
    uint32_t vertices = 0, triangles = 0, bases = 0;

    Scape() {
        path = pneuma::tool::share_path("PNEUMA_DEFAULT_MODEL", "default_model.pnml");
        AlignedBytes bytes;
        if (Status s = read_file(path, bytes); !s) {
            error = "no default model (" + s.message() + "): build the target pneuma_default_model, or set PNEUMA_DEFAULT_MODEL to a .pnml";
            return;
        }
        BreathingModelView view;
        BakeResult baked_result;
        Status s = read_model(bytes.span(), path, model);
        if (s) s = reference.init(model);
        if (s) s = model_view_from_learned(model, path, view);
        BakeResult result20;
        BakeOptions no_compress;
        no_compress.compress = false;
        const Character body = character_from_vertices("template", view.vertices, view.triangles);
        if (s) s = bake_character(view, body, {}, {}, baked_result);
        if (s) s = bake_character(view, body, no_compress, {}, result20);
        if (!s) {
            error = s.message();
            return;
        }
        if (baked_result.report.path != "exact") {
            error = path + ": the template did not bake by the exact path";
            return;
        }
        // The same hold as the bake's exact path and learned_view.cpp (BakeOptions::hold_extremities):
        // the parts breathing leaves still (head, hands and forearms, feet, legs below the crotch:
        // held_template_vertices) are held, the rest are unknowns. Fewer unknowns than
        // BreathScape's own system, so the cheaper solve. Should the bake hold other vertices,
        // competitor_error_mm says so and the cases stop.
        const TemplateMesh& m = model.mesh;
        const std::vector<uint8_t> still = held_template_vertices(m.vertices, m.triangles, m.part, m.part_names);
        std::vector<uint32_t> fixed;
        for (uint32_t v = 0; v < still.size(); ++v)
            if (still[v]) fixed.push_back(v);
        if (s = held.init(m.vertices, m.triangles, m.anchor, fixed); !s) {
            error = s.message();
            return;
        }
        rest = m.vertices;
        pnb = AlignedBytes(baked_result.pnb.data(), baked_result.pnb.size());
        pnb20 = AlignedBytes(result20.pnb.data(), result20.pnb.size());
        if (pn_result r = pn_baked_load(pnb.data(), pnb.size(), &baked); r != PN_OK) {
            error = std::string("the bake's .pnb does not load: ") + pn_result_message(r);
            return;
        }
        if (pn_result r = pn_baked_load(pnb20.data(), pnb20.size(), &baked20); r != PN_OK) {
            error = std::string("the --no-compress bake's .pnb does not load: ") + pn_result_message(r);
            return;
        }
        vertices = (uint32_t)m.vertex_count(), triangles = (uint32_t)m.triangle_count(), bases = model.basis_count;
        const double mm = competitor_error_mm(baked_result.basis_from_model);
        if (!(mm <= 0.1)) {
            error = "the BreathSCAPE solve does not reproduce the runtime's output on the bake (" + std::to_string(mm) + " mm)";
            return;
        }
        std::printf("BreathSCAPE cases: %s, %u vertices, %u triangles, %u bases; its bake: %u of %u vertices moving, %u bases, %s; "
                    "with the bake's weights the solve gives the runtime's positions within %.4f mm\n",
                    path.c_str(), vertices, triangles, bases, pn_baked_affected_count(&baked), pn_baked_vertex_count(&baked),
                    pn_baked_basis_count(&baked), baked.info->storage == PN_STORAGE_INT16 ? "int16" : "float32", mm);
    }

    // The competitor computes what the runtime computes: blended with the bake's own (calibrated)
    // weights, one solve of the G_m gives the positions the runtime evaluates from the .pnb, up to
    // its int16 rounding and sparsity. Returns the largest difference (mm) at (kS, kV).
    // The bake's bases are combinations of the model's components (BakeResult::basis_from_model).
    double competitor_error_mm(const std::vector<std::vector<double>>& basis_from_model) const {
        const uint32_t M = pn_baked_basis_count(&baked), N = pn_baked_vertex_count(&baked), T = (uint32_t)model.mesh.triangle_count();
        if (N != rest.size() / 3 || basis_from_model.size() != M) return 1e30;
        std::vector<float> w(M), out(size_t(N) * 3);
        pn_weights(&baked, kS, kV, w.data(), M);
        pn_eval_job job{&baked, w.data(), M, 0, rest.data(), 12, out.data(), 12, N};
        if (pn_evaluate(&job) != PN_OK) return 1e30;
        std::vector<double> g(size_t(T) * 9, 0.0), u;
        for (uint32_t i = 0; i < M; ++i)
            for (size_t c = 0; c < basis_from_model[i].size(); ++c) {
                const double wc = (double)w[i] * basis_from_model[i][c];
                for (size_t k = 0; k < g.size(); ++k) g[k] += wc * model.bases[c * T * 9 + k];
            }
        held.solve(g.data(), u);
        double worst = 0;
        for (size_t k = 0; k < out.size(); ++k) worst = std::max(worst, std::fabs(rest[k] + u[k] - (double)out[k]));
        return worst * 1e3;
    }
};

Scape* scape(benchmark::State& st) {
    static Scape s;
    if (!s.error.empty()) {
        st.SkipWithError(s.error.c_str());
        return nullptr;
    }
    return &s;
}

// G = sum_m w_m G_m over the model's float bases (basis-major, T x 9 each), accumulated in double
// like the reference. It streams M T 9 floats (15.7 MB for the default model, beyond L2), so it
// is built for the widest vectors the CPU has, as the runtime's kernels are, and it adds four
// bases per pass over G: one basis per pass reads and writes G M times and ran 2.4x slower here,
// while four (0.36 ms median standalone) come close to reading the bases at DRAM bandwidth.
#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#endif
void blend(const float* bases, const double* w, size_t basis_count, size_t n, double* out) {
    for (size_t i = 0; i < n; ++i) out[i] = 0.0;
    size_t m = 0;
    for (; m + 4 <= basis_count; m += 4) {
        const float *g0 = bases + m * n, *g1 = g0 + n, *g2 = g1 + n, *g3 = g2 + n;
        const double w0 = w[m], w1 = w[m + 1], w2 = w[m + 2], w3 = w[m + 3];
        for (size_t i = 0; i < n; ++i) out[i] += w0 * g0[i] + w1 * g1[i] + w2 * g2[i] + w3 * g3[i];
    }
    for (; m < basis_count; ++m) {
        const float* g = bases + m * n;
        const double wm = w[m];
        for (size_t i = 0; i < n; ++i) out[i] += wm * g[i];
    }
}

// The competitor's buffers, sized once.
struct Frame {
    std::vector<double> w, gradients, u, scratch;
    std::vector<float> out;
    explicit Frame(const Scape& s)
        : w(s.bases), gradients(size_t(s.triangles) * 9), u(size_t(s.vertices) * 3), out(size_t(s.vertices) * 3) {}
};

// One frame of the minimal path: weights, blend, right-hand side and back-substitution, and the
// positions rest + u in float, as the runtime writes them.
void BM_ScapeFrame(benchmark::State& st) {
    Scape* s = scape(st);
    if (!s) return;
    Frame f(*s);
    for (auto _ : st) {
        model_weights(s->model, kS, kV, f.w.data());
        blend(s->model.bases.data(), f.w.data(), s->bases, f.gradients.size(), f.gradients.data());
        s->held.solve(f.gradients.data(), f.u.data(), f.scratch);
        for (size_t i = 0; i < f.out.size(); ++i) f.out[i] = s->rest[i] + (float)f.u[i];
        benchmark::DoNotOptimize(f.out.data());
        benchmark::ClobberMemory();
    }
}

// Its parts, each alone: step 0 the blend, step 1 the right-hand side plus back-substitution.
void BM_ScapeStep(benchmark::State& st) {
    Scape* s = scape(st);
    if (!s) return;
    const bool solve = st.range(0) == 1;
    st.SetLabel(solve ? "right-hand side + back-substitution" : "blend");
    Frame f(*s);
    model_weights(s->model, kS, kV, f.w.data());
    blend(s->model.bases.data(), f.w.data(), s->bases, f.gradients.size(), f.gradients.data());
    for (auto _ : st) {
        if (solve)
            s->held.solve(f.gradients.data(), f.u.data(), f.scratch);
        else
            blend(s->model.bases.data(), f.w.data(), s->bases, f.gradients.size(), f.gradients.data());
        benchmark::DoNotOptimize(f.u.data());
        benchmark::DoNotOptimize(f.gradients.data());
        benchmark::ClobberMemory();
    }
}

// BreathScape::reconstruct as the library has it.
void BM_ScapeReconstruct(benchmark::State& st) {
    Scape* s = scape(st);
    if (!s) return;
    BreathParams p;  // the model's mean shape and pose, gender 0, full breathing pose
    p.s = kS, p.v = kV;
    std::vector<double> x;
    for (auto _ : st) {
        s->reference.reconstruct(p, x);
        benchmark::DoNotOptimize(x.data());
        benchmark::ClobberMemory();
    }
}

// The runtime on the same character's bake: weights from its table, then every vertex's
// position (rest + delta) into a float buffer, for one kernel set (auto: the fastest the CPU has)
// and all bases (bases:0) or the first few (a level-of-detail prefix), of the bake (compressed:1,
// the character's own principal bases) or of the same bake with --no-compress (compressed:0, the
// model's 20 components).
void BM_ScapeRuntime(benchmark::State& st) {
    Scape* s = scape(st);
    if (!s) return;
    const pn_isa isa = (pn_isa)st.range(0);
    if (pn_set_isa(isa) != PN_OK) {
        st.SkipWithError("kernel set not supported on this CPU/build");
        return;
    }
    const pn_baked* b = st.range(2) ? &s->baked : &s->baked20;
    const uint32_t N = pn_baked_vertex_count(b), M = pn_baked_basis_count(b);
    const uint32_t k = st.range(1) > 0 ? std::min<uint32_t>((uint32_t)st.range(1), M) : M;
    st.SetLabel(std::string(pn_isa_name(pn_active_isa())) + ", " + std::to_string(k) + " of " + std::to_string(M) + " bases");
    std::vector<float> w(M), out(size_t(N) * 3);
    for (auto _ : st) {
        pn_weights(b, kS, kV, w.data(), M);
        pn_eval_job job{b, w.data(), k, 0, s->rest.data(), 12, out.data(), 12, N};
        pn_evaluate(&job);
        benchmark::DoNotOptimize(out.data());
        benchmark::ClobberMemory();
    }
    pn_set_isa(PN_ISA_AUTO);
}

double fastest(const std::vector<double>& v) { return v.empty() ? 0.0 : *std::min_element(v.begin(), v.end()); }

BENCHMARK(BM_ScapeReconstruct)->Unit(benchmark::kMicrosecond)->ComputeStatistics("fastest", fastest);
BENCHMARK(BM_ScapeFrame)->Unit(benchmark::kMicrosecond)->ComputeStatistics("fastest", fastest);
BENCHMARK(BM_ScapeStep)->ArgName("step")->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond)->ComputeStatistics("fastest", fastest);
BENCHMARK(BM_ScapeRuntime)
    ->ArgNames({"isa", "bases", "compressed"})
    ->Args({PN_ISA_AUTO, 0, 1})
    ->Args({PN_ISA_SCALAR, 0, 1})
    ->Args({PN_ISA_AUTO, 0, 0})
    ->Args({PN_ISA_SCALAR, 0, 0})
    ->Unit(benchmark::kMicrosecond)
    ->ComputeStatistics("fastest", fastest);

}  // namespace
