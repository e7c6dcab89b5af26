// End to end: the project's own pipeline from a synthetic corpus to the runtime.
//   synth (small corpus) -> learn -> BreathingModelView (learned_view) -> bake onto a
//   shape-space body (exact path) -> .pnb -> runtime (pn_baked_load, pn_weights, pn_evaluate)
// and, on the runtime's output over s in [0, 1], v in [-1, 3] L, the contracts of DESIGN.md:
// volume change within 3% of v, chest share within 0.03 of s, hands, feet and head < 0.5 mm.
// Shares the body tests' template cache (tests/CMakeLists.txt).
#include <doctest/doctest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <unistd.h>

#include "pneuma/baker/bake.hpp"
#include "pneuma/baker/corpus.hpp"
#include "pneuma/baker/io.hpp"
#include "pneuma/baker/learn.hpp"
#include "pneuma/baker/learned_view.hpp"
#include "pneuma/baker/model_file.hpp"
#include "pneuma/baker/shape_space.hpp"
#include "pneuma/baker/synth_corpus.hpp"
#include "pneuma/baker/template_mesh.hpp"
#include "pneuma/pneuma.h"
#include "gltf_validator.hpp"

using namespace pneuma::baker;
namespace fs = std::filesystem;

namespace {

std::string temp_dir(const std::string& name) {
    const fs::path p = fs::temp_directory_path() / ("pneuma_e2e_test_" + std::to_string(::getpid()) + "_" + name);
    fs::remove_all(p);
    return p.string();
}

struct Semantics {
    double volume = 0, chest = 0, extremity_mm = 0, rest_mm = 0;
};

// Runtime deltas of the asset over the control grid, measured on the character's own (closed)
// mesh: relative volume error, chest share error (|v| >= 0.5 L), extremity motion, and the
// largest delta at v = 0.
Semantics measure_asset(const std::vector<uint8_t>& pnb, const std::vector<float>& x, const std::vector<uint32_t>& tri,
                        const std::vector<uint8_t>& region, const std::vector<uint8_t>& part,
                        const std::vector<std::string>& part_names) {
    Semantics r;
    AlignedBytes img(pnb.data(), pnb.size());
    pn_baked b;
    REQUIRE(pn_baked_load(img.data(), img.size(), &b) == PN_OK);
    const uint32_t N = (uint32_t)(x.size() / 3), M = pn_baked_basis_count(&b);
    std::vector<uint8_t> extremity(N, 0);
    for (size_t t = 0; t < tri.size() / 3; ++t) {
        const BodyClass c = body_class_of_part(part_names[part[t]]);
        if (c == BodyClass::Head || c == BodyClass::Hand || c == BodyClass::Foot)
            for (int k = 0; k < 3; ++k) extremity[tri[t * 3 + k]] = 1;
    }
    // Chest share by the project's one definition (template_mesh.hpp).
    TorsoRegions torso;
    torso.init(tri.data(), tri.size() / 3, region.data(), x.data(), N);
    const double v0 = triangle_mesh_volume_l(x, tri);
    const TorsoVolumes t0 = torso.volumes_l(x.data());
    std::vector<float> w(M), d(size_t(N) * 3), y(x.size());
    for (float s : {0.f, 0.1f, 0.25f, 0.5f, 0.75f, 0.9f, 1.f})
        for (float v : {-1.f, -0.5f, 0.f, 0.5f, 1.f, 2.f, 3.f}) {
            REQUIRE(pn_weights(&b, s, v, w.data(), M) == PN_OK);
            pn_eval_job job{};
            job.baked = &b, job.weights = w.data(), job.k = M, job.out = d.data(), job.out_stride = 12, job.out_count = N;
            REQUIRE(pn_evaluate(&job) == PN_OK);
            for (size_t i = 0; i < y.size(); ++i) y[i] = x[i] + d[i];
            const double dv = triangle_mesh_volume_l(y, tri) - v0;
            const double share = chest_share(t0, torso.volumes_l(y.data()));
            double dmax = 0;
            for (uint32_t i = 0; i < N; ++i) {
                const double m = std::sqrt((double)d[i * 3] * d[i * 3] + (double)d[i * 3 + 1] * d[i * 3 + 1] + (double)d[i * 3 + 2] * d[i * 3 + 2]);
                dmax = std::max(dmax, m);
                if (extremity[i]) r.extremity_mm = std::max(r.extremity_mm, m * 1e3);
            }
            if (v == 0.f) {
                r.rest_mm = std::max(r.rest_mm, dmax * 1e3);
                continue;
            }
            r.volume = std::max(r.volume, std::fabs(dv - v) / std::fabs(v));
            if (std::fabs(v) >= 0.5f) r.chest = std::max(r.chest, std::fabs(share - s));
        }
    return r;
}

// A model learned from a small synthetic corpus (6 subjects, 4 scans per trial) written to `dir`.
void learn_small_model(const std::string& dir, uint64_t seed, LearnedModel& model, LearnReport* report) {
    SynthOptions so;
    so.subjects = 6;
    so.scans_per_trial = 4;
    so.seed = seed;
    REQUIRE(write_synthetic_corpus(default_template(), so, dir).ok());
    std::unique_ptr<ScanSource> src;
    REQUIRE(open_corpus(dir, src).ok());
    const Status ls = learn_model(*src, LearnOptions{}, Progress{}, model, report);
    REQUIRE_MESSAGE(ls.ok(), ls.message());
}

}  // namespace

