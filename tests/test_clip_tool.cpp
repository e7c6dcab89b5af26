// pneuma-bake clip / breath / info on clips, end to end through the command line.
#include <doctest/doctest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "clip_support.hpp"
#include "ci.hpp"
#include "tool_support.hpp"

namespace {
using Run = pneuma_test::ToolRun;
Run run(const std::string& args, bool merge_stderr = true) { return pneuma_test::run_tool(args, merge_stderr); }
bool exists(const std::string& p) { return std::ifstream(p).good(); }

// What `clip --sample` printed, row by row against the runtime sampling the .pnc at the row's
// time less `offset` (its source_start_s with --source-time): the header line, the row count,
// the first time and the largest |volume| + |share| difference.
struct Sampled {
    std::string header;
    size_t rows = 0;
    double first = -1, worst = 0;
};
Sampled against_runtime(const std::string& printed, const std::string& pnc, double offset) {
    Sampled out;
    std::istringstream in(printed);
    std::getline(in, out.header);
    pneuma::baker::AlignedBytes bytes;
    REQUIRE(pneuma::baker::read_file(pnc, bytes));
    pn_clip clip;
    REQUIRE(pn_clip_load(bytes.data(), bytes.size(), &clip) == PN_OK);
    std::string line;
    while (std::getline(in, line)) {
        double t, v, s;
        REQUIRE(std::sscanf(line.c_str(), "%lf,%lf,%lf", &t, &v, &s) == 3);
        if (out.rows++ == 0) out.first = t;
        float fv, fs;
        pn_clip_sample(&clip, (float)(t - offset), 0, nullptr, &fv, &fs);
        out.worst = std::max(out.worst, std::fabs(fv - v) + std::fabs(fs - s));
    }
    return out;
}

// A number `pneuma-bake info` printed under "key" (its first occurrence), NaN when absent.
double info_number(const std::string& printed, const std::string& key) {
    const size_t at = printed.find("\"" + key + "\": ");
    return at == std::string::npos ? NAN : std::atof(printed.c_str() + at + key.size() + 4);
}
}  // namespace

TEST_CASE("pneuma-bake breath, clip --sample and info") {
    const std::string pnc = "pneuma_test_run.pnc";
    std::remove(pnc.c_str());
    Run r = run("breath --state exertion --seconds 30 --recover 20 --seed 4 --out " + pnc);
    REQUIRE(r.code == 0);
    CHECK(r.out.find("state exertion") != std::string::npos);
    CHECK(exists(pnc));
    r = run("info " + pnc);
    CHECK(r.code == 0);
    CHECK(r.out.find("\"kind\": \"clip\"") != std::string::npos);
    CHECK(r.out.find("\"compression_ratio\"") != std::string::npos);
    CHECK(r.out.find("\"breath_rate_bpm\"") != std::string::npos);
    CHECK(r.out.find("\"tidal_volume_l\"") != std::string::npos);
    CHECK(r.out.find("\"inhale\"") != std::string::npos);
    CHECK(r.out.find("\"control_count\"") != std::string::npos);
    CHECK(r.out.find("pneuma-bake breath") != std::string::npos);
    // --sample prints CSV at the asked rate, equal to the runtime sampler.
    r = run("clip --sample " + pnc + " --rate 100", false);
    REQUIRE(r.code == 0);
    const Sampled sampled = against_runtime(r.out, pnc, 0.0);
    CHECK(sampled.header == "time_s,volume_l,chest_share");
    CHECK(sampled.rows == 5001);  // 50 s at 100 Hz, both ends
    CHECK(sampled.worst < 2e-5);
    std::remove(pnc.c_str());
}

TEST_CASE("pneuma-bake clip imports a recording and round-trips through --sample") {
    const std::string csv = "pneuma_test_rec.csv", pnc = "pneuma_test_rec.pnc", back = "pneuma_test_back.csv";
    {
        std::ofstream o(csv);
        o << "time,flow (L/min)\n";
        for (int k = 0; k <= 6000; ++k) {  // 60 s at 100 Hz, 12 /min, VT 0.6 L, inspiration negative
            const double t = k / 100.0, ph = std::fmod(t, 5.0) / 5.0;
            double q = 0;
            if (ph < 0.4) q = 0.6 * M_PI / (2 * 2.0) * std::sin(M_PI * ph / 0.4);
            else if (ph < 0.85) {
                const double u = (ph - 0.4) / 0.45, k5 = 5.0;
                q = -0.6 * k5 / 2.25 * std::exp(-k5 * u) / (1 - std::exp(-k5)) * (1 - std::exp(-20 * u));
            }
            o << t << "," << -60.0 * q << "\n";
        }
    }
    Run r = run("clip " + csv + " --out " + pnc);
    REQUIRE(r.code == 0);
    CHECK(r.out.find("units: L/min (from the header)") != std::string::npos);
    CHECK(r.out.find("inspiration: negative (confidence") != std::string::npos);
    CHECK(r.out.find("rate 12.00 /min") != std::string::npos);
    CHECK(r.out.find("smaller than raw 100 Hz float") != std::string::npos);
    r = run("info " + pnc);
    CHECK(r.code == 0);
    CHECK(r.out.find("\"loopable\": true") != std::string::npos);
    CHECK(run("clip --sample " + pnc + " --rate 50 --out " + back).code == 0);
    std::ifstream in(back);
    std::string header;
    std::getline(in, header);
    CHECK(header == "time_s,volume_l,chest_share");
    // Errors name the file and line; a failed run leaves the existing output untouched.
    {
        std::ofstream o(csv);
        o << "time,flow (L/s)\n0,0.1\n0.01,0.2\n0.02,x\n";
    }
    std::ifstream before(pnc, std::ios::binary);
    const std::string old((std::istreambuf_iterator<char>(before)), std::istreambuf_iterator<char>());
    r = run("clip " + csv + " --out " + pnc);
    CHECK(r.code == 1);
    CHECK(r.out.find(csv + ":4: column 2 ('flow (L/s)'): 'x' is not a number") != std::string::npos);
    std::ifstream after(pnc, std::ios::binary);
    CHECK(std::string((std::istreambuf_iterator<char>(after)), std::istreambuf_iterator<char>()) == old);
    // Bad command lines: exit status 2, the message names the option.
    r = run("clip " + csv);
    CHECK(r.code == 2);
    CHECK(r.out.find("--out is required") != std::string::npos);
    r = run("clip " + csv + " --out x.pnc --bogus 1");
    CHECK(r.code == 2);
    CHECK(r.out.find("--bogus") != std::string::npos);
    r = run("breath --state sleepy --out x.pnc");
    CHECK(r.code == 2);
    CHECK(r.out.find("--state: sleepy not in {rest,deep,exertion,panting,speech,sinusoid}") != std::string::npos);
    CHECK(run("clip --sample /nonexistent.pnc").out.find("cannot open") != std::string::npos);
    for (const std::string& f : {csv, pnc, back}) std::remove(f.c_str());
}

