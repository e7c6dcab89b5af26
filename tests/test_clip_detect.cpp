// The importer's detections one by one, on a synthetic breath (clip_synth.hpp): the inspiration
// sign (header words, physiology, the option), the signal kind (refused, with the measurements,
// only when the evidence is split), the clock a time column quantised by its printing implies
// (gaps, reversals and stalls still refused by line), decimal commas and semicolons, the zero
// offset apart from the gas factor, gas words in the header, and what the clip's metadata keeps.
#include <doctest/doctest.h>

#include <nlohmann/json.hpp>

#include <cstdio>

#include "clip_synth.hpp"

using namespace pneuma_test;

namespace {

// The synthetic breath played backwards in time: long rises, short front-loaded falls, but
// still the pause at the minimum.
std::vector<double> reversed(std::vector<double> v) {
    std::reverse(v.begin(), v.end());
    return v;
}

std::string printed_times(const std::vector<double>& t, const char* format) {
    std::string s;
    char b[48];
    for (double x : t) std::snprintf(b, sizeof(b), format, x), s += b, s += '\n';
    return s;
}

// time,signal text with the times printed by `format` (e.g. "%.5g").
std::string with_times(const std::vector<double>& t, const std::vector<double>& x, const char* format, const std::string& header) {
    std::string s = header.empty() ? "" : header + "\n";
    char b[64];
    for (size_t k = 0; k < t.size(); ++k) {
        std::snprintf(b, sizeof(b), format, t[k]);
        s += b;
        std::snprintf(b, sizeof(b), ",%.6g\n", x[k]);
        s += b;
    }
    return s;
}

}  // namespace

TEST_CASE("sign: the header's words decide, physiology decides without them, --inspiration overrides both") {
    Synth sy;
    const auto v = synth_series(sy), t = times(v.size(), sy.fs);
    const auto forward = flow_of(v, sy.fs), backward = flow_of(reversed(v), sy.fs);
    pb::ImportedRecording rec;
    // Physiology alone: the forward breath with either sign.
    for (int sign : {1, -1}) {
        std::vector<double> q(forward.size());
        for (size_t k = 0; k < q.size(); ++k) q[k] = sign * forward[k];
        REQUIRE(import(csv({t, q}, "time;flow (L/s)", ';'), rec));
        CHECK(rec.inspiration == (sign > 0 ? "positive" : "negative"));
        CHECK(rec.inspiration_decided_by.find("I:E") != std::string::npos);
        CHECK(rec.inspiration_confidence > 0.5);
    }
    // Played backwards the breath still pauses at its minimum, and the pause tips the vote.
    REQUIRE(import(csv({t, backward}, "time;flow (L/s)", ';'), rec));
    CHECK(rec.inspiration == "positive");
    // Header words decide: on a sinusoid, where physiology has nothing to go on, and against
    // the breathing, which then gets a warning in the report.
    std::vector<double> sine(v.size());
    for (size_t k = 0; k < sine.size(); ++k) sine[k] = 0.8 * std::sin(2 * M_PI * t[k] / 4.0);
    struct Words {
        const char* header;
        int sign;
    };
    const Words words[] = {{"flow (L/s) +in", 1},        {"flow in+ (L/s)", 1},          {"flow_insp_positive", 1},
                           {"Flow [L/s] (insp > 0)", 1}, {"Flow [L/s] exp+", -1},        {"flow (inspiration negative)", -1},
                           {"flow (L/s) -in", -1},       {"flow (expiration positive)", -1}};
    for (const Words& w : words) {
        CAPTURE(std::string(w.header));
        REQUIRE(import(csv({t, sine}, std::string("time;") + w.header, ';'), rec));
        CHECK(rec.inspiration == (w.sign > 0 ? "positive" : "negative"));
        CHECK(rec.inspiration_decided_by == "header");
        CHECK(!has_line(rec, "warning: the header says"));
        std::vector<double> q(forward.size());
        for (size_t k = 0; k < q.size(); ++k) q[k] = -w.sign * forward[k];  // the breathing says the opposite
        REQUIRE(import(csv({t, q}, std::string("time;") + w.header, ';'), rec));
        CHECK(rec.inspiration == (w.sign > 0 ? "positive" : "negative"));
        CHECK(rec.inspiration_decided_by == "header");
        CHECK(has_line(rec, "warning: the header says inspiration is"));
    }
    // Words in a comment line count too; a cell without a sign does not ("in" is a preposition).
    REQUIRE(import("# device export; inspiration negative\n" + csv({t, sine}, "time;flow (L/s)", ';'), rec));
    CHECK(rec.inspiration == "negative");
    CHECK(rec.inspiration_decided_by == "header");
    REQUIRE(import(csv({t, forward}, "time;flow in L/s", ';'), rec));
    CHECK(rec.inspiration_decided_by != "header");
    CHECK(rec.inspiration == "positive");
    // The option beats the words and the breathing.
    pb::ClipImportOptions o;
    o.inspiration_sign = 1;
    std::vector<double> inverted(forward.size());
    for (size_t k = 0; k < inverted.size(); ++k) inverted[k] = -forward[k];
    REQUIRE(import(csv({t, inverted}, "time;flow (L/s) exp+", ';'), rec, o));
    CHECK(rec.inspiration == "positive");
    CHECK(rec.inspiration_decided_by == "option");
    // A sinusoid gives physiology nothing: assumed positive, said so.
    REQUIRE(import(csv({t, sine}, "time;flow (L/s)", ';'), rec));
    CHECK(rec.inspiration == "positive");
    CHECK(rec.inspiration_decided_by == "none");
    CHECK(has_line(rec, "pass --inspiration negative if wrong"));
}

