// pneuma-bake demo [--out DIR]: the default learned model (or synth -> learn with --relearn) -> bake
// onto two bodies -> clip -> HTML page.
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "commands.hpp"
#include "pneuma/baker/demo.hpp"
#include "progress_bar.hpp"
#include "share_path.hpp"

namespace pneuma::tool {

namespace {

struct DemoArgs {
    baker::DemoOptions o;
    bool quiet = false, relearn = false;
    CLI::Option *recording = nullptr, *model_report = nullptr, *subjects = nullptr, *seed = nullptr;
};

int run_demo(DemoArgs& a) {
    baker::DemoOptions& o = a.o;
    const bool quiet = a.quiet, recording_given = a.recording->count() > 0, model_report_given = a.model_report->count() > 0;
    const bool relearn = a.relearn || a.subjects->count() > 0 || a.seed->count() > 0;
    std::string missing_default;
    if (!o.model.empty()) {
        if (!std::filesystem::is_regular_file(o.model)) return fail("demo: --model: cannot open '" + o.model + "'");
        if (!model_report_given) {  // MODEL_report/ (scripts/default-model.sh) or MODEL.pnml.report/ (learn's default)
            o.model_report = std::filesystem::path(o.model).replace_extension().string() + "_report";
            if (!std::filesystem::is_regular_file(o.model_report + "/report.json") &&
                std::filesystem::is_regular_file(o.model + ".report/report.json"))
                o.model_report = o.model + ".report";
        }
    } else if (!relearn) {
        // The default learned model that ships with pneuma-bake (PNEUMA_DEFAULT_MODEL overrides it).
        const std::string def = share_path("PNEUMA_DEFAULT_MODEL", "default_model.pnml");
        if (std::filesystem::is_regular_file(def)) {
            o.model = def;
            o.model_report = std::filesystem::path(def).replace_extension().string() + "_report";
        } else {
            missing_default = def;
        }
    }
    if (recording_given && !std::filesystem::exists(o.recording)) return fail("demo: --recording: cannot open '" + o.recording + "'");
    if (!recording_given) {
        const char* def = "../shared/data/respiration/bio_eventrelated_100hz.csv";
        if (std::filesystem::exists(def)) o.recording = def;
    }
    // The breath studio: its page beside pneuma-bake (share/pneuma/studio) and CesiumMan walking
    // when the shared data is there (else the default body).
    o.studio_page_dir = share_path("PNEUMA_STUDIO_DIR", "studio");
    if (!o.studio_character.empty() && !std::filesystem::is_regular_file(o.studio_character))
        return fail("demo: --studio-character: cannot open '" + o.studio_character + "'");
    if (o.studio_character.empty() && std::filesystem::exists("../shared/data/characters/CesiumMan.glb"))
        o.studio_character = "../shared/data/characters/CesiumMan.glb";
    if (!missing_default.empty() && !quiet)
        std::printf("the default model is missing (no %s: the target pneuma_default_model copies it there, or set PNEUMA_DEFAULT_MODEL); "
                    "learning one (about 2 minutes)\n", missing_default.c_str());
    ProgressBar bar;
    baker::Progress p;
    if (!quiet) p = {&ProgressBar::draw, &bar};
    baker::DemoResult r;
    auto say = [&](const std::string& line) {
        if (quiet) return;
        std::fprintf(stderr, "\r%-80s\r", "");
        std::printf("%s\n", line.c_str());
        std::fflush(stdout);
    };
    if (baker::Status s = baker::run_demo(o, say, p, r); !s) return fail("demo: " + s.message());
    if (!quiet) {
        std::printf("wrote into %s/:\n", o.out.c_str());
        for (const std::string& f : r.written) std::printf("  %s\n", f.c_str());
        for (const std::string& n : r.notes) std::printf("note: %s\n", n.c_str());
    }
    return 0;
}

}  // namespace

Runner cmd_demo(CLI::App& app) {
    app.description(
        "the whole pipeline: default model (or synth + learn), bake onto two bodies, clip, GLB, HTML report\n\n"
        "Takes the default learned model that ships with pneuma-bake (share/pneuma/default_model.pnml beside its\n"
        "bin/ folder; the environment variable PNEUMA_DEFAULT_MODEL overrides it), or synthesises a corpus and\n"
        "learns one (--relearn), bakes it onto the default body and a second shape-space body, makes a breath clip\n"
        "(a belt recording, else procedural rest breathing), and writes the assets, GLBs with morph targets and a\n"
        "breathing animation, heat maps, the training report's plots and index.html showing all of it, and, with\n"
        "the WebAssembly build, the breath studio (studio/, docs/studio.md).\n");
    auto a = std::make_shared<DemoArgs>();
    app.add_option("--out", a->o.out, "output folder (created; its corpus/ subfolder is replaced)")->type_name("DIR");
    CLI::Option* model = app.add_option("--model", a->o.model, "the learned model to bake instead of the default model")
                             ->type_name("MODEL.pnml")->default_str("the default model");
    a->model_report = app.add_option("--model-report", a->o.model_report, "that model's training report folder, for the page")
                          ->type_name("DIR")->default_str("MODEL_report/ or MODEL.pnml.report/")->needs(model);
    CLI::Option* relearn = app.add_flag("--relearn", a->relearn, "synthesise a corpus and learn a model in the run, with the default "
                                        "model's settings (58 subjects, 15 scans per trial, seed 1: about 2 minutes, 3.3 GB)");
    a->subjects = app.add_option("--subjects", a->o.subjects, "--relearn with this many subjects")->type_name("N")->check(in_range(2, 200));
    a->seed = app.add_option("--seed", a->o.seed, "--relearn with this corpus seed")->type_name("S")->check(at_least(0));
    model->excludes(relearn)->excludes(a->subjects)->excludes(a->seed);
    a->recording = app.add_option("--recording", a->o.recording, "a respiration belt CSV at 100 Hz for the clip")->type_name("RSP.csv")
                       ->default_str("../shared/data/respiration/bio_eventrelated_100hz.csv when present, else procedural rest breathing");
    app.add_option("--studio-character", a->o.studio_character, "the character the breath studio (studio/) shows, baked in the run")
        ->type_name("C.glb")->default_str("../shared/data/characters/CesiumMan.glb when present, else the default body");
    app.add_flag("--quiet", a->quiet, "no progress and no list of the files written");
    return [a] { return run_demo(*a); };
}

}  // namespace pneuma::tool