TEST_CASE("pneuma-bake clip keeps the source clock: --sample --source-time and info show it, gas and sign options") {
    // 60 s at 50 Hz on a session clock starting at 250 s, semicolons and decimal commas, flow in
    // L/min with inspiration negative, a zero offset of +1 L/min.
    const std::string csv = "pneuma_test_src.csv", pnc = "pneuma_test_src.pnc";
    {
        std::ofstream o(csv);
        o << "Zeit (s);Fluss (l/min)\n";
        for (int k = 0; k <= 3000; ++k) {
            const double t = k / 50.0, ph = std::fmod(t, 4.0) / 4.0;
            double q = 0;  // L/s, inspiration positive: half-sine in, decaying out, a pause
            if (ph < 0.4) q = 0.5 * M_PI / (2 * 1.6) * std::sin(M_PI * ph / 0.4);
            else if (ph < 0.8) q = -0.5 * 5.0 / 1.6 * std::exp(-5.0 * (ph - 0.4) / 0.4) / (1 - std::exp(-5.0));
            char line[64];
            std::snprintf(line, sizeof(line), "%.2f;%.3f\n", 250.0 + t, -60.0 * q + 1.0);
            std::string l(line);
            for (char& c : l)
                if (c == '.') c = ',';
            o << l;
        }
    }
    Run r = run("clip " + csv + " --btps device --out " + pnc);
    REQUIRE(r.code == 0);
    CHECK(r.out.find("decimal commas read (';' between cells)") != std::string::npos);
    CHECK(r.out.find("inspiration: negative (confidence") != std::string::npos);
    CHECK(r.out.find("zero offset: +0.016") != std::string::npos);  // 1 L/min
    CHECK(r.out.find("gas: inspired x 1.0000, expired x 1.0000 (btps: given") != std::string::npos);
    CHECK(r.out.find("source clock: the clip's t = 0 is 25") != std::string::npos);
    r = run("info " + pnc);
    REQUIRE(r.code == 0);
    const double start = info_number(r.out, "source_start_s");
    CHECK(start >= 250.0);
    CHECK(start < 256.0);  // the first whole breath starts within the first 6 s
    // --source-time: the same curve, its times on the recording's clock.
    r = run("clip --sample " + pnc + " --rate 10 --source-time", false);
    REQUIRE(r.code == 0);
    const Sampled sampled = against_runtime(r.out, pnc, start);
    CHECK(sampled.header == "source_time_s,volume_l,chest_share");
    CHECK(sampled.first == doctest::Approx(start).epsilon(1e-6));
    CHECK(sampled.rows > 400);
    CHECK(sampled.worst < 2e-5);
    // Room conditions are options; a bad --btps word is refused.
    r = run("clip " + csv + " --btps ambient --temperature 30 --humidity 40 --pressure 740 --out " + pnc);
    REQUIRE(r.code == 0);
    CHECK(r.out.find("gas: inspired x 1.07") != std::string::npos);  // btps_factor(30, 740, 0.4)
    CHECK(r.out.find("room air at 30 C, 40 % RH, 740 mmHg") != std::string::npos);
    r = run("clip " + csv + " --btps warm --out " + pnc);
    CHECK(r.code == 2);  // a bad command line
    CHECK(r.out.find("--btps: warm is neither a factor > 0 nor auto, ambient or device") != std::string::npos);
    CHECK(run("clip " + csv + " --inspiration positive --out " + pnc).out.find("inspiration: positive (given") != std::string::npos);
    for (const std::string& f : {csv, pnc}) std::remove(f.c_str());
}

TEST_CASE("pneuma-bake clip on the real recording") {
    const std::string path = pneuma_test::require_shared_data("respiration/bio_eventrelated_100hz.csv");
    if (path.empty()) return;
    const std::string pnc = "pneuma_test_real.pnc";
    Run r = run("clip " + path + " --rate 100 --tolerance 0.01 --out " + pnc);
    REQUIRE(r.code == 0);
    CHECK(r.out.find("signal: belt") != std::string::npos);
    CHECK(r.out.find("inspiration: positive") != std::string::npos);
    r = run("info " + pnc);
    REQUIRE(r.code == 0);
    const double ratio = info_number(r.out, "curves_ratio");
    MESSAGE("pneuma-bake info: curves_ratio " << ratio);
    CHECK(ratio >= 20.0);
    std::remove(pnc.c_str());
}