TEST_CASE("kind: from the signal without a header, refused, with what was measured, only when the evidence is split") {
    Synth sy;
    const auto v = synth_series(sy), t = times(v.size(), sy.fs), q = flow_of(v, sy.fs);
    pb::ImportedRecording rec;
    REQUIRE(import(csv({t, q}, ""), rec));
    CHECK(rec.kind == "flow");
    CHECK(rec.kind_how == "detected from the signal");
    CHECK(rec.kind_evidence[0] > 0.9);  // changes sign in (nearly) every breath
    CHECK(has_line(rec, "changes sign in"));
    std::vector<double> litres(v.size()), ml(v.size()), belt(v.size()), zero_mean(v.size());
    double mean = 0;
    for (double x : v) mean += x / (double)v.size();
    for (size_t k = 0; k < v.size(); ++k) {
        litres[k] = 2.3 + v[k];
        ml[k] = 1000 * litres[k];
        belt[k] = v[k] / 0.5;  // normalised 0..1
        zero_mean[k] = v[k] - mean;
    }
    REQUIRE(import(csv({t, litres}, ""), rec));
    CHECK(rec.kind == "volume");
    CHECK(rec.unit == "L");
    CHECK(rec.tidal_volume_l == doctest::Approx(0.5).epsilon(0.02));
    REQUIRE(import(csv({t, ml}, ""), rec));
    CHECK(rec.kind == "volume");
    CHECK(rec.unit == "mL");
    REQUIRE(import(csv({t, belt}, ""), rec));
    CHECK(rec.kind == "belt");
    // A volume with its mean taken out swings through zero like a flow, but pauses at its
    // minimum like a volume: split. The message says what was measured and how to decide.
    const pb::Status s = import(csv({t, zero_mean}, ""), rec);
    CHECK(!s);
    CHECK(s.message().find("rec.csv: cannot tell whether column 2 is a flow, a volume or a belt") != std::string::npos);
    CHECK(s.message().find("changes sign in 100 % of breath-long windows") != std::string::npos);
    CHECK(s.message().find("the evidence is split: pass --signal flow|volume|belt") != std::string::npos);
    pb::ClipImportOptions o;
    o.kind = pb::SignalKind::volume;
    REQUIRE(import(csv({t, zero_mean}, ""), rec, o));
    CHECK(rec.kind_how == "given");
}

