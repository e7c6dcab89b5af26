// pneuma-bake learn CORPUS --out model.pnml: the paper's learning pipeline over a corpus directory.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "commands.hpp"
#include "progress_bar.hpp"
#include "pneuma/baker/corpus.hpp"
#include "pneuma/baker/io.hpp"
#include "pneuma/baker/learn.hpp"
#include "pneuma/baker/training_report.hpp"

namespace pneuma::tool {

namespace {

struct LearnArgs {
    std::string corpus, out, report_dir;
    baker::LearnOptions opt;
    double memory_gb = 0;
    bool quiet = false, skip_bad = false;
};

int run_learn(LearnArgs& a) {
    const std::string &corpus = a.corpus, &out = a.out;
    baker::LearnOptions& opt = a.opt;
    const bool quiet = a.quiet, skip_bad = a.skip_bad;
    opt.max_memory_bytes = uint64_t(a.memory_gb * double(1ull << 30));
    std::string report_dir = a.report_dir.empty() ? out + ".report" : a.report_dir;
    std::unique_ptr<baker::ScanSource> source;
    if (baker::Status s = baker::open_corpus(corpus, source); !s) return fail(s.message());
    ProgressBar bar;
    baker::Progress progress;
    if (!quiet) progress = {&ProgressBar::draw, &bar};
    // Every scan is read once before learning: a partly unreadable corpus gets the whole list
    // of what failed and why, before any work is done (docs/reliability.md).
    const auto t_check = std::chrono::steady_clock::now();
    std::vector<baker::BadScan> bad;
    if (baker::Status s = baker::check_scans(*source, progress, bad); !s) return fail(s.message());
    const double seconds_check = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_check).count();
    const std::string bad_list = report_dir + "/bad_scans.json";
    if (!bad.empty()) {
        std::string msg = "learn: " + std::to_string(bad.size()) + " of " + std::to_string(source->scan_count()) +
                          " scans cannot be used:\n";
        for (size_t i = 0; i < bad.size() && i < 100; ++i) msg += "  " + bad[i].file + ": " + bad[i].reason + "\n";
        if (bad.size() > 100) msg += "  ... and " + std::to_string(bad.size() - 100) + " more\n";
        if (baker::Status s = baker::write_bad_scans(bad, bad_list); !s) return fail(s.message());
        msg += "  (the full list is in " + bad_list + ")";
        if (!skip_bad)
            return fail(msg + "\nlearn: stopped before learning; fix or remove these scans, or pass --skip-bad to learn from the other " +
                        std::to_string(source->scan_count() - bad.size()));
        std::fprintf(stderr, "%s\nlearn: --skip-bad: learning from the other %zu scans\n", msg.c_str(), source->scan_count() - bad.size());
    } else {
        std::error_code ec;
        std::filesystem::remove(bad_list, ec);  // a list from an earlier run no longer holds
    }
    baker::ScanSubset good(*source, bad);
    baker::LearnedModel model;
    baker::LearnReport report;
    if (baker::Status s = baker::learn_model(good, opt, progress, model, &report); !s) return fail(s.message());
    report.skipped_scans = std::move(bad);
    report.seconds_check = seconds_check;
    std::vector<uint8_t> bytes;
    if (baker::Status s = baker::write_model(model, bytes); !s) return fail(s.message());
    if (baker::Status s = baker::write_file_atomic(out, std::span<const uint8_t>(bytes.data(), bytes.size())); !s) return fail(s.message());
    if (baker::Status s = baker::write_training_report(report, model, report_dir); !s) return fail(s.message());
    if (!quiet) std::fprintf(stdout, "%s\nwrote %s (%zu bytes) and the report in %s/\n", baker::training_summary(report, model).c_str(), out.c_str(), bytes.size(), report_dir.c_str());
    return 0;
}

}  // namespace

Runner cmd_learn(CLI::App& app) {
    app.description(
        "learn the breathing model from registered scans\n\n"
        "The paper's sections 3.1, 4, 5 and 6 over a folder of registered scans (pneuma-bake synth's corpus, or your\n"
        "own in its layout, docs/format.md): SCAPE deformations per scan, the breathing components and their\n"
        "weights over breathing type s and volume v, and the breathing pose. Writes the model (.pnml) and a training\n"
        "report (summary.txt, report.json, figures 10-12). Every scan is checked first; unusable ones (unreadable,\n"
        "damaged, wrong vertex count, NaN) are listed, also in DIR/bad_scans.json, and learning stops unless\n"
        "--skip-bad. A progress bar on stderr. Docs: docs/learn.md.\n");
    auto a = std::make_shared<LearnArgs>();
    a->memory_gb = double(a->opt.max_memory_bytes) / double(1ull << 30);
    app.add_option("CORPUS", a->corpus, "the corpus folder (manifest.json and scans)")->required();
    app.add_option("--out", a->out, "the model to write")->type_name("model.pnml")->required();
    app.add_option("--report", a->report_dir, "folder of the training report")->type_name("DIR")->default_str("OUT.report");
    app.add_option("--components", a->opt.components, "breathing components M (the paper: 20)")->type_name("M")->check(in_range(1, 1024));
    app.add_option("--beta", a->opt.beta, "smoothness weight of eq. 5, relative to the mean squared template edge")
        ->type_name("B")->check(above(0));
    app.add_option("--pose-components", a->opt.pose_components, "pose components N (the paper: 4)")->type_name("N")->check(in_range(0, 765));
    app.add_option("--bins", a->opt.type_bins, "breathing type bins of the weight table (the paper: 10 of 10%)")
        ->type_name("K")->check(in_range(1, 1024));
    app.add_option("--threads", a->opt.threads, "worker threads")->type_name("T")->check(in_range(1, 64));
    app.add_option("--memory-budget", a->memory_gb, "above this size (GiB) the shape matrix (36 x triangles x scans bytes) goes to a "
                   "mapped temporary file in --spill-dir")->type_name("GB")->check(in_range(0, 1e6));
    app.add_option("--spill-dir", a->opt.spill_directory, "folder for that file")->type_name("DIR")->default_str("the system's temporary folder");
    app.add_flag("--skip-bad", a->skip_bad, "learn from the usable scans when some cannot be used (they are listed)");
    app.add_flag_callback("--pca-only", [a]() { a->opt.chest_stomach_plane = false; },
                          "components 1-2 as plain principal components (default: the fitted chest and stomach directions, "
                          "the rest principal components off that plane; docs/learn.md)");
    app.add_flag("--quiet", a->quiet, "no progress bar and no summary");
    return [a] { return run_learn(*a); };
}

}  // namespace pneuma::tool
