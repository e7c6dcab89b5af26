// TEST FIXTURE command: writes the test fixture's synthetic corpus (corpus_fixture.hpp) as a
// corpus directory, for scripts/learn-scale.sh. Not a product tool (issue 3's synth is).
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "corpus_fixture.hpp"

int main(int argc, char** argv) {
    pneuma_test::FixtureOptions o;
    std::string out;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        auto num = [&](uint32_t& v) {
            if (i + 1 >= argc) return false;
            v = (uint32_t)std::strtoul(argv[++i], nullptr, 10);
            return v > 0;
        };
        bool ok = true;
        if (a == "--subjects") ok = num(o.subjects);
        else if (a == "--trials") ok = num(o.trials_per_subject);
        else if (a == "--scans") ok = num(o.scans_per_trial);
        else if (a == "--rings") ok = num(o.rings);
        else if (a == "--ring-vertices") ok = num(o.ring_vertices);
        else if (a == "--seed") ok = num(o.seed);
        else if (a.rfind("--", 0) != 0 && out.empty()) out = a;
        else ok = false;
        if (!ok) {
            std::fprintf(stderr,
                         "usage: pneuma_make_corpus DIR [--subjects N] [--trials T] [--scans S] [--rings K] [--ring-vertices A] [--seed X]\n");
            return 2;
        }
    }
    if (out.empty()) {
        std::fprintf(stderr, "pneuma_make_corpus: DIR is required\n");
        return 2;
    }
    pneuma_test::FixtureCorpus c(o);
    std::fprintf(stderr, "writing %zu scans of %zu vertices to %s\n", c.scan_count(), c.mesh().vertex_count(), out.c_str());
    if (auto s = c.write(out); !s) {
        std::fprintf(stderr, "pneuma_make_corpus: %s\n", s.message().c_str());
        return 1;
    }
    return 0;
}
