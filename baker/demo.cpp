// `pneuma-bake demo` (demo.hpp): every stage through the library calls the other commands use.
#include "pneuma/baker/demo.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <initializer_list>
#include <memory>

#include "pneuma/baker/bake.hpp"
#include "pneuma/baker/body_template.hpp"
#include "pneuma/baker/clip.hpp"
#include "pneuma/baker/corpus.hpp"
#include "pneuma/baker/io.hpp"
#include "pneuma/baker/learn.hpp"
#include "pneuma/baker/learned_view.hpp"
#include "pneuma/baker/mesh_io.hpp"
#include "pneuma/baker/model_compact.hpp"
#include "pneuma/baker/model_file.hpp"
#include "pneuma/baker/shape_space.hpp"
#include "pneuma/baker/studio.hpp"
#include "pneuma/baker/synth_corpus.hpp"
#include "pneuma/baker/training_report.hpp"
#include "pneuma/clip.h"
#include "pneuma/pneuma.h"
#include "svg.hpp"

#include <nlohmann/json.hpp>

namespace pneuma::baker {
namespace {

namespace fs = std::filesystem;

std::string read_text(const std::string& path) {
    AlignedBytes b;
    if (!read_file(path, b)) return "";
    return std::string((const char*)b.data(), b.size());
}

// A sub-range of the whole run's progress.
struct Stage {
    const Progress* outer;
    float lo, hi;
    const char* name;
    static bool fn(void* user, float f, const char*) {
        Stage& s = *(Stage*)user;
        return s.outer->report(s.lo + (s.hi - s.lo) * f, s.name);
    }
    Progress progress() { return Progress{&Stage::fn, this}; }
};

struct Body {
    std::string name, label;
    ShapeParams params;
};

// Figure 12 for one baked character: the calibrated w_i(s, v) that its .pnb holds (read back
// through the runtime, pn_weights, exactly what an engine evaluates), for its first four bases
// (the character's principal bases, energy order), solid; dashed, the learned model's own
// weights w_m(s, v) - w_m(s, 0) expressed in the same basis (BakeResult::weights_from_model),
// which the calibration scales (docs/characters.md).
Status write_character_weights_svg(const std::string& path, const std::string& label, const std::vector<uint8_t>& pnb,
                                   const std::vector<std::vector<double>>& weights_from_model, const LearnedModel& model) {
    AlignedBytes img(pnb.data(), pnb.size());
    pn_baked b;
    if (pn_result r = pn_baked_load(img.data(), img.size(), &b); r != PN_OK)
        return Status::error("demo: " + path + ": the baked asset does not load: " + pn_result_message(r));
    const uint32_t M = pn_baked_basis_count(&b);
    float s_lo = 0, s_hi = 1, v_lo = 0, v_hi = 1;
    pn_baked_ranges(&b, &s_lo, &s_hi, &v_lo, &v_hi);
    std::vector<float> w(M);
    std::vector<double> wm(model.basis_count), wm0(model.basis_count);
    std::vector<svg::Panel> panels;
    for (uint32_t i = 0; i < std::min<uint32_t>(4, M); ++i) {
        const bool mapped = i < weights_from_model.size() && weights_from_model[i].size() == model.basis_count;
        char title[64], ylabel[16];
        std::snprintf(title, sizeof title, "basis %u of %u", i + 1, M);
        std::snprintf(ylabel, sizeof ylabel, "w%u", i + 1);
        svg::Panel p(title, "volume change v (L)", ylabel);
        for (int q = 0; q <= 4; ++q) {
            const double s = s_lo + (s_hi - s_lo) * q / 4.0;
            std::vector<double> x, y, ym;
            for (int j = 0; j <= 24; ++j) {
                const double v = v_lo + (v_hi - v_lo) * j / 24.0;
                pn_weights(&b, (float)s, (float)v, w.data(), M);
                x.push_back(v);
                y.push_back(w[i]);
                if (mapped) {
                    model_weights(model, s, v, wm.data());
                    model_weights(model, s, 0.0, wm0.data());
                    double sum = 0;
                    for (uint32_t m = 0; m < model.basis_count; ++m) sum += weights_from_model[i][m] * (wm[m] - wm0[m]);
                    ym.push_back(sum);
                }
            }
            p.line(x, y, svg::type_color(s), 2);
            if (ym.size() == x.size()) p.line(x, ym, svg::type_color(s), 1, true);
            if (i == 0) {
                char t[48];
                std::snprintf(t, sizeof t, "s = %.2f", s);
                p.legend(t, svg::type_color(s));
            }
        }
        panels.push_back(std::move(p));
    }
    return write_file_atomic(path, svg::document(label + ": calibrated w(s, v) in its .pnb (solid), the model's w(s, v) - w(s, 0) (dashed)",
                                                 panels, 2, 440, 280));
}

}  // namespace

// Clears a subdirectory the demo writes (DIR/corpus, DIR/model_report) before rewriting it, but
// only when an earlier demo wrote it (it holds `markers`): output directories are never wiped
// (docs/reliability.md); anything else there is the user's and the demo stops.
static Status clear_own_subdirectory(const std::string& path, std::initializer_list<const char*> markers) {
    std::error_code ec;
    if (!fs::exists(path, ec) || (fs::is_directory(path, ec) && fs::is_empty(path, ec))) return {};
    for (const char* m : markers)
        if (!fs::exists(fs::path(path) / m, ec))
            return Status::error("demo: " + path + " exists and is not what an earlier demo wrote there (no " + m + "); move it away");
    fs::remove_all(path, ec);
    if (ec) return Status::error("demo: cannot replace " + path + ": " + ec.message());
    return {};
}

// The breath studio in DIR/studio, on the studio character (baked here onto the demo's model) or
// on the default body. Returns what it shows ("" when it was not written: a missing page or a
// failed bake is a note, not a failure of the demo).
static std::string write_demo_studio(const DemoOptions& o, const BreathingModelView& view, const Progress& progress,
                              const std::function<void(const std::string&)>& tell, DemoResult& out) {
    const std::string dir = o.out;
    if (o.studio_page_dir.empty() || !fs::is_regular_file(o.studio_page_dir + "/pneuma_runtime.wasm")) {
        out.notes.push_back("no breath studio: its WebAssembly page is not built (" +
                            (o.studio_page_dir.empty() ? std::string("no page folder") : o.studio_page_dir) +
                            "; configure with -DPNEUMA_BUILD_WASM=ON, which needs emscripten)");
        return "";
    }
    StudioOptions so;
    so.page_dir = o.studio_page_dir;
    so.out = dir + "/studio";
    so.three_path = "../node_modules/three";  // scripts/demo-view.sh installs three into the demo folder
    so.clip = dir + "/breath.pnc";
    so.asset = dir + "/default.pnb";
    so.character = dir + "/default.obj";
    if (!o.studio_character.empty()) {
        tell("baking onto the studio character " + o.studio_character);
        BakeOutputs outs;
        outs.pnb = dir + "/studio_character.pnb";
        Stage st{&progress, 0.95f, 0.99f, "bake"};
        BakeResult res;
        if (Status s = bake_to_files(view, o.studio_character, ImportOptions{}, BakeOptions{}, outs, st.progress(), res); !s) {
            out.notes.push_back("studio: the bake onto " + o.studio_character + " failed (" + s.message() + "); the studio shows the default body");
        } else {
            so.asset = outs.pnb;
            so.character = o.studio_character;
            out.written.push_back("studio_character.pnb");
        }
    }
    StudioResult sr;
    if (Status s = write_studio(so, sr); !s) {
        out.notes.push_back(s.message());
        return "";
    }
    for (const std::string& n : sr.notes) out.notes.push_back("studio: " + n);
    out.written.push_back("studio/");
    tell("  breath studio in studio/ (" + std::to_string(sr.written.size()) + " files)");
    return so.character == o.studio_character ? fs::path(so.character).filename().string() : "the default body";
}

Status run_demo(const DemoOptions& o, const std::function<void(const std::string&)>& say, const Progress& progress,
                DemoResult& out) {
    out = DemoResult{};
    const auto t0 = std::chrono::steady_clock::now();
    auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
    auto tell = [&](const std::string& s) {
        char b[32];
        std::snprintf(b, sizeof b, "[%6.1f s] ", elapsed());
        if (say) say(b + s);
    };
    std::error_code ec;
    fs::create_directories(o.out, ec);
    if (ec) return Status::error("demo: cannot create the output folder '" + o.out + "': " + ec.message());
    const std::string dir = o.out;
    auto wrote = [&](const std::string& rel) { out.written.push_back(rel); };

    // 1. The default template (the bodies are shaped from it) and the model: the given one
    // (the default model that ships with pneuma-bake), or one learned here from a synthetic corpus.
    tell("building the default body template (cached with PNEUMA_TEMPLATE_CACHE)");
    progress.report(0.f, "template");
    const RiggedBody& tmpl = default_template();
    LearnedModel model;
    std::vector<uint8_t> bytes;
    if (!o.model.empty()) {
        tell("using the learned model " + o.model);
        AlignedBytes mb;
        if (Status s = read_file(o.model, mb); !s) return s;
        if (Status s = read_model(mb.span(), o.model, model); !s) return s;
        bytes.assign(mb.data(), mb.data() + mb.size());
        if (Status s = write_file_atomic(dir + "/model.pnml", std::span<const uint8_t>(bytes.data(), bytes.size())); !s) return s;
        wrote("model.pnml");
        int signal = -1;
        if (!o.model_report.empty() && fs::is_regular_file(o.model_report + "/report.json")) {
            if (Status s = clear_own_subdirectory(dir + "/model_report", {"report.json"}); !s) return s;
            fs::copy(o.model_report, dir + "/model_report", fs::copy_options::recursive, ec);
            if (ec) return Status::error("demo: cannot copy the training report '" + o.model_report + "': " + ec.message());
            wrote("model_report/");
            const nlohmann::json j = nlohmann::json::parse(read_text(o.model_report + "/report.json"), nullptr, false);
            if (j.is_discarded()) return Status::error("demo: " + o.model_report + "/report.json: not valid JSON");
            if (j.contains("weaknesses") && j["weaknesses"].is_array())
                for (const auto& w : j["weaknesses"])
                    if (w.is_string()) out.notes.push_back("model: " + w.get<std::string>());
            if (j.contains("signal_components") && j["signal_components"].is_number_integer()) signal = j["signal_components"].get<int>();
        } else {
            if (Status s = clear_own_subdirectory(dir + "/model_report", {"report.json"}); !s) return s;
            out.notes.push_back("model: no training report beside " + o.model + " (the page shows no training figures)");
        }
        tell("  " + std::to_string(model.basis_count) + " components" +
             (signal >= 0 ? " (" + std::to_string(signal) + " above the noise floor)" : std::string()) + ", " +
             std::to_string(model.trial_count) + " trials from " + std::to_string(model.subject_count) + " subjects");
    } else {
        const std::string corpus = dir + "/corpus";
        if (Status s = clear_own_subdirectory(corpus, {"manifest.json", "ground_truth.json"}); !s) return s;
        SynthOptions so;
        so.subjects = o.subjects;
        so.scans_per_trial = o.scans_per_trial;
        so.seed = o.seed;
        Stage st_synth{&progress, 0.05f, 0.15f, "synth"};
        so.progress = st_synth.progress();
        tell("synthesising a corpus of " + std::to_string(o.subjects) + " subjects");
        SynthSummary ss;
        if (Status s = write_synthetic_corpus(tmpl, so, corpus, &ss); !s) return s;
        tell("  " + std::to_string(ss.scans) + " scans in corpus/");
        wrote("corpus/");

        // 2. Learn.
        tell("learning the breathing model (the paper's sections 4-6)");
        std::unique_ptr<ScanSource> src;
        if (Status s = open_corpus(corpus, src); !s) return s;
        LearnReport lrep;
        Stage st_learn{&progress, 0.15f, 0.55f, "learn"};
        if (Status s = learn_model(*src, LearnOptions{}, st_learn.progress(), model, &lrep); !s) return s;
        if (Status s = compact_model(model, kCompactBitsDefault); !s) return s;
        if (Status s = write_model(model, bytes); !s) return s;
        if (Status s = write_file_atomic(dir + "/model.pnml", std::span<const uint8_t>(bytes.data(), bytes.size())); !s) return s;
        wrote("model.pnml");
        if (Status s = write_training_report(lrep, model, dir + "/model_report"); !s) return s;
        wrote("model_report/");
        for (const std::string& w : lrep.weaknesses) out.notes.push_back("model: " + w);
        tell("  " + std::to_string(model.basis_count) + " components (" + std::to_string(lrep.signal_components) +
             " above the noise floor), " + std::to_string(model.trial_count) + " trials" +
             (lrep.weaknesses.empty() ? "" : "; the model is weak (see the page)"));
    }
    const bool have_report = fs::is_regular_file(dir + "/model_report/summary.txt");
    BreathingModelView view;
    if (Status s = model_view_from_learned(model, "model.pnml", view); !s) return s;

    // 3. The breath clip.
    RawClip clip;
    std::string clip_source;
    if (!o.recording.empty() && fs::exists(o.recording)) {
        tell("importing the recording " + o.recording);
        AlignedBytes text;
        if (Status s = read_file(o.recording, text, uint64_t(1) << 30); !s) return s;
        ClipImportOptions io;
        io.sample_rate_hz = 100.f;
        ImportedRecording rec;
        if (Status s = import_recording(std::string_view((const char*)text.data(), text.size()), o.recording, io, rec); !s) return s;
        if (Status s = build_clip(rec, o.recording, ClipFitOptions{}, clip); !s) return s;
        clip_source = "recording " + fs::path(o.recording).filename().string();
    } else {
        tell("making a procedural clip (rest breathing, " + std::to_string((int)o.clip_seconds) + " s)");
        BreathBakeOptions b;
        b.state_name = "rest";
        pn_breath_params_preset(PN_BREATH_REST, &b.params);
        b.params.rest_level_l = pn_breath_rest_mean(&b.params);
        b.seconds = o.clip_seconds;
        b.seed = (uint32_t)o.seed;
        if (Status s = bake_breath(b, clip); !s) return s;
        clip_source = "procedural rest breathing";
    }
    std::vector<uint8_t> clip_bytes;
    if (Status s = write_clip(clip, clip_bytes); !s) return s;
    if (Status s = write_file_atomic(dir + "/breath.pnc", std::span<const uint8_t>(clip_bytes.data(), clip_bytes.size())); !s) return s;
    wrote("breath.pnc");
    std::vector<BreathSample> samples;
    {
        AlignedBytes img(clip_bytes.data(), clip_bytes.size());
        pn_clip c;
        if (pn_result r = pn_clip_load(img.data(), img.size(), &c); r != PN_OK) return Status::error(std::string("demo: breath.pnc: ") + pn_result_message(r));
        const float dur = pn_clip_duration(&c), rest = c.info->rest_level_l;
        pn_clip_cursor cur;
        pn_clip_cursor_reset(&cur);
        const int n = std::max(2, (int)std::ceil(dur * 30.f));
        std::vector<double> t, v, s;
        for (int i = 0; i <= n; ++i) {
            const float ti = dur * i / n;
            float vi = 0, si = 0;
            pn_clip_sample(&c, ti, 0, &cur, &vi, &si);
            samples.push_back({ti, si, vi - rest});
            t.push_back(ti), v.push_back(vi - rest), s.push_back(si);
        }
        svg::Panel pv("Volume v(t) relative to rest", "time (s)", "v (L)");
        pv.line(t, v, svg::Color{40, 90, 200});
        svg::Panel ps("Chest share s(t)", "time (s)", "s");
        ps.line(t, s, svg::Color{200, 60, 40});
        if (Status st = write_file_atomic(dir + "/clip.svg", svg::document("Breath clip: " + clip_source, {pv, ps}, 1, 720, 220)); !st) return st;
        wrote("clip.svg");
        tell("  " + clip_source + ", " + std::to_string((int)std::round(dur)) + " s");
    }

    // 4. Bake onto two bodies.
    std::vector<Body> bodies(2);
    bodies[0].name = "default", bodies[0].label = "default body (male, 1.75 m, BMI 24)";
    bodies[1].name = "second", bodies[1].label = "second body (female, 1.60 m, BMI 31, wide hips)";
    bodies[1].params.sex = BodySex::female, bodies[1].params.height_m = 1.60, bodies[1].params.bmi = 31, bodies[1].params.hip_width = 0.6;
    std::vector<std::string> report_texts;
    for (size_t i = 0; i < bodies.size(); ++i) {
        const Body& b = bodies[i];
        tell("baking onto the " + b.label);
        const ShapedBody sb = make_body(tmpl, b.params);
        std::vector<double> x(sb.positions.size() * 3);
        for (size_t v = 0; v < sb.positions.size(); ++v)
            for (int k = 0; k < 3; ++k) x[v * 3 + k] = sb.positions[v][k];
        const std::string obj = dir + "/" + b.name + ".obj";
        if (Status s = write_obj(obj, x, view.triangles, b.label); !s) return s;
        wrote(b.name + ".obj");
        BakeOutputs outs;
        outs.pnb = dir + "/" + b.name + ".pnb";
        outs.gltf = dir + "/" + b.name + "_breathing.glb";
        outs.report_json = dir + "/" + b.name + "_report.json";
        outs.report_text = dir + "/" + b.name + "_report.txt";
        outs.heatmap_prefix = dir + "/" + b.name + "_heatmap";
        outs.clip = samples;
        Stage st_bake{&progress, 0.55f + 0.2f * i, 0.75f + 0.2f * i, "bake"};
        BakeResult res;
        if (Status s = bake_to_files(view, obj, ImportOptions{}, BakeOptions{}, outs, st_bake.progress(), res); !s) return s;
        for (const char* f : {".pnb", "_breathing.glb", "_report.json", "_report.txt", "_heatmap_chest.png", "_heatmap_stomach.png"})
            wrote(b.name + f);
        if (Status s = write_character_weights_svg(dir + "/" + b.name + "_weights.svg", "Figure 12, " + b.name + " body", res.pnb, res.weights_from_model, model); !s)
            return s;
        wrote(b.name + "_weights.svg");
        char line[256];
        std::snprintf(line, sizeof line, "  volume error %.2f%%, chest share error %.3f, hands/feet/head %.3f mm, %u of %u vertices move",
                      res.report.max_volume_error * 100, res.report.max_chest_share_error, res.report.max_extremity_motion_mm,
                      res.report.affected_count, res.report.vertex_count);
        tell(line);
        for (const std::string& n : res.report.notes)
            if (n.rfind("WEAK MODEL", 0) == 0) out.notes.push_back(b.name + ": " + n);
        report_texts.push_back(res.report.text());
    }

    // 5. The breath studio.
    const std::string studio = write_demo_studio(o, view, progress, tell, out);

    // 6. The page.
    tell("writing index.html");
    std::string h;
    h += "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>Pneuma demo</title>\n"
         "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}"
         "img{max-width:100%;border:1px solid #ddd}pre{background:#f6f6f6;padding:1em;overflow:auto;font-size:12px}"
         ".row{display:flex;gap:1em;flex-wrap:wrap}.row figure{flex:1;min-width:300px;margin:0}"
         "#view{width:100%;height:480px;background:#eef;border:1px solid #ccc}</style></head><body>\n";
    h += "<h1>Pneuma: breathing for game characters</h1>\n<p>Everything on this page was made by <code>pneuma-bake demo</code> "
         "from the project's own synthetic corpus: baked assets, clip and reports, and the learned model " +
         (o.model.empty() ? std::string("(learned by this run)") : "(<code>" + svg::esc(fs::path(o.model).filename().string()) + "</code>, learned by the same pipeline)") +
         ".</p>\n";
    if (!out.notes.empty()) {
        h += "<h2>Warnings</h2><ul>\n";
        for (const std::string& n : out.notes) h += "<li>" + svg::esc(n) + "</li>\n";
        h += "</ul>\n";
    }
    h += "<h2>3D view</h2>\n<div id=\"view\" data-glb=\"default_breathing.glb\"></div>\n"
         "<p id=\"view-status\">The 3D view needs three.js: run <code>scripts/demo-view.sh " + svg::esc(dir) +
         "</code> (installs three from npm into this folder and serves it), then open the page it prints.</p>\n"
         "<script type=\"importmap\">{\"imports\": {\"three\": \"./node_modules/three/build/three.module.js\", "
         "\"three/addons/\": \"./node_modules/three/examples/jsm/\"}}</script>\n"
         "<script type=\"module\" src=\"view.js\"></script>\n";
    if (!studio.empty())
        h += "<h2>Breath studio</h2>\n<p><a id=\"studio-link\" href=\"studio/index.html\">Open the breath studio</a>: edit the "
             "breathing of " + svg::esc(studio) +
             " on the runtime compiled to WebAssembly (sliders, keyframes, recordings, heat map, .pnc export; served by "
             "<code>scripts/demo-view.sh " + svg::esc(dir) + "</code>, like the 3D view).</p>\n";
    h += "<h2>Heat maps at maximum inhale</h2>\n<p>|delta| per vertex, chest breathing (s = 1) and stomach breathing (s = 0), on both bodies (the paper's figures 2 and 13).</p>\n";
    for (const Body& b : bodies) {
        h += "<h3>" + svg::esc(b.label) + "</h3><div class=\"row\">";
        h += "<figure><img src=\"" + b.name + "_heatmap_chest.png\" alt=\"chest breathing heat map\"><figcaption>chest</figcaption></figure>";
        h += "<figure><img src=\"" + b.name + "_heatmap_stomach.png\" alt=\"stomach breathing heat map\"><figcaption>stomach</figcaption></figure></div>\n";
    }
    h += "<h2>Calibrated weights per character</h2>\n<p>Figure 12 for each baked body: the calibrated w(s, v) stored in its "
         ".pnb and evaluated by the runtime (solid, its first four bases: the body's own principal bases, in energy order), "
         "against the learned model's own direction w(s, v) - w(s, 0) expressed in the same bases (dashed), which the "
         "calibration scales so that each body's volume change is v and its chest share is s.</p>\n";
    for (const Body& b : bodies)
        h += "<h3>" + svg::esc(b.label) + "</h3><img class=\"character-weights\" src=\"" + b.name + "_weights.svg\" alt=\"calibrated w(s, v) of " +
             svg::esc(b.label) + "\">\n";
    h += "<h2>The breath clip</h2>\n<img src=\"clip.svg\" alt=\"clip plot\">\n";
    if (have_report) h += "<h2>The learned model</h2>\n<img src=\"model_report/fig12_weight_functions.svg\" alt=\"w_m(s, v)\">\n"
         "<div class=\"row\"><figure><img src=\"model_report/fig10_coefficient_vs_volume.svg\" alt=\"figure 10\"></figure>"
         "<figure><img src=\"model_report/fig11_slopes_per_type.svg\" alt=\"figure 11\"></figure>"
         "<figure><img src=\"model_report/variance_explained.svg\" alt=\"variance explained\"></figure></div>\n";
    if (have_report) h += "<pre>" + svg::esc(read_text(dir + "/model_report/summary.txt")) + "</pre>\n";
    h += "<h2>Bake reports</h2>\n";
    for (size_t i = 0; i < bodies.size(); ++i) h += "<pre>" + svg::esc(report_texts[i]) + "</pre>\n";
    h += "<h2>Files</h2><ul>\n";
    for (const std::string& f : out.written) h += "<li><a href=\"" + f + "\">" + svg::esc(f) + "</a></li>\n";
    h += "</ul></body></html>\n";
    if (Status s = write_file_atomic(dir + "/index.html", h); !s) return s;
    wrote("index.html");
    // The 3D view: three.js from ./node_modules (scripts/demo-view.sh installs it); plays the
    // GLB's breathing animation and exposes the morph weights for the browser test.
    const std::string js =
        "// 3D view of the demo GLB (three.js, installed by scripts/demo-view.sh). window.pneumaView is\n"
        "// the page's state for the browser test (tests/demo_browser_check.mjs).\n"
        "const status = document.getElementById('view-status');\n"
        "window.pneumaView = {loaded: false, error: null, animations: 0, morphTargetCount: 0, frames: 0, weights: () => null};\n"
        "try {\n"
        "  const THREE = await import('three');\n"
        "  const {GLTFLoader} = await import('three/addons/loaders/GLTFLoader.js');\n"
        "  const el = document.getElementById('view');\n"
        "  const renderer = new THREE.WebGLRenderer({antialias: true, preserveDrawingBuffer: true});\n"
        "  renderer.setSize(el.clientWidth, el.clientHeight);\n"
        "  el.appendChild(renderer.domElement);\n"
        "  const scene = new THREE.Scene();\n"
        "  scene.background = new THREE.Color(0xeeeeff);\n"
        "  scene.add(new THREE.HemisphereLight(0xffffff, 0x444444, 2.0));\n"
        "  const sun = new THREE.DirectionalLight(0xffffff, 1.5); sun.position.set(1, 2, 3); scene.add(sun);\n"
        "  const camera = new THREE.PerspectiveCamera(30, el.clientWidth / el.clientHeight, 0.05, 50);\n"
        "  camera.position.set(0.8, 1.3, 3.2); camera.lookAt(0, 1.0, 0);\n"
        "  const gltf = await new GLTFLoader().loadAsync(el.dataset.glb);\n"
        "  scene.add(gltf.scene);\n"
        "  const mixer = new THREE.AnimationMixer(gltf.scene);\n"
        "  for (const clip of gltf.animations) mixer.clipAction(clip).play();\n"
        "  let mesh = null;\n"
        "  gltf.scene.traverse(o => { if (o.morphTargetInfluences && !mesh) mesh = o; });\n"
        "  const view = window.pneumaView;\n"
        "  Object.assign(view, {loaded: true, animations: gltf.animations.length,\n"
        "                       morphTargetCount: mesh ? mesh.morphTargetInfluences.length : 0,\n"
        "                       weights: () => mesh ? Array.from(mesh.morphTargetInfluences) : null});\n"
        "  status.textContent = 'GLB loaded: ' + gltf.animations.length + ' animation(s), ' +\n"
        "                       view.morphTargetCount + ' morph targets.';\n"
        "  const clock = new THREE.Clock();\n"
        "  renderer.setAnimationLoop(() => { mixer.update(clock.getDelta()); renderer.render(scene, camera); ++view.frames; });\n"
        "} catch (e) {\n"
        "  window.pneumaView.error = String(e);\n"
        "  status.textContent += ' (' + e + ')';\n"
        "}\n";
    if (Status s = write_file_atomic(dir + "/view.js", js); !s) return s;
    wrote("view.js");
    progress.report(1.f, "done");
    tell("done: open " + dir + "/index.html");
    return {};
}

}  // namespace pneuma::baker
