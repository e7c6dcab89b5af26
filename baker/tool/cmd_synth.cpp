// pneuma-bake synth: the synthetic breathing-scan corpus (see pneuma/baker/synth_corpus.hpp).
#include <cstdio>
#include <filesystem>

#include "commands.hpp"
#include "progress_bar.hpp"
#include "pneuma/baker/synth_corpus.hpp"
#include "template_arg.hpp"

namespace pneuma::tool {

namespace {

struct SynthArgs {
    baker::SynthOptions opt;
    std::string out, template_path;
    bool quiet = false;
};

int run_synth(SynthArgs& a) {
    {
        // Refused before the (slow) template is built; write_synthetic_corpus checks again.
        std::error_code ec;
        if (std::filesystem::exists(a.out, ec) && !(std::filesystem::is_directory(a.out, ec) && std::filesystem::is_empty(a.out, ec)))
            return fail(a.out + ": exists and is not an empty directory (choose a new --out)");
    }
    ProgressBar bar;
    if (!a.quiet) ProgressBar::draw(&bar, 0.f, "template");
    baker::RiggedBody loaded;
    const baker::RiggedBody* tmpl = nullptr;
    if (baker::Status s = load_template_arg(a.template_path, loaded, tmpl); !s) return fail("synth: " + s.message());
    if (!a.quiet) a.opt.progress = {&ProgressBar::draw, &bar};
    baker::SynthSummary summary;
    if (baker::Status s = baker::write_synthetic_corpus(*tmpl, a.opt, a.out, &summary); !s) return fail(s.message());
    if (!a.quiet)
        std::fprintf(stderr, "wrote %zu scans of %d subjects to %s (%.1f MB) in %.1f s\n", summary.scans, a.opt.subjects,
                     a.out.c_str(), summary.bytes / 1e6, summary.seconds);
    return 0;
}

}  // namespace

Runner cmd_synth(CLI::App& app) {
    app.description(
        "write a synthetic breathing-scan corpus (progress bar)\n\n"
        "Makes the registered scans the learner needs, since the paper's are not public: subjects drawn from the\n"
        "shape space (sex, height, BMI, muscularity, proportions) over the body template, each breathing with\n"
        "its own traits; per subject a normal, a chest and a stomach trial with scans at random instants of the\n"
        "cycle, plus full inhales and exhales. Writes PLY scans, a manifest and ground_truth.json (tests only) into\n"
        "a new folder. The same seed gives the same bytes. Docs: docs/body.md.\n");
    auto a = std::make_shared<SynthArgs>();
    app.add_option("--out", a->out, "the corpus folder to create (must not exist, or be empty)")->type_name("DIR")->required();
    app.add_option("--subjects", a->opt.subjects, "number of subjects (the paper: 58)")->type_name("N")->check(in_range(1, 9999));
    app.add_option("--scans-per-trial", a->opt.scans_per_trial, "scans of each of the normal, chest and stomach trials per subject")
        ->type_name("K")->check(in_range(0, 10000));
    app.add_option("--extremes", a->opt.extremes, "full inhales and full exhales per subject, each")->type_name("E")->check(in_range(0, 100));
    app.add_option("--seed", a->opt.seed, "random seed: subjects, their breathing and the scan instants")->type_name("S")->check(at_least(0));
    add_template_option(app, a->template_path);
    app.add_option("--threads", a->opt.threads, "worker threads")->type_name("T")->check(in_range(1, 256))->default_str("all cores");
    app.add_flag("--scan-faces", a->opt.scan_faces, "also write the triangles into every scan PLY (bigger files)");
    app.add_flag("--quiet", a->quiet, "no progress bar and no summary");
    return [a] { return run_synth(*a); };
}

}  // namespace pneuma::tool
