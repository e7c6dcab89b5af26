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

int cmd_learn(const Args& args) {
    const char* usage =
        "usage: pneuma-bake learn CORPUS --out model.pnml [--report DIR] [--components M] [--beta B]\n"
        "                         [--pose-components N] [--bins K] [--threads T] [--memory-budget GB]\n"
        "                         [--spill-dir DIR] [--skip-bad] [--pca-only] [--quiet]\n"
        "  every scan is checked first; unusable ones (unreadable, damaged, wrong vertex count, NaN) are\n"
        "  listed (also in DIR/bad_scans.json) and learning stops, unless --skip-bad: then it learns from the rest\n"
        "  --pca-only: components 1-2 are plain principal components (default: the fitted chest and stomach\n"
        "  directions, the rest principal components off that plane; docs/learn.md)\n"
        "  --memory-budget: above this the shape matrix (36 x triangles x scans bytes) goes to a mapped\n"
        "  temporary file in --spill-dir (default: the system's temporary directory); default 6 GB";
    std::string corpus, out, report_dir;
    baker::LearnOptions opt;
    bool quiet = false, skip_bad = false;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string& a = args[i];
        auto value = [&](double& v) {
            if (i + 1 >= args.size() || !parse_number(args[i + 1], v)) return false;
            ++i;
            return true;
        };
        double v = 0;
        if (a == "--out" && i + 1 < args.size()) out = args[++i];
        else if (a == "--report" && i + 1 < args.size()) report_dir = args[++i];
        else if (a == "--components" && value(v) && v >= 1 && v <= 1024) opt.components = (uint32_t)v;
        else if (a == "--beta" && value(v) && v > 0) opt.beta = (float)v;
        else if (a == "--pose-components" && value(v) && v >= 0 && v <= 765) opt.pose_components = (uint32_t)v;
        else if (a == "--bins" && value(v) && v >= 1 && v <= 1024) opt.type_bins = (uint32_t)v;
        else if (a == "--threads" && value(v) && v >= 1 && v <= 64) opt.threads = (uint32_t)v;
        else if (a == "--memory-budget" && value(v) && v >= 0 && v <= 1e6) opt.max_memory_bytes = uint64_t(v * double(1ull << 30));
        else if (a == "--spill-dir" && i + 1 < args.size()) opt.spill_directory = args[++i];
        else if (a == "--quiet") quiet = true;
        else if (a == "--skip-bad") skip_bad = true;
        else if (a == "--pca-only") opt.chest_stomach_plane = false;
        else if (a.rfind("--", 0) != 0 && corpus.empty()) corpus = a;
        else return fail("learn: bad or incomplete argument '" + a + "'\n" + usage);
    }
    if (corpus.empty() || out.empty()) return fail(std::string("learn: CORPUS and --out are required\n") + usage);
    if (report_dir.empty()) report_dir = out + ".report";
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

}  // namespace pneuma::tool