TEST_CASE("end to end: synth -> learn -> bake onto shape-space bodies -> runtime keeps volume, chest share and still extremities") {
    const RiggedBody& tmpl = default_template();
    const std::string dir = temp_dir("corpus");
    LearnedModel model;
    LearnReport lrep;
    learn_small_model(dir, 1, model, &lrep);
    // A 6-subject corpus is reported as a weak model, in plain words.
    CHECK_FALSE(lrep.weaknesses.empty());
    CHECK(lrep.signal_components >= 1);
    // The table covers the volumes of every training scan (held maximum inhales included).
    CHECK(model.table_header.v_max > 1.5f);
    CHECK(model.table_header.v_min < -0.8f);

    // Through the .pnml bytes, as `pneuma-bake bake --model` reads it.
    std::vector<uint8_t> bytes;
    REQUIRE(write_model(model, bytes).ok());
    LearnedModel back;
    REQUIRE(read_model(std::span<const uint8_t>(bytes.data(), bytes.size()), "e2e.pnml", back).ok());
    BreathingModelView view;
    const Status vs = model_view_from_learned(back, "e2e.pnml", view);
    REQUIRE_MESSAGE(vs.ok(), vs.message());

    // Two clearly different shape-space bodies with the template's topology.
    ShapeParams tall;
    tall.sex = BodySex::male, tall.height_m = 1.88, tall.bmi = 22, tall.shoulder_width = 0.6;
    ShapeParams heavy;
    heavy.sex = BodySex::female, heavy.height_m = 1.58, heavy.bmi = 32, heavy.hip_width = 0.6;
    for (const ShapeParams& p : {tall, heavy}) {
        const ShapedBody body = make_body(tmpl, p);
        std::vector<float> x(body.positions.size() * 3);
        for (size_t i = 0; i < body.positions.size(); ++i)
            for (int k = 0; k < 3; ++k) x[i * 3 + k] = (float)body.positions[i][k];
        REQUIRE(x.size() == view.vertices.size());
        const Character ch = character_from_vertices(sex_name(p.sex), x, view.triangles);
        BakeResult res;
        const Status bs = bake_character(view, ch, BakeOptions{}, Progress{}, res);
        REQUIRE_MESSAGE(bs.ok(), bs.message());
        INFO(res.report.text());
        CHECK(res.report.path == "exact");
        const Semantics m = measure_asset(res.pnb, x, view.triangles, view.region, view.part, view.part_names);
        INFO("volume error " << m.volume << ", chest share error " << m.chest << ", extremities " << m.extremity_mm
                             << " mm, rest " << m.rest_mm << " mm");
        CHECK(m.volume <= 0.03);
        CHECK(m.chest <= 0.03);
        CHECK(m.extremity_mm < 0.5);
        CHECK(m.rest_mm < 0.05);  // v = 0 is the character's own rest shape
        // The bake's own report agrees with the runtime measurement.
        CHECK(res.report.max_volume_error <= 0.03);
        CHECK(res.report.max_chest_share_error <= 0.03);
        CHECK(res.report.max_extremity_motion_mm < 0.5);
        // Level-of-detail errors are breathing-sized (millimetres to centimetres), not metres.
        for (float e : res.report.lod_error_mm) CHECK(e < 100.f);
    }
    fs::remove_all(dir);
}

