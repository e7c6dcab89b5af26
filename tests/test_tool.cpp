// pneuma-bake on the command line: info (JSON on a good asset, a clear message and exit 1 on a
// bad one), and the CLI11 parser of every command (help, bad options named with exit 2).
#include <doctest/doctest.h>

#include <array>
#include <cstdlib>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "gltf_validator.hpp"
#include "tool_support.hpp"

namespace {
using Run = pneuma_test::ToolRun;
Run run(const std::string& args) { return pneuma_test::run_tool(args); }
}  // namespace

TEST_CASE("pneuma-bake info prints the golden asset as JSON") {
    const Run r = run(std::string("info ") + PNEUMA_TEST_DATA + "/golden_v1.pnb");
    CHECK(r.code == 0);
    CHECK(r.out.find("\"kind\": \"baked\"") != std::string::npos);
    CHECK(r.out.find("\"basis_count\": 4") != std::string::npos);
    CHECK(r.out.find("\"WTAB\"") != std::string::npos);
    CHECK(r.out.find("synthetic-capsule") != std::string::npos);
}

TEST_CASE("pneuma-bake info fails clearly on bad files") {
    const std::string bad = "pneuma_test_bad.pnb";
    {
        std::ifstream in(std::string(PNEUMA_TEST_DATA) + "/golden_v1.pnb", std::ios::binary);
        std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        bytes[100] ^= 0x40;
        std::ofstream(bad, std::ios::binary) << bytes;
    }
    Run r = run("info " + bad);
    CHECK(r.code == 1);
    CHECK(r.out.find(bad) != std::string::npos);
    CHECK(r.out.find("checksum") != std::string::npos);
    r = run("info /nonexistent/file.pnb");
    CHECK(r.code == 1);
    CHECK(r.out.find("cannot open") != std::string::npos);
    { std::ofstream(bad) << "hello world"; }
    r = run("info " + bad);
    CHECK(r.code == 1);
    CHECK(r.out.find("not a Pneuma asset") != std::string::npos);
    r = run("frobnicate");
    CHECK(r.code == 2);
    std::remove(bad.c_str());
}

// ---- The command line (CLI11): help, and bad options named with exit status 2 ---------------

namespace {

// Every option each command accepted before the move to CLI11 (the docs and scripts use them).
const std::pair<const char*, std::vector<const char*>> kOptions[] = {
    {"info", {}},
    {"clip", {"--out", "--sample", "--signal", "--units", "--time", "--time-unit", "--column", "--abdomen", "--rate", "--inspiration",
              "--lowpass", "--drift", "--btps", "--temperature", "--pressure", "--tidal-volume", "--belt-ratio", "--tolerance",
              "--share-tolerance", "--hysteresis", "--min-phase", "--sigh-factor", "--no-trim", "--quiet"}},
    {"breath", {"--state", "--out", "--seconds", "--recover", "--start-effort", "--seed", "--bpm", "--tidal-volume",
                "--inspiration-fraction", "--pause-fraction", "--variability", "--sigh-interval", "--sigh-factor", "--chest-share",
                "--amplitude", "--frequency", "--phrases", "--tolerance", "--sample-rate"}},
    {"synth", {"--out", "--template", "--subjects", "--scans-per-trial", "--extremes", "--seed", "--threads", "--scan-faces", "--quiet"}},
    {"render", {"--out", "--template", "--seed", "--subjects", "--height", "--quiet"}},
    {"learn", {"--out", "--report", "--components", "--beta", "--pose-components", "--bins", "--threads", "--memory-budget",
               "--spill-dir", "--quiet", "--skip-bad", "--pca-only"}},
    {"reconstruct", {"--model", "--out", "--s", "--v", "--gender", "--pose-intensity"}},
    {"bake", {"--model", "--character", "--out", "--gltf", "--clip", "--report", "--joint-map", "--up", "--forward", "--unit-scale",
              "--path", "--table", "--sparsity-mm", "--quantization-mm", "--morph", "--s", "--k", "--no-calibrate", "--no-limb-fit",
              "--no-normals", "--no-pose", "--draco", "--quiet"}},
    {"preview", {"--asset", "--character", "--out", "--s", "--v"}},
    {"demo", {"--out", "--model", "--model-report", "--relearn", "--subjects", "--seed", "--recording", "--quiet"}},
};

// The description part of a help line: what follows the option name and its value by two spaces.
std::string description_of(const std::string& line) {
    const size_t gap = line.find("  ", 2);
    if (gap == std::string::npos) return {};
    const size_t at = line.find_first_not_of(' ', gap);
    return at == std::string::npos ? std::string() : line.substr(at);
}

// The help line of `option` ("  --name VALUE   what it means [allowed, default]"), with its
// description joined when CLI11 put it on the next line; empty when there is none.
std::string help_line(const std::string& help, const std::string& option) {
    std::istringstream in(help);
    std::string line;
    while (std::getline(in, line)) {
        const size_t at = line.find_first_not_of(' ');
        if (at != 2) continue;
        std::string names = line.substr(2, line.find(' ', 2) - 2);
        if (names.rfind("-h,", 0) == 0) names = names.substr(3);
        if (names != option) continue;
        std::string next;
        if (description_of(line).empty() && std::getline(in, next)) line += "  " + next.substr(next.find_first_not_of(' '));
        return line;
    }
    return {};
}

}  // namespace