TEST_CASE("clock: a time column quantised by its printing becomes the uniform clock it implies, gaps, reversals and stalls are refused by line") {
    Synth sy;
    sy.fs = 125;
    const auto v = synth_series(sy), q = flow_of(v, sy.fs);
    auto t = times(v.size(), sy.fs);
    pb::ImportedRecording rec;
    // 5 significant digits: 0.008 s steps, then 0.01 s past 100 s, where times repeat.
    const std::string text = with_times(t, q, "%.5g", "time,flow (L/s)");
    CHECK(text.find("\n100.02,") != text.find("\n100.02,", text.find("\n100.02,") + 1));  // a repeat is there
    REQUIRE(import(text, rec));
    CHECK(rec.rate_hz == doctest::Approx(125.0).epsilon(1e-6));
    CHECK(rec.clock == "time column quantised by its printing: the uniform clock it implies");
    CHECK(has_line(rec, "quantised by its printing (steps of 0.01 s from line 12503"));
    CHECK(std::fabs(rec.source_start_s - rec.trim_start_s) < 1e-6);
    // A session clock past 1000 s printed so: steps of 0.1 s, each time printed ~12 times.
    std::vector<double> t1000(t.size());
    for (size_t k = 0; k < t.size(); ++k) t1000[k] = 1000.0 + t[k];
    REQUIRE(import(with_times(t1000, q, "%.5g", "time,flow (L/s)"), rec));
    CHECK(rec.rate_hz == doctest::Approx(125.0).epsilon(1e-5));
    CHECK(std::fabs(rec.source_start_s - (1000.0 + rec.trim_start_s)) < 2e-3);  // the clock from 0.1 s steps
    // Fixed two decimals at 125 Hz: every step is 0.01 or 0.00 from the start.
    REQUIRE(import(with_times(t, q, "%.2f", "time,flow (L/s)"), rec));
    CHECK(rec.rate_hz == doctest::Approx(125.0).epsilon(1e-6));
    CHECK(has_line(rec, "quantised by its printing (steps of 0.01 s from line 3"));
    // A real gap (300 rows lost) in that printing: refused at the line after it.
    std::vector<double> tg, qg;
    for (size_t k = 0; k < t.size(); ++k)
        if (k < 6000 || k >= 6300) tg.push_back(t[k]), qg.push_back(q[k]);
    pb::Status s = import(with_times(tg, qg, "%.5g", "time,flow (L/s)"), rec);
    CHECK(!s);
    CHECK(s.message().find("rec.csv:6002: gap of 2.408 s in the time column") != std::string::npos);
    // A reversal larger than the printing's step.
    std::vector<double> tr = t;
    tr[9000] -= 0.5;
    s = import(with_times(tr, q, "%.5g", "time,flow (L/s)"), rec);
    CHECK(!s);
    CHECK(s.message().find("rec.csv:9002: time goes backwards (71.5 after 71.992)") != std::string::npos);
    // A stall where the printing is fine enough to show the clock.
    std::vector<double> ts = t;
    ts[5000] = ts[4999];
    s = import(with_times(ts, q, "%.10g", "time,flow (L/s)"), rec);
    CHECK(!s);
    CHECK(s.message().find("rec.csv:5002: time does not advance (39.992 repeated)") != std::string::npos);
}

TEST_CASE("decimal commas and semicolons are read, a mixed cell is refused by line") {
    pb::Table t;
    REQUIRE(pb::parse_table("Zeit (s);Fluss (l/s)\n0,00;0,125\n0,02;-0,5\n", "de.csv", t));
    CHECK(t.delimiter == ';');
    CHECK(t.decimal == ',');
    REQUIRE(t.names.size() == 2);
    CHECK(t.columns[1][0] == 0.125);
    CHECK(t.columns[1][1] == -0.5);
    REQUIRE(pb::parse_table("0,00\t0,125\n0,02\t-0,5\n", "tab.txt", t));  // TAB, no header
    CHECK(t.delimiter == '\t');
    CHECK(t.decimal == ',');
    CHECK(t.names.empty());
    CHECK(t.columns[0][1] == 0.02);
    REQUIRE(pb::parse_table("0,00 0,125\n0,02 -0,5\n", "blank.txt", t));  // blanks
    CHECK(t.delimiter == ' ');
    CHECK(t.columns[1][1] == -0.5);
    REQUIRE(pb::parse_table("time,flow\n0.00,0.125\n0.02,-0.5\n", "en.csv", t));  // commas between cells
    CHECK(t.delimiter == ',');
    CHECK(t.decimal == '.');
    REQUIRE(pb::parse_table("# sign: exp+\ntime;flow\n0,0;1\n", "c.csv", t));
    REQUIRE(t.comments.size() == 1);
    CHECK(t.comments[0] == " sign: exp+");
    const pb::Status s = pb::parse_table("Zeit;Fluss\n0,00;0,125\n0,02;1.234,5\n", "de.csv", t);
    CHECK(!s);
    CHECK(s.message() == "de.csv:3: column 2 ('Fluss'): '1.234,5' is not a number");
}