TEST_CASE("pneuma-bake demo writes the assets, the GLB with its animation and the report page") {
    const std::string dir = temp_dir("demo");
    const std::string cmd = std::string(PNEUMA_BAKE_EXE) + " demo --quiet --out " + dir;
    // Output directories are never wiped (issue 9): an unrelated file there survives the demo.
    fs::create_directories(dir);
    { std::ofstream(dir + "/unrelated.txt") << "keep"; }
    REQUIRE(std::system(cmd.c_str()) == 0);
    {
        std::ifstream in(dir + "/unrelated.txt");
        std::string kept;
        in >> kept;
        CHECK(kept == "keep");
    }
    for (const char* f : {"model.pnml", "breath.pnc", "clip.svg", "index.html", "view.js", "model_report/fig12_weight_functions.svg"})
        CHECK_MESSAGE(fs::exists(dir + "/" + f), f);
    std::string page;
    {
        AlignedBytes b;
        REQUIRE(read_file(dir + "/index.html", b).ok());
        page.assign((const char*)b.data(), b.size());
    }
    for (const char* body : {"default", "second"}) {
        const std::string n = body;
        for (const char* suffix : {".pnb", "_breathing.glb", "_report.json", "_report.txt", "_heatmap_chest.png", "_heatmap_stomach.png",
                                   "_weights.svg"}) {
            const std::string f = n + suffix;
            CHECK_MESSAGE(fs::exists(dir + "/" + f), f);
            if (f.find(".png") != std::string::npos || f.find(".svg") != std::string::npos)
                CHECK_MESSAGE(page.find("src=\"" + f + "\"") != std::string::npos, f);
        }
        // The asset loads in the runtime; the GLB carries morph targets and an animation.
        AlignedBytes pnb;
        REQUIRE(read_file(dir + "/" + n + ".pnb", pnb).ok());
        pn_baked b;
        CHECK(pn_baked_load(pnb.data(), pnb.size(), &b) == PN_OK);
        AlignedBytes glb;
        REQUIRE(read_file(dir + "/" + n + "_breathing.glb", glb).ok());
        const std::string head((const char*)glb.data(), std::min<size_t>(glb.size(), 200000));
        CHECK(head.find("\"animations\"") != std::string::npos);
        CHECK(head.find("\"targets\"") != std::string::npos);
    }
    CHECK(page.find("clip.svg") != std::string::npos);
    CHECK(page.find("default_breathing.glb") != std::string::npos);
    pneuma_test::check_gltf_valid({dir + "/default_breathing.glb", dir + "/second_breathing.glb"});
    fs::remove_all(dir);
}

#include "pneuma/baker/breathscape.hpp"

