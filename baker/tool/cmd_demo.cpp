// pneuma-bake demo [--out DIR]: the default learned model (or synth -> learn with --relearn) -> bake
// onto two bodies -> clip -> HTML page.
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "commands.hpp"
#include "pneuma/baker/demo.hpp"
#include "progress_bar.hpp"

namespace pneuma::tool {

// The default learned model that ships with pneuma-bake: <prefix>/share/pneuma/default_model.pnml
// for <prefix>/bin/pneuma-bake (installed) and <build>/baker/pneuma-bake (build tree); the
// environment variable PNEUMA_DEFAULT_MODEL overrides it.
static std::string default_model_path() {
    if (const char* e = std::getenv("PNEUMA_DEFAULT_MODEL"); e && *e) return e;
    std::error_code ec;
    const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
    if (ec) return "share/pneuma/default_model.pnml";
    return (exe.parent_path().parent_path() / "share" / "pneuma" / "default_model.pnml").string();
}

int cmd_demo(const Args& args) {
    const char* usage =
        "usage: pneuma-bake demo [--out DIR] [--model MODEL.pnml [--model-report DIR]] [--relearn] [--subjects N] [--seed S]\n"
        "                        [--recording RSP.csv] [--quiet]\n"
        "  --model: the learned model to bake (default: the default model that ships with pneuma-bake,\n"
        "  share/pneuma/default_model.pnml beside its bin/ folder, with its training report in\n"
        "  share/pneuma/default_model_report/); --relearn, --subjects or --seed: synthesise a corpus and\n"
        "  learn a model instead (58 subjects, 15 scans per trial, seed 1 by default: the default model's\n"
        "  settings, about 2 minutes; fewer subjects learn faster)\n"
        "  --recording: a respiration belt CSV at 100 Hz for the clip (default: ../shared/data/respiration/\n"
        "  bio_eventrelated_100hz.csv when present, else procedural rest breathing)";
    baker::DemoOptions o;
    bool quiet = false, recording_given = false, relearn = false, model_report_given = false;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string& a = args[i];
        double v = 0;
        auto value = [&]() {
            if (i + 1 >= args.size() || !parse_number(args[i + 1], v)) return false;
            ++i;
            return true;
        };
        if (a == "--out" && i + 1 < args.size()) o.out = args[++i];
        else if (a == "--recording" && i + 1 < args.size()) o.recording = args[++i], recording_given = true;
        else if (a == "--model" && i + 1 < args.size()) o.model = args[++i];
        else if (a == "--model-report" && i + 1 < args.size()) o.model_report = args[++i], model_report_given = true;
        else if (a == "--relearn") relearn = true;
        else if (a == "--subjects" && value() && v >= 2 && v <= 200 && v == (int)v) o.subjects = (int)v, relearn = true;
        else if (a == "--seed" && value() && v >= 0 && v == (double)(uint64_t)v) o.seed = (uint64_t)v, relearn = true;
        else if (a == "--quiet") quiet = true;
        else return fail("demo: bad or incomplete argument '" + a + "'\n" + usage);
    }
    if (relearn && !o.model.empty()) return fail("demo: --model and --relearn/--subjects/--seed exclude each other\n" + std::string(usage));
    if (model_report_given && o.model.empty()) return fail("demo: --model-report needs --model\n" + std::string(usage));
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
        const std::string def = default_model_path();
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

}  // namespace pneuma::tool