TEST_CASE("zero offset apart from the gas factor: a drifting zero and expired gas 8 % larger") {
    Synth sy;
    sy.seconds = 150;
    const auto v = synth_series(sy), t = times(v.size(), sy.fs), q = flow_of(v, sy.fs);
    // The export: +0.9 L/min, expired gas 8 % larger, mL/s, TAB, no header.
    std::vector<double> m(q.size());
    for (size_t k = 0; k < q.size(); ++k) m[k] = 1000 * ((q[k] < 0 ? 1.08 * q[k] : q[k]) + 0.9 / 60);
    pb::ImportedRecording rec;
    REQUIRE(import(csv({t, m}, "", '\t'), rec));
    CHECK(rec.kind == "flow");
    CHECK(rec.unit == "mL/s");
    CHECK(rec.zero_offset == doctest::Approx(0.015).epsilon(0.05));
    CHECK(rec.zero_offset_end == rec.zero_offset);
    CHECK(rec.offset_source == "end-expiratory pauses");
    CHECK(rec.gas_balance == doctest::Approx(1.08).epsilon(0.01));
    CHECK(rec.gas_mode == "ambient");
    CHECK(rec.gas_source == "balance");
    CHECK(rec.gas_inspired == doctest::Approx(pb::btps_factor(22, 760, 0.5)).epsilon(1e-9));
    CHECK(rec.gas_expired == doctest::Approx(1.0).epsilon(1e-12));  // expired gas at body conditions
    CHECK(rec.tidal_volume_l == doctest::Approx(0.5 * 1.08).epsilon(0.03));  // expired gas is BTPS
    CHECK(has_line(rec, "zero offset: +0.01"));
    CHECK(has_line(rec, "gas: inspired x 1.1056, expired x 1.0000 (ambient"));
    // A zero that drifts from -0.5 to +1.5 L/min, BTPS device: both ends read from the pauses.
    for (size_t k = 0; k < q.size(); ++k) m[k] = q[k] + (-0.5 + 2.0 * t[k] / t.back()) / 60;
    REQUIRE(import(csv({t, m}, "time,flow (L/s)"), rec));
    const double at_start = (-0.5 + 2.0 * rec.source_start_s / t.back()) / 60;
    CHECK(rec.zero_offset == doctest::Approx((-0.5) / 60).epsilon(0.1));
    CHECK(rec.zero_offset_end == doctest::Approx(1.5 / 60).epsilon(0.1));
    CHECK(rec.gas_mode == "btps");
    CHECK(rec.tidal_volume_l == doctest::Approx(0.5).epsilon(0.03));
    (void)at_start;
}

