// pneuma-bake learn / reconstruct / info on a corpus directory written by the test fixture.
#include <doctest/doctest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "corpus_fixture.hpp"
#include "tool_support.hpp"
#include "pneuma/baker/corpus.hpp"
#include "pneuma/baker/io.hpp"
#include "pneuma/baker/model_file.hpp"

namespace fs = std::filesystem;

namespace {
using Run = pneuma_test::ToolRun;
Run run(const std::string& args) { return pneuma_test::run_tool(args); }
bool contains(const std::string& s, const std::string& what) { return s.find(what) != std::string::npos; }

// A small corpus directory, written once per process and removed at exit.
struct TempDir {
    std::string path;
    ~TempDir() {
        std::error_code ec;
        if (!path.empty()) fs::remove_all(path, ec);
    }
};
const std::string& corpus_dir() {
    static const TempDir dir{[] {
        const std::string d = (fs::temp_directory_path() / ("pneuma_learn_corpus_" + std::to_string(::getpid()))).string();
        pneuma_test::FixtureOptions o;
        o.rings = 32;
        o.ring_vertices = 20;
        o.subjects = 4;
        o.scans_per_trial = 5;
        pneuma_test::FixtureCorpus c(o);
        const pneuma::baker::Status s = c.write(d);
        REQUIRE_MESSAGE(s.ok(), s.message());
        return d;
    }()};
    return dir.path;
}
}  // namespace

