// pneuma-bake synth: the synthetic breathing-scan corpus (see pneuma/baker/synth_corpus.hpp).
#include <cstdio>
#include <filesystem>

#include "commands.hpp"
#include "progress_bar.hpp"
#include "pneuma/baker/synth_corpus.hpp"
#include "template_arg.hpp"

namespace pneuma::tool {

int cmd_synth(const Args& args) {
    const char* usage =
        "usage: pneuma-bake synth --out DIR [--subjects N] [--scans-per-trial K] [--extremes E] [--seed S]\n"
        "                         [--template MESH.obj|.gltf|.glb] [--threads T] [--scan-faces] [--quiet]";
    baker::SynthOptions opt;
    std::string out, template_path;
    bool quiet = false;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string& a = args[i];
        double v = 0;
        auto value = [&]() {
            if (i + 1 >= args.size() || !parse_number(args[i + 1], v)) return false;
            ++i;
            return true;
        };
        if (a == "--out" && i + 1 < args.size()) out = args[++i];
        else if (a == "--template" && i + 1 < args.size()) template_path = args[++i];
        else if (a == "--subjects" && value() && v >= 1 && v <= 9999 && v == (int)v) opt.subjects = (int)v;
        else if (a == "--scans-per-trial" && value() && v >= 0 && v <= 10000 && v == (int)v) opt.scans_per_trial = (int)v;
        else if (a == "--extremes" && value() && v >= 0 && v <= 100 && v == (int)v) opt.extremes = (int)v;
        else if (a == "--seed" && value() && v >= 0 && v <= 9007199254740992.0 && v == (double)(uint64_t)v) opt.seed = (uint64_t)v;
        else if (a == "--threads" && value() && v >= 1 && v <= 256 && v == (int)v) opt.threads = (int)v;
        else if (a == "--scan-faces") opt.scan_faces = true;
        else if (a == "--quiet") quiet = true;
        else return fail("synth: bad or incomplete argument '" + a + "'\n" + usage);
    }
    if (out.empty()) return fail(std::string("synth: --out DIR is required\n") + usage);
    {
        // Refused before the (slow) template is built; write_synthetic_corpus checks again.
        std::error_code ec;
        if (std::filesystem::exists(out, ec) && !(std::filesystem::is_directory(out, ec) && std::filesystem::is_empty(out, ec)))
            return fail(out + ": exists and is not an empty directory (choose a new --out)");
    }
    ProgressBar bar;
    if (!quiet) ProgressBar::draw(&bar, 0.f, "template");
    baker::RiggedBody loaded;
    const baker::RiggedBody* tmpl = nullptr;
    if (baker::Status s = load_template_arg(template_path, loaded, tmpl); !s) return fail("synth: " + s.message());
    if (!quiet) opt.progress = {&ProgressBar::draw, &bar};
    baker::SynthSummary summary;
    if (baker::Status s = baker::write_synthetic_corpus(*tmpl, opt, out, &summary); !s) return fail(s.message());
    if (!quiet)
        std::fprintf(stderr, "wrote %zu scans of %d subjects to %s (%.1f MB) in %.1f s\n", summary.scans, opt.subjects,
                     out.c_str(), summary.bytes / 1e6, summary.seconds);
    return 0;
}

}  // namespace pneuma::tool