TEST_CASE("pneuma-bake --help, help CMD and CMD --help print usage with one described line per option and exit 0") {
    Run top = run("--help");
    CHECK(top.code == 0);
    for (const auto& [cmd, options] : kOptions) {
        const std::string command = cmd;
        CAPTURE(command);
        CHECK(top.out.find(std::string("\n  ") + cmd + " ") != std::string::npos);  // in the command list
        const Run help = pneuma_test::run_tool(std::string(cmd) + " --help", false);  // stdout only
        CHECK(help.code == 0);
        CHECK(help.out.find(std::string("Usage: pneuma-bake ") + cmd) != std::string::npos);
        CHECK(help.out.find("\n\n") > 40);  // a summary line, then the paragraph
        for (const char* o : options) {
            const std::string option = o;
            CAPTURE(option);
            const std::string line = help_line(help.out, o);
            CAPTURE(line);
            REQUIRE_MESSAGE(!line.empty(), help.out);
            CHECK(description_of(line).size() > 10);
        }
        CHECK(!help_line(help.out, "--help").empty());
        // help CMD prints the same text.
        const Run same = pneuma_test::run_tool(std::string("help ") + cmd, false);
        CHECK(same.code == 0);
        CHECK(same.out == help.out);
    }
    Run none = run("");
    CHECK(none.code == 2);  // no command: the list, on stderr
    CHECK(none.out.find("Usage: pneuma-bake") != std::string::npos);
    CHECK(run("help").out == top.out);
    Run bad = run("help frobnicate");
    CHECK(bad.code == 2);
    CHECK(bad.out.find("frobnicate") != std::string::npos);
}

TEST_CASE("pneuma-bake help states units, allowed values and defaults") {
    const Run bake = run("bake --help");
    // Defaults come from the library's option structs (BakeOptions: 0.01 mm, 0.02 mm; auto).
    CHECK(help_line(bake.out, "--sparsity-mm").find("(mm) [>= 0, default 0.01]") != std::string::npos);
    CHECK(help_line(bake.out, "--quantization-mm").find("(mm), else float32 [> 0, default 0.02]") != std::string::npos);
    CHECK(help_line(bake.out, "--path").find("--path auto|exact|transfer") != std::string::npos);
    CHECK(help_line(bake.out, "--path").find("[default auto]") != std::string::npos);
    CHECK(help_line(bake.out, "--s").find("[in [0, 1], default 0.5]") != std::string::npos);
    CHECK(help_line(bake.out, "--model").find("M.pnml REQUIRED") != std::string::npos);
    const Run learn = run("learn --help");
    CHECK(help_line(learn.out, "--components").find("[in [1, 1024], default 20]") != std::string::npos);
    CHECK(help_line(learn.out, "--memory-budget").find("(GiB)") != std::string::npos);
    CHECK(help_line(learn.out, "--memory-budget").find("default 6]") != std::string::npos);
    const Run clip = run("clip --help");
    CHECK(help_line(clip.out, "--lowpass").find("Hz") != std::string::npos);
    CHECK(help_line(clip.out, "--tolerance").find("litres [> 0, default 0.01]") != std::string::npos);
    const Run breath = run("breath --help");
    CHECK(help_line(breath.out, "--state").find("rest|deep|exertion|panting|speech|sinusoid") != std::string::npos);
    CHECK(breath.out.find("State presets") != std::string::npos);  // the preset table, from pn_breath_params_preset
    const Run demo = run("demo --help");
    CHECK(help_line(demo.out, "--model-report").find("needs --model") != std::string::npos);
    CHECK(help_line(demo.out, "--subjects").find("not with --model") != std::string::npos);
}