TEST_CASE("pneuma-bake learn writes a model and a report that info and reconstruct read") {
    const std::string dir = corpus_dir();
    const std::string model = dir + "/model.pnml";
    Run r = run("learn " + dir + " --out " + model + " --components 8");
    INFO(r.out);
    REQUIRE(r.code == 0);
    CHECK(contains(r.out, "of the variance"));
    CHECK(contains(r.out, "%"));  // the progress bar
    for (const char* f : {"report.json", "summary.txt", "fig10_coefficient_vs_volume.svg", "fig11_slopes_per_type.svg",
                          "fig12_weight_functions.svg", "variance_explained.svg"})
        CHECK_MESSAGE(fs::exists(model + ".report/" + std::string(f)), f);
    // ground_truth.json sits beside the corpus but is never read: deleting it changes nothing.
    std::vector<uint8_t> before;
    {
        std::ifstream in(model, std::ios::binary);
        before.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    fs::rename(dir + "/ground_truth.json", dir + "/ground_truth.moved");
    r = run("learn " + dir + " --out " + dir + "/model2.pnml --components 8 --quiet --threads 1");
    fs::rename(dir + "/ground_truth.moved", dir + "/ground_truth.json");
    REQUIRE(r.code == 0);
    {
        std::ifstream in(dir + "/model2.pnml", std::ios::binary);
        const std::vector<uint8_t> after((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        CHECK(before == after);
    }

    r = run("info " + model);
    INFO(r.out);
    CHECK(r.code == 0);
    CHECK(contains(r.out, "\"kind\": \"model\""));
    CHECK(contains(r.out, "\"basis_count\": 8"));

    const std::string obj = dir + "/inhale.obj";
    r = run("reconstruct --model " + model + " --s 0.5 --v 1.0 --gender female --out " + obj);
    INFO(r.out);
    CHECK(r.code == 0);
    size_t v_lines = 0;
    {
        std::ifstream in(obj);
        std::string line;
        while (std::getline(in, line)) v_lines += line.rfind("v ", 0) == 0;
    }
    CHECK(v_lines == 32u * 20u + 2u);
    r = run("reconstruct --model " + model + " --s 0.5 --out " + dir + "/nov.obj");
    CHECK(r.code != 0);
    CHECK(!fs::exists(dir + "/nov.obj"));
}

TEST_CASE("pneuma-bake learn fails clearly on a bad corpus and writes nothing") {
    const std::string dir = corpus_dir();
    const std::string bad = dir + "_bad";
    fs::remove_all(bad);
    fs::create_directories(bad);
    Run r = run("learn " + bad + " --out " + bad + "/m.pnml");
    CHECK(r.code == 1);
    CHECK(contains(r.out, "manifest.json"));
    CHECK(!fs::exists(bad + "/m.pnml"));
    // A manifest missing the regions field: the message names the field.
    std::string manifest;
    {
        std::ifstream in(dir + "/manifest.json");
        manifest.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    fs::copy(dir + "/template.ply", bad + "/template.ply");
    {
        std::string m = manifest;
        const size_t at = m.find("\"regions\"");
        REQUIRE(at != std::string::npos);
        m.replace(at, 9, "\"regionz\"");
        std::ofstream(bad + "/manifest.json") << m;
    }
    r = run("learn " + bad + " --out " + bad + "/m.pnml");
    CHECK(r.code == 1);
    CHECK(contains(r.out, "regions"));
    CHECK(!fs::exists(bad + "/m.pnml"));
    // A scan file that is missing: the message names it.
    std::ofstream(bad + "/manifest.json") << manifest;
    r = run("learn " + bad + " --out " + bad + "/m.pnml");
    CHECK(r.code == 1);
    CHECK(contains(r.out, ".ply"));
    CHECK(!fs::exists(bad + "/m.pnml"));
    fs::remove_all(bad);
}

TEST_CASE("pneuma-bake info rejects a damaged model") {
    const std::string dir = corpus_dir();
    const std::string model = dir + "/model.pnml";
    if (!fs::exists(model)) REQUIRE(run("learn " + dir + " --out " + model + " --quiet").code == 0);
    std::string bytes;
    {
        std::ifstream in(model, std::ios::binary);
        bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    bytes[bytes.size() / 2] ^= 0x10;
    const std::string bad = dir + "/damaged.pnml";
    std::ofstream(bad, std::ios::binary) << bytes;
    const Run r = run("info " + bad);
    CHECK(r.code == 1);
    CHECK(contains(r.out, "checksum"));
}

TEST_CASE("pneuma-bake compact writes a version-2 model that info, reconstruct and bake read, and refuses bad options") {
    const std::string dir = corpus_dir();
    const std::string model = dir + "/model.pnml", compact = dir + "/model_v2.pnml";
    if (!fs::exists(model)) REQUIRE(run("learn " + dir + " --out " + model + " --quiet").code == 0);
    Run r = run("compact " + model + " --out " + compact);
    INFO(r.out);
    REQUIRE(r.code == 0);
    CHECK(contains(r.out, "14-bit integers"));
    CHECK(contains(r.out, "largest change"));
    CHECK(fs::file_size(compact) < fs::file_size(model));
    r = run("info " + compact);
    CHECK(r.code == 0);
    CHECK(contains(r.out, "\"GBPK\""));
    CHECK(contains(r.out, "packed integers (.pnml version 2)"));
    CHECK(run("reconstruct --model " + compact + " --s 0.5 --v 1 --out " + dir + "/v2.obj").code == 0);
    CHECK(run("bake --model " + compact + " --character " + dir + "/v2.obj --out " + dir + "/v2.pnb").code == 0);
    // --bits outside 2..16, a missing --out, a damaged input: clear errors, nothing written.
    r = run("compact " + model + " --out " + dir + "/b.pnml --bits 20");
    CHECK(r.code != 0);
    CHECK(contains(r.out, "--bits"));
    CHECK(!fs::exists(dir + "/b.pnml"));
    r = run("compact " + model);
    CHECK(r.code != 0);
    CHECK(contains(r.out, "--out"));
    r = run("compact " + dir + "/missing.pnml --out " + dir + "/b.pnml");
    CHECK(r.code != 0);
    CHECK(contains(r.out, "missing.pnml"));
    CHECK(!fs::exists(dir + "/b.pnml"));
}