TEST_CASE("gas: the header's word, the options, and physics with the room conditions") {
    Synth sy;
    const auto v = synth_series(sy), t = times(v.size(), sy.fs), q = flow_of(v, sy.fs);
    const double room = pb::btps_factor(30, 740, 0.3);
    std::vector<double> ambient(q.size());
    for (size_t k = 0; k < q.size(); ++k) ambient[k] = q[k] > 0 ? q[k] / room : q[k];
    const std::string data = csv({t, ambient}, "time,flow (L/s)");
    pb::ImportedRecording rec;
    pb::ClipImportOptions o;
    o.room_temperature_c = 30, o.room_humidity = 0.3f, o.pressure_mmhg = 740;
    REQUIRE(import(data, rec, o));
    CHECK(rec.gas_mode == "ambient");
    CHECK(rec.gas_inspired == doctest::Approx(room).epsilon(1e-6));
    CHECK(rec.tidal_volume_l == doctest::Approx(0.5).epsilon(0.01));
    struct Said {
        const char* comment;
        const char* mode;
        double inspired;
    };
    const Said said[] = {{"# volumes and flows at BTPS", "btps", 1.0},
                         {"# ATPS", "ambient", room},
                         {"# inspiratory BTPS factor: 1,10", "factor", 1.10},
                         {"# not BTPS corrected", "ambient", room}};
    for (const Said& w : said) {
        CAPTURE(w.comment);
        REQUIRE(import(std::string(w.comment) + "\n" + data, rec, o));
        CHECK(rec.gas_mode == w.mode);
        CHECK(rec.gas_source == "header");
        CHECK(rec.gas_inspired == doctest::Approx(w.inspired).epsilon(1e-6));
    }
    o.gas = pb::ClipImportOptions::Gas::btps;
    REQUIRE(import("# ATPS\n" + data, rec, o));
    CHECK(rec.gas_mode == "btps");
    CHECK(rec.gas_source == "given");
    o.gas = pb::ClipImportOptions::Gas::automatic;
    o.room_humidity = 1.5f;
    const pb::Status s = import(data, rec, o);
    CHECK(!s);
    CHECK(s.message().find("room conditions out of range") != std::string::npos);
}

TEST_CASE("metadata: the source clock and every estimate are stored, clip_to_csv --source-time, info shows the offset") {
    Synth sy;
    const auto v = synth_series(sy), q = flow_of(v, sy.fs);
    std::vector<double> t = times(v.size(), sy.fs);
    for (double& x : t) x += 512.25;  // a session clock
    pb::ImportedRecording rec;
    REQUIRE(import(csv({t, q}, "time,flow (L/s)"), rec));
    CHECK(rec.source_start_s == doctest::Approx(512.25 + rec.trim_start_s).epsilon(1e-12));
    ClipAsset a;
    REQUIRE(pb::build_clip(rec, "rec.csv", pb::ClipFitOptions{}, a.raw));
    REQUIRE(load_clip(a));
    const nlohmann::json m = nlohmann::json::parse(a.raw.metadata_json);
    CHECK(m["source_start_s"].get<double>() == doctest::Approx(rec.source_start_s).epsilon(1e-12));
    CHECK(m["clock"] == "time column");
    CHECK(m["signal_how"] == "from the header");
    CHECK(m["inspiration"]["sign"] == "positive");
    CHECK(m["inspiration"]["confidence"].get<double>() > 0.5);
    CHECK(m["zero_offset"]["source"] == "end-expiratory pauses");
    CHECK(m["gas"]["mode"] == "btps");
    CHECK(m["gas"]["source"] == "balance");
    CHECK(m["gas"].contains("balance_expired_per_inspired"));
    CHECK(m["drift"]["method"] == "line");
    double start = 0;
    REQUIRE(pb::clip_source_start(a.clip, start));
    CHECK(start == doctest::Approx(rec.source_start_s).epsilon(1e-12));
    CHECK(nlohmann::json::parse(pb::describe_clip_json(a.clip))["source_start_s"].get<double>() == doctest::Approx(start));
    std::string text;
    REQUIRE(pb::clip_to_csv(a.file, "rec.pnc", 10, text, true));
    CHECK(text.rfind("source_time_s,volume_l,chest_share\n", 0) == 0);
    double t0 = 0, v0 = 0, s0 = 0;
    REQUIRE(std::sscanf(text.c_str() + text.find('\n') + 1, "%lf,%lf,%lf", &t0, &v0, &s0) == 3);
    CHECK(t0 == doctest::Approx(start).epsilon(1e-7));
    // A procedural clip has no source clock: --source-time says so.
    ClipAsset p;
    REQUIRE(procedural_clip(p, PN_BREATH_REST, 20));
    CHECK(!pb::clip_source_start(p.clip, start));
    const pb::Status s = pb::clip_to_csv(p.file, "rest.pnc", 10, text, true);
    CHECK(!s);
    CHECK(s.message().find("rest.pnc: the clip stores no source clock") != std::string::npos);
}