TEST_CASE("pneuma-bake bad options: exit status 2 and a message naming the option (and the allowed range or values)") {
    struct Case {
        const char* args;
        std::vector<const char*> said;
    };
    const Case cases[] = {
        // an unknown option, for every command
        {"info x.pnb --frobnicate", {"--frobnicate"}},
        {"clip in.csv --out o.pnc --frobnicate 1", {"--frobnicate"}},
        {"breath --state rest --out o.pnc --frobnicate", {"--frobnicate"}},
        {"synth --out d --frobnicate", {"--frobnicate"}},
        {"render --out d --frobnicate", {"--frobnicate"}},
        {"learn corpus --out m.pnml --frobnicate", {"--frobnicate"}},
        {"reconstruct --model m.pnml --s 0.5 --v 1 --out o.obj --frobnicate", {"--frobnicate"}},
        {"bake --model m.pnml --character c.obj --out o.pnb --frobnicate", {"--frobnicate"}},
        {"preview --asset a.pnb --character c.obj --out o.obj --frobnicate", {"--frobnicate"}},
        {"demo --frobnicate", {"--frobnicate"}},
        // a missing value, a missing required option
        {"bake --character c.obj --out o.pnb --model", {"--model", "missing"}},
        {"preview --asset a.pnb --out o.obj --character", {"--character", "missing"}},
        {"bake --character c.obj --out o.pnb", {"--model is required"}},
        {"reconstruct --model m.pnml --s 0.5 --out o.obj", {"--v is required"}},
        {"info", {"FILE is required"}},
        {"clip in.csv", {"--out is required"}},
        // a value out of range, not a number, not one of the names
        {"bake --model m.pnml --character c.obj --out o.pnb --s 2", {"--s: 2 is outside [0, 1]"}},
        {"bake --model m.pnml --character c.obj --out o.pnb --sparsity-mm -1", {"--sparsity-mm: -1 is below 0"}},
        {"bake --model m.pnml --character c.obj --out o.pnb --k 0", {"--k: 0 is below 1"}},
        {"bake --model m.pnml --character c.obj --out o.pnb --unit-scale abc", {"--unit-scale: abc is not a number"}},
        {"bake --model m.pnml --character c.obj --out o.pnb --path sideways", {"--path: sideways not in {auto,exact,transfer}"}},
        {"bake --model m.pnml --character c.obj --out o.pnb --up up", {"--up: up not in {auto,+x,-x,+y,-y,+z,-z,x,y,z}"}},
        {"learn corpus --out m.pnml --components 0", {"--components: 0 is outside [1, 1024]"}},
        {"render --out d --height 50", {"--height: 50 is outside [200, 4000]"}},
        {"synth --out d --seed -1", {"--seed: -1 is below 0"}},
        {"reconstruct --model m.pnml --s 0.5 --v 1 --out o.obj --gender 3", {"--gender: 3 is outside [0, 1]"}},
        {"clip in.csv --out o.pnc --btps warm", {"--btps: warm is neither a factor > 0 nor auto, ambient or device"}},
        {"breath --state rest --out o.pnc --phrases 1-3", {"--phrases: item '1-3' is not START:DURATION"}},
        {"demo --model m.pnml --relearn", {"--model excludes --relearn"}},
        {"demo --model-report r", {"--model-report requires --model"}},
    };
    for (const Case& c : cases) {
        const std::string args = c.args;
        CAPTURE(args);
        const Run r = run(c.args);
        CAPTURE(r.out);
        CHECK(r.code == 2);
        for (const char* s : c.said) CHECK(r.out.find(s) != std::string::npos);
        CHECK(r.out.find("--help") != std::string::npos);  // where to read the options
    }
    // An axis value such as -y after --up is a value, not an option (the next error is the
    // missing --model, not "-y").
    const Run axis = run("bake --up -y --forward -z --character c.obj --out o.pnb");
    CHECK(axis.code == 2);
    CHECK(axis.out.find("--model is required") != std::string::npos);
    // A bare axis is its positive direction: --up z is accepted (as +z).
    const Run bare = run("bake --up z --forward x --character c.obj --out o.pnb");
    CHECK(bare.code == 2);
    CHECK(bare.out.find("--model is required") != std::string::npos);
}

// ---- The glTF check the tests run on every GLB they write -----------------------------------

TEST_CASE("glTF validator check: a GLB pneuma-bake writes passes, the same GLB cut short or with a wrong version fails") {
    const std::string dir = "pneuma_test_validator";
    std::string cmd = "mkdir -p " + dir;
    REQUIRE(std::system(cmd.c_str()) == 0);
    const std::string model = std::string(PNEUMA_TEST_DATA) + "/golden_v1.pnml", obj = dir + "/body.obj", glb = dir + "/body.glb";
    REQUIRE(run("reconstruct --model " + model + " --s 0.5 --v 0 --out " + obj).code == 0);
    REQUIRE(run("bake --quiet --model " + model + " --character " + obj + " --out " + dir + "/body.pnb --gltf " + glb).code == 0);
    const pneuma_test::GltfValidation good = pneuma_test::run_gltf_validator({glb});
    if (good.code == 77) return pneuma_test::skip("glTF validator: " + good.out);
    CHECK_MESSAGE(good.code == 0, good.out);
    CHECK(good.out.find(": 0 errors") != std::string::npos);
    std::string bytes;
    {
        std::ifstream in(glb, std::ios::binary);
        bytes.assign((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    }
    REQUIRE(bytes.size() > 100);
    const std::string cut = dir + "/cut.glb", version = dir + "/version.glb";
    std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
    std::string v3 = bytes;
    v3[4] = 3;  // the GLB header's version: 2 is the only one there is
    std::ofstream(version, std::ios::binary) << v3;
    for (const std::string& f : {cut, version}) {
        CAPTURE(f);
        const pneuma_test::GltfValidation bad = pneuma_test::run_gltf_validator({f});
        CHECK_MESSAGE(bad.code == 1, bad.out);
        CHECK(bad.out.find(" 0 errors") == std::string::npos);
    }
    cmd = "rm -rf " + dir;
    CHECK(std::system(cmd.c_str()) == 0);
}