// Issue 5's fidelity contract against the reference itself: on the template in rest pose,
// the runtime's output from the baked .pnb equals BreathSCAPE's Poisson reconstruction (eq. 4
// with D = I, no pose) of the learned model, within 0.1 mm max over a grid of (s, v),
// quantization included. Calibration and the extremity hold are off, so the asset carries the
// model's own weights and fields. Both sides are compared as the displacement breathing adds
// from v = 0 at the same s: runtime(s, v) - runtime(s, 0) against
// Poisson(I + sum_m w_m(s, v) G_m) - Poisson(I + sum_m w_m(s, 0) G_m).
TEST_CASE("end to end: runtime output of a learned bake equals the BreathSCAPE Poisson solve within 0.1 mm") {
    const std::string dir = temp_dir("fidelity");
    LearnedModel model;
    learn_small_model(dir, 2, model, nullptr);
    BreathingModelView view;
    REQUIRE(model_view_from_learned(model, "fidelity.pnml", view).ok());

    const Character ch = character_from_vertices("template", view.vertices, view.triangles);
    BakeOptions o;
    o.calibrate = false;  // the model's own weights; the parts breathing leaves still are held on both sides
    o.normals = false;
    o.sparsity_tolerance_m = 0.f;
    BakeResult res;
    const Status bs = bake_character(view, ch, o, Progress{}, res);
    REQUIRE_MESSAGE(bs.ok(), bs.message());
    CHECK(res.report.path == "exact");
    AlignedBytes img(res.pnb.data(), res.pnb.size());
    pn_baked b;
    REQUIRE(pn_baked_load(img.data(), img.size(), &b) == PN_OK);
    const uint32_t N = pn_baked_vertex_count(&b), M = pn_baked_basis_count(&b);
    REQUIRE(N == view.vertices.size() / 3);

    BreathScape ref;
    REQUIRE(ref.init(model).ok());
    const size_t F = model.mesh.triangle_count(), P = model.part_count();
    std::vector<float> identity(F * 9, 0.f), no_pose(P * 3, 0.f);
    for (size_t t = 0; t < F; ++t) identity[t * 9] = identity[t * 9 + 4] = identity[t * 9 + 8] = 1.f;
    BreathParams bp;
    bp.intrinsic_shape = identity.data();
    bp.pose = no_pose.data();
    bp.pose_intensity = 0.0;
    std::vector<double> x;
    bp.s = 0.5, bp.v = 0.0;
    ref.reconstruct(bp, x);  // Poisson(I + sum w(s, 0) G): compared below as the offset at v = 0
    const float s_lo = model.table_header.s_min, s_hi = model.table_header.s_max;
    const float v_lo = model.table_header.v_min, v_hi = model.table_header.v_max;
    std::vector<float> w(M), d(size_t(N) * 3), d0(size_t(N) * 3);
    std::vector<double> y, y0;
    double worst_mm = 0, largest_mm = 0;
    for (int i = 0; i <= 4; ++i)
        for (int j = 0; j <= 5; ++j) {
            const float s = s_lo + (s_hi - s_lo) * i / 4.f, v = v_lo + (v_hi - v_lo) * j / 5.f;
            auto runtime = [&](float vv, std::vector<float>& out) {
                REQUIRE(pn_weights(&b, s, vv, w.data(), M) == PN_OK);
                pn_eval_job job{};
                job.baked = &b, job.weights = w.data(), job.k = M, job.out = out.data(), job.out_stride = 12, job.out_count = N;
                REQUIRE(pn_evaluate(&job) == PN_OK);
            };
            runtime(v, d);
            runtime(0.f, d0);
            bp.s = s, bp.v = v;
            ref.reconstruct(bp, y);
            bp.v = 0.0;
            ref.reconstruct(bp, y0);
            // Displacement from v = 0 on both sides: what breathing adds at this type.
            for (size_t k = 0; k < size_t(N) * 3; ++k) {
                const double a = (double)d[k] - (double)d0[k], r = y[k] - y0[k];
                worst_mm = std::max(worst_mm, std::fabs(a - r) * 1e3);
                largest_mm = std::max(largest_mm, std::fabs(r) * 1e3);
            }
        }
    MESSAGE("max |runtime - BreathSCAPE| " << worst_mm << " mm, largest reference displacement " << largest_mm << " mm");
    CHECK(largest_mm > 1.0);  // the comparison is over real breathing, not a still body
    CHECK(worst_mm <= 0.1);
    fs::remove_all(dir);
}
