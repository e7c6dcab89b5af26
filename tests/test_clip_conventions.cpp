// Breath clips from spirometer and belt exports in every convention, made from the real belt
// recording (../shared/data/respiration/bio_eventrelated_100hz.csv, its RSP column scaled to a
// median tidal volume of 0.5 L; clip_exports.hpp). With no options beyond what a device would
// state (room conditions for an ambient device), each clip must match the true volume on the
// source's own clock: correlation >= 0.99 and RMS <= 0.02 L, both after removing what is slower
// than 30 s (the importer removes drift, and the loop closes the clip), and the median tidal
// volume within 3 %. The measures come from the .pnc as the runtime samples it, at the times its
// metadata's source_start_s gives; the importer's report is only printed.
#include <doctest/doctest.h>

#include <cstdio>
#include <string>
#include <vector>

#include "clip_exports.hpp"

using namespace pneuma_test;
namespace pb = pneuma::baker;

namespace {

struct Case {
    ExportSpec spec;
    pb::ClipImportOptions opt;
    std::string kind = "flow";  // what the importer must find
    std::string sign;           // "positive" / "negative" expected in the report, or empty
};

ExportSpec flow_export(const char* name, double rate, double unit, int sign, const char* header, char delim = ',') {
    return ExportSpec{.name = name, .rate_hz = rate, .unit = unit, .inspiration_sign = sign, .header = header, .delimiter = delim};
}

// Room air at 22 C, 50 % RH, 760 mmHg (the importer's stated defaults) warmed and humidified
// to body conditions: the factor an ambient-reading device's inspired flow is short by.
const double kRoomAir = pb::btps_factor(22.0, 760.0, 0.5);

std::vector<Case> cases() {
    std::vector<Case> c;
    auto add = [&](ExportSpec s, const std::string& sign, pb::ClipImportOptions o = {}, const std::string& kind = "flow") {
        c.push_back(Case{std::move(s), o, kind, sign});
    };
    // The exports of issue 17.
    add(flow_export("Time [s],Flow [L/min], 100 Hz, inspiration negative", 100, 60, -1, "Time [s],Flow [L/min]"), "negative");
    {
        ExportSpec s = flow_export("no header, TAB, mL/s, 200 Hz, +0.9 L/min offset, expired gas 8 % larger", 200, 1000, 1, "", '\t');
        s.offset_l_s = 0.9 / 60, s.inspired_factor = 1.08, s.noise_l_s = 0.005;
        add(s, "positive");
    }
    {
        ExportSpec s = flow_export("Zeit (s);Fluss (l/s), decimal commas, 50 Hz", 50, 1, 1, "Zeit (s);Fluss (l/s)", ';');
        s.decimal_comma = true;
        add(s, "positive");
    }
    {
        ExportSpec s = flow_export("impedance 0..1, 125 Hz, time printed to 5 significant digits", 125, 1, 1, "Time (s),Impedance");
        s.kind = ExportSpec::belt, s.time_digits = 5;
        add(s, "positive", {}, "belt");
    }
    // Units, signs, headers, delimiters and rates.
    add(flow_export("L/s, 25 Hz, no header", 25, 1, 1, ""), "positive");
    {
        ExportSpec s = flow_export("L/s, 1000 Hz, 'time,flow', inspiration negative, clock from 3600 s, the first 60 s", 1000, 1, -1,
                                   "time,flow");
        s.time_origin_s = 3600, s.seconds = 60;  // (a shorter take: at 1000 Hz the fit dominates the test's time)
        add(s, "negative");
    }
    {
        ExportSpec s = flow_export("L/min, ';' + decimal comma, no header, 250 Hz, zero drifting -0.5 -> +1.5 L/min", 250, 60, 1, "", ';');
        s.decimal_comma = true, s.offset_l_s = -0.5 / 60, s.offset_end_l_s = 1.5 / 60, s.noise_l_s = 0.01;
        add(s, "positive");
    }
    add(flow_export("mL/s, TAB, 'flow (mL/s) exp+', 500 Hz", 500, 1000, -1, "time_s\tflow (mL/s) exp+", '\t'), "negative");
    {
        ExportSpec s = flow_export("L/s, 125 Hz, no header, time printed to 5 significant digits", 125, 1, -1, "");
        s.time_digits = 5, s.offset_l_s = 0.004;
        add(s, "negative");
    }
    // Gas: ambient devices (room air short by the BTPS factor), a stated factor, a BTPS device.
    {
        ExportSpec s = flow_export("ambient device, room 22 C 50 % (defaults), L/s, 100 Hz", 100, 1, 1, "time,flow (L/s)");
        s.inspired_factor = kRoomAir, s.offset_l_s = 0.01, s.noise_l_s = 0.005;
        add(s, "positive");
    }
    {
        ExportSpec s = flow_export("ambient device, room 30 C 30 % 700 mmHg (stated), L/min, 100 Hz", 100, 60, -1, "time,flow (L/min)");
        s.inspired_factor = pb::btps_factor(30, 700, 0.3);
        pb::ClipImportOptions o;
        o.room_temperature_c = 30, o.room_humidity = 0.3f, o.pressure_mmhg = 700;
        add(s, "negative", o);
    }
    {
        ExportSpec s = flow_export("'# BTPS factor 1.12' in the header, L/s, 100 Hz", 100, 1, 1, "time,flow (L/s)");
        s.preamble = {"# device: pneumotach, inspiratory BTPS factor 1.12"}, s.inspired_factor = 1.12;
        add(s, "positive");
    }
    {
        ExportSpec s = flow_export("'Flow BTPS (L/s) +in', offset -1.2 L/min, 100 Hz", 100, 1, 1, "time,Flow BTPS (L/s) +in");
        s.offset_l_s = -1.2 / 60;
        add(s, "positive");
    }
    // Volume exports: the device integrated what it measured.
    {
        ExportSpec s = flow_export("volume (L), ambient device, 0.5 L/min zero offset, 100 Hz", 100, 1, 1, "time,volume (L)");
        s.kind = ExportSpec::volume, s.inspired_factor = kRoomAir, s.offset_l_s = 0.5 / 60;
        add(s, "positive", {}, "volume");
    }
    {
        ExportSpec s = flow_export("volume mL, no header, ';', 50 Hz", 50, 1000, 1, "", ';');
        s.kind = ExportSpec::volume;
        add(s, "positive", {}, "volume");
    }
    {
        ExportSpec s = flow_export("belt, no header, no time column (--rate 100), inverted", 100, 1, -1, "");
        s.kind = ExportSpec::belt, s.time_column = false;
        pb::ClipImportOptions o;
        o.sample_rate_hz = 100;
        add(s, "negative", o, "belt");
    }
    return c;
}

struct Outcome {
    CaseScore score;
    pb::ImportedRecording rec;
};

bool run_case(const TrueBreathing& truth, const Case& c, Outcome& r) {
    const std::string text = export_text(truth, c.spec);
    const pb::Status s = pb::import_recording(text, "export.csv", c.opt, r.rec);
    if (!s) {
        MESSAGE(c.spec.name << ": " << s.message());
        return false;
    }
    ClipAsset a;
    if (!pb::build_clip(r.rec, "export.csv", pb::ClipFitOptions{}, a.raw) || !load_clip(a)) return false;
    r.score = score_clip(truth, c.spec, a);
    return true;
}

void check_cases(const std::vector<Case>& list) {
    const std::string path = require_shared_data("respiration/bio_eventrelated_100hz.csv");
    if (path.empty()) return;
    TrueBreathing truth;
    REQUIRE(load_true_breathing(path, 0.5, truth));
    for (const Case& c : list) {
        CAPTURE(c.spec.name);
        Outcome r;
        REQUIRE(run_case(truth, c, r));
        const CaseScore& sc = r.score;
        char row[512];
        std::snprintf(row, sizeof(row), "| %s | %.4f | %+.2f %% | %.4f | %.4f | %s %s (%.2f) | %+.4f / %+.4f | %s x%.3f |",
                      c.spec.name.c_str(), sc.correlation, 100 * sc.tidal_error, sc.rms_fast_l, sc.correlation_raw,
                      r.rec.kind.c_str(), r.rec.inspiration.c_str(), r.rec.inspiration_confidence, r.rec.zero_offset,
                      c.spec.offset_l_s, r.rec.gas_mode.c_str(), r.rec.gas_inspired);
        MESSAGE(row);
        const bool ok = sc.correlation >= 0.99 && std::fabs(sc.tidal_error) <= 0.03 && sc.rms_fast_l <= 0.02;
        if (!ok)
            for (const std::string& l : r.rec.report) MESSAGE("  " << l);
        CHECK(r.rec.kind == c.kind);
        if (!c.sign.empty()) CHECK(r.rec.inspiration == c.sign);
        CHECK(sc.correlation >= 0.99);
        CHECK(std::fabs(sc.tidal_error) <= 0.03);
        CHECK(sc.rms_fast_l <= 0.02);
    }
}

}  // namespace

TEST_CASE("clip conventions: every export of the real recording matches the true volume on the source's clock") {
    check_cases(cases());
}
