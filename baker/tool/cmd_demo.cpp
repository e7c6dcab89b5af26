// pneuma-bake demo [--out DIR]: synth -> learn -> bake onto two bodies -> clip -> HTML page.
#include <cstdio>
#include <filesystem>

#include "commands.hpp"
#include "pneuma/baker/demo.hpp"
#include "progress_bar.hpp"

namespace pneuma::tool {

int cmd_demo(const Args& args) {
    const char* usage =
        "usage: pneuma-bake demo [--out DIR] [--subjects N] [--seed S] [--recording RSP.csv] [--quiet]\n"
        "  --recording: a respiration belt CSV at 100 Hz for the clip (default: ../shared/data/respiration/\n"
        "  bio_eventrelated_100hz.csv when present, else procedural rest breathing)";
    baker::DemoOptions o;
    bool quiet = false, recording_given = false;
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
        else if (a == "--subjects" && value() && v >= 2 && v <= 200 && v == (int)v) o.subjects = (int)v;
        else if (a == "--seed" && value() && v >= 0 && v == (double)(uint64_t)v) o.seed = (uint64_t)v;
        else if (a == "--quiet") quiet = true;
        else return fail("demo: bad or incomplete argument '" + a + "'\n" + usage);
    }
    if (recording_given && !std::filesystem::exists(o.recording)) return fail("demo: --recording: cannot open '" + o.recording + "'");
    if (!recording_given) {
        const char* def = "../shared/data/respiration/bio_eventrelated_100hz.csv";
        if (std::filesystem::exists(def)) o.recording = def;
    }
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
