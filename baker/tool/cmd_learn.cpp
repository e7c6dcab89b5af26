// pneuma-bake learn CORPUS --out model.pnml: the paper's learning pipeline over a corpus directory.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>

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
        "                         [--spill-dir DIR] [--quiet]\n"
        "  --memory-budget: above this the shape matrix (36 x triangles x scans bytes) goes to a mapped\n"
        "  temporary file in --spill-dir (default: the system's temporary directory); default 6 GB";
    std::string corpus, out, report_dir;
    baker::LearnOptions opt;
    bool quiet = false;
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
    baker::LearnedModel model;
    baker::LearnReport report;
    if (baker::Status s = baker::learn_model(*source, opt, progress, model, &report); !s) return fail(s.message());
    std::vector<uint8_t> bytes;
    if (baker::Status s = baker::write_model(model, bytes); !s) return fail(s.message());
    if (baker::Status s = baker::write_file_atomic(out, std::span<const uint8_t>(bytes.data(), bytes.size())); !s) return fail(s.message());
    if (baker::Status s = baker::write_training_report(report, model, report_dir); !s) return fail(s.message());
    if (!quiet) std::fprintf(stdout, "%s\nwrote %s (%zu bytes) and the report in %s/\n", baker::training_summary(report, model).c_str(), out.c_str(), bytes.size(), report_dir.c_str());
    return 0;
}

}  // namespace pneuma::tool
