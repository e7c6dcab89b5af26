// Spirometer and belt import: bad input named by line, units and inspiration sign detected,
// drift corrections, breath detection against independent counts, fit within tolerance at
// every sample, and compression on the real recording (skipped when the data is absent).
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <sstream>

#include "ci.hpp"
#include "clip_synth.hpp"

using namespace pneuma_test;
namespace pb = pneuma::baker;

namespace {

// Fitted clip sampled by the runtime at every processed sample: the largest error.
double runtime_fit_error(const pb::ImportedRecording& rec, double tol, ClipAsset& a) {
    pb::ClipFitOptions fo;
    fo.tolerance_l = tol;
    REQUIRE(pb::build_clip(rec, "rec.csv", fo, a.raw));
    REQUIRE(load_clip(a));
    double worst = 0;
    pn_clip_cursor cur;
    pn_clip_cursor_reset(&cur);
    for (size_t k = 0; k < rec.volume_l.size(); ++k) {
        float v;
        pn_clip_sample(&a.clip, (float)(k / rec.rate_hz), 0, &cur, &v, nullptr);
        worst = std::max(worst, std::fabs(v - rec.volume_l[k]));
    }
    return worst;
}

}  // namespace

TEST_CASE("bad input fails with a message naming the line") {
    pb::ImportedRecording rec;
    struct Case {
        std::string text;
        std::string needle;
    };
    const Case cases[] = {
        {"", "empty"},
        {"# only a comment\n\n", "empty"},
        {"time,flow\n", "no data rows"},
        {"time,flow\n0,0.1\n0.01,abc\n", "rec.csv:3: column 2 ('flow'): 'abc' is not a number"},
        {"time,flow\n0,0.1\n0.01,nan\n", "rec.csv:3: column 2 ('flow'): 'nan' is not a finite number"},
        {"time,flow\n0,0.1\n0.01,\n", "rec.csv:3: column 2 ('flow') is empty"},
        {"time,flow\n0,0.1\n0.01,0.2,7\n", "rec.csv:3: expected 2 cells, found 3"},
        {"time,flow\n0,0.1\n0.01,0.2\n0.005,0.1\n", "rec.csv:4: time goes backwards (0.005 after 0.01)"},
        {"time,flow\n0,0.1\n0.01,0.2\n0.01,0.1\n", "rec.csv:4: time does not advance"},
        {"time,flow\n0,0.1\n1,0.2\n2,0.1\n", "absurd sample rate 1 Hz"},
        {"time,flow\n0,0.1\n0.00001,0.2\n0.00002,0.1\n", "absurd sample rate 100000 Hz"},
        {"time,flow\n0,0.1\n0.01,0.2\n0.02,0.1\n", "too short"},
        {"1.0\n2.0\n3.0\n", "no time column: give the sample rate with --rate HZ"},
        {"flow\n1.0\n2.0\n3.0\n", "no time column: give the sample rate with --rate HZ"},
        {"a,b,c\n1,2,3\n4,5,6\n", "cannot tell which column"},
    };
    for (const Case& c : cases) {
        CAPTURE(c.text);
        const pb::Status s = import(c.text, rec);
        CHECK(!s);
        CHECK(s.message().find(c.needle) != std::string::npos);
        if (s.message().find(c.needle) == std::string::npos) MESSAGE(s.message());
    }
    // a gap in the time column
    Synth sy;
    auto v = synth_series(sy);
    auto t = times(v.size(), sy.fs);
    for (size_t k = 500; k < t.size(); ++k) t[k] += 3.0;
    pb::Status s = import(csv({t, flow_of(v, sy.fs)}, "time,flow (L/s)"), rec);
    CHECK(!s);
    CHECK(s.message().find("rec.csv:502: gap of 3.01 s") != std::string::npos);
    // a signal with no breaths at all
    std::vector<double> flat(3000, 0.25);
    s = import(csv({times(3000, 100), flat}, "time,volume (L)"), rec);
    CHECK(!s);
    CHECK(s.message().find("complete breaths") != std::string::npos);
    // a column that does not exist
    pb::ClipImportOptions o;
    o.signal_column = "pressure";
    s = import(csv({t, v}, "time,flow"), rec, o);
    CHECK(s.message().find("no signal column named 'pressure' (columns: time, flow)") != std::string::npos);
}

TEST_CASE("flow units are detected from the tidal volume and printed, sign is detected") {
    Synth sy;
    const auto v = synth_series(sy);
    const auto q = flow_of(v, sy.fs);
    const auto t = times(v.size(), sy.fs);
    struct U {
        const char* name;
        double k;
    };
    for (U u : {U{"L/s", 1.0}, U{"L/min", 60.0}, U{"mL/s", 1000.0}}) {
        for (int sign : {1, -1}) {
            CAPTURE(u.name);
            CAPTURE(sign);
            std::vector<double> x(q.size());
            for (size_t k = 0; k < q.size(); ++k) x[k] = sign * q[k] * u.k;
            pb::ImportedRecording rec;
            pb::ClipImportOptions o;
            o.kind = pb::SignalKind::flow;  // header without units: kind given, units detected
            REQUIRE(import(csv({t, x}, "time,signal"), rec, o));
            CHECK(rec.unit == u.name);
            CHECK(rec.unit_how.find("detected") != std::string::npos);
            CHECK(has_line(rec, std::string("units: ") + u.name));
            CHECK(rec.inspiration == (sign > 0 ? "positive" : "negative"));
            CHECK(has_line(rec, std::string("inspiration: ") + (sign > 0 ? "positive" : "negative")));
            CHECK(rec.tidal_volume_l == doctest::Approx(0.5).epsilon(0.02));
            CHECK(rec.breath_rate_bpm == doctest::Approx(15.0).epsilon(0.01));
        }
    }
    // Volume in mL from the header, TSV, time in ms.
    std::vector<double> ml(v.size());
    for (size_t k = 0; k < v.size(); ++k) ml[k] = 1000 * v[k] + 800;
    pb::ImportedRecording rec;
    REQUIRE(import(csv({times(v.size(), sy.fs, 1000.0), ml}, "time_ms\tvolume (mL)", '\t'), rec));
    CHECK(rec.unit == "mL");
    CHECK(rec.unit_how == "from the header");
    CHECK(rec.rate_hz == doctest::Approx(100.0));
    CHECK(rec.tidal_volume_l == doctest::Approx(0.5).epsilon(0.02));
    // No header at all: the rate is stated and the kind given.
    pb::ClipImportOptions o;
    o.sample_rate_hz = 100.f;
    o.kind = pb::SignalKind::volume;
    REQUIRE(import(csv({v}, ""), rec, o));
    CHECK(rec.unit == "L");
    CHECK(rec.breath_rate_bpm == doctest::Approx(15.0).epsilon(0.01));
}

TEST_CASE("drift of 1 L/min is corrected to under 0.02 L over 2 minutes, by both methods") {
    Synth sy;  // 2 minutes at 15 /min, VT 0.5 L
    const auto v = synth_series(sy);
    const auto t = times(v.size(), sy.fs);
    auto residual = [&](const pb::ImportedRecording& rec) {
        // The import trims to whole breaths; compare with the truth over the same span.
        const size_t a = (size_t)std::lround(rec.trim_start_s * sy.fs);
        double worst = 0;
        for (size_t k = 0; k < rec.volume_l.size(); ++k) worst = std::max(worst, std::fabs(rec.volume_l[k] - v[a + k]));
        return worst;
    };
    // Method 1: a volume recording drifting by 1 L/min, end-expiratory baseline.
    std::vector<double> drifting(v.size());
    for (size_t k = 0; k < v.size(); ++k) drifting[k] = v[k] + t[k] / 60.0;
    pb::ImportedRecording rec;
    pb::ClipImportOptions o;
    o.drift = pb::DriftMethod::baseline;
    REQUIRE(import(csv({t, drifting}, "time,volume (L)"), rec, o));
    double before = 0;
    for (size_t k = 0; k < v.size(); ++k) before = std::max(before, std::fabs(drifting[k] - v[k]));
    const double r1 = residual(rec);
    // Method 2: a flow recording whose expired gas reads 10% large (warm, humid) plus a zero
    // offset: together 1 L/min of drift; corrected by the gas factor and a weak high-pass.
    const auto q = flow_of(v, sy.fs);
    std::vector<double> meas(q.size());
    const double offset = 0.25 / 60.0;  // 0.25 L/min
    for (size_t k = 0; k < q.size(); ++k) meas[k] = (q[k] < 0 ? 1.1 * q[k] : q[k]) - offset;
    double drift_l = 0;
    for (size_t k = 1; k < meas.size(); ++k) drift_l += 0.5 * (meas[k] + meas[k - 1]) / sy.fs;
    pb::ImportedRecording rec2;
    o.drift = pb::DriftMethod::gas_factor;
    REQUIRE(import(csv({t, meas}, "time,flow (L/s)"), rec2, o));
    const double r2 = residual(rec2);
    MESSAGE("drift: baseline method " << before << " L -> " << r1 << " L; gas factor " << drift_l / 2.0
                                      << " L/min -> " << r2 << " L (factor " << rec2.gas_expired / rec2.gas_inspired << ", offset "
                                      << rec2.zero_offset << " L/s)");
    CHECK(before > 1.9);
    CHECK(std::fabs(drift_l / 2.0 + 1.0) < 0.05);  // ~-1 L/min before correction
    CHECK(r1 < 0.02);
    CHECK(r2 < 0.02);
    CHECK(rec2.gas_expired / rec2.gas_inspired == doctest::Approx(1 / 1.1).epsilon(0.01));
    CHECK(std::fabs(rec2.residual_drift_l_per_min) < 0.01);
    CHECK(has_line(rec2, "fitted to the end-expiratory levels"));
}

TEST_CASE("breaths, rate and sighs on a synthetic recording, fit within tolerance everywhere") {
    Synth sy;
    sy.rate_bpm = 17;
    sy.seconds = 150;
    sy.deep = {10, 25};
    const auto v = synth_series(sy);
    pb::ImportedRecording rec;
    REQUIRE(import(csv({times(v.size(), sy.fs), v}, "t,volume_l"), rec));
    CHECK(rec.breath_rate_bpm == doctest::Approx(17.0).epsilon(0.005));
    size_t sighs = 0;
    for (const auto& b : rec.breaths) sighs += b.sigh;
    CHECK(sighs == 2);
    size_t inh = 0, sigh_ev = 0;
    for (const auto& e : rec.events) inh += e.kind == PN_EVENT_INHALE, sigh_ev += e.kind == PN_EVENT_SIGH;
    CHECK(inh == rec.breaths.size());
    CHECK(sigh_ev == 2);
    // Trimmed to whole breaths, so the clip loops.
    CHECK(rec.trimmed);
    CHECK(std::fabs(rec.volume_l.front() - rec.volume_l.back()) < 1e-9);
    for (double tol : {0.02, 0.01, 0.002}) {
        ClipAsset a;
        const double err = runtime_fit_error(rec, tol, a);
        CAPTURE(tol);
        CHECK(err <= tol);
        CHECK(a.clip.info->max_error_l <= tol);
        CHECK((a.clip.info->flags & PN_CLIP_FLAG_LOOPABLE) != 0);
    }
}

TEST_CASE("BTPS factor: the published table, humidity, and a stated factor applied to inspired flow only") {
    // ATPS -> BTPS at 760 mmHg (saturated), as tabulated for spirometry (e.g. ATS/ERS 2005,
    // Miller et al., Eur Respir J 26:319, table of BTPS correction factors).
    const double table[][2] = {{20, 1.102}, {22, 1.091}, {24, 1.080}, {26, 1.068}, {28, 1.057}, {30, 1.045}, {37, 1.000}};
    for (const auto& row : table) {
        CAPTURE(row[0]);
        CHECK(pb::btps_factor(row[0], 760.0) == doctest::Approx(row[1]).epsilon(0.002));
    }
    // Dry and half-saturated room air at 22 C: the ideal-gas ratio by hand, PH2O(22 C) = 19.8 mmHg.
    CHECK(pb::btps_factor(22.0, 760.0, 0.0) == doctest::Approx(310.15 / 295.15 * 760.0 / 713.0).epsilon(1e-4));
    CHECK(pb::btps_factor(22.0, 760.0, 0.5) == doctest::Approx(310.15 / 295.15 * (760.0 - 9.9) / 713.0).epsilon(1e-3));
    // A flow whose inspired gas reads 1.09 short (room air, not yet warmed and humidified):
    // --btps 1.09 restores the inspired volume; expired flow is taken as measured.
    Synth sy;
    const auto v = synth_series(sy);
    auto q = flow_of(v, sy.fs);
    for (double& x : q) x = x > 0 ? x / 1.09 : x;
    pb::ImportedRecording rec;
    pb::ClipImportOptions o;
    o.gas = pb::ClipImportOptions::Gas::factor;
    o.inspired_gas_factor = 1.09f;
    REQUIRE(import(csv({times(v.size(), sy.fs), q}, "time,flow (L/s)"), rec, o));
    CHECK(rec.gas_inspired == doctest::Approx(1.09));
    CHECK(rec.gas_expired == 1.0);
    CHECK(rec.tidal_volume_l == doctest::Approx(0.5).epsilon(0.01));
    CHECK(has_line(rec, "gas: inspired x 1.0900, expired x 1.0000 (factor: given"));
}

TEST_CASE("one belt is scaled to a tidal volume, two belts also give the chest share") {
    Synth sy;
    sy.seconds = 120;
    const auto w = synth_series(sy);
    const auto t = times(w.size(), sy.fs);
    // The true share drifts from 0.5 to 0.83 (median 2/3, the 2:1 fallback's centre).
    std::vector<double> rc(w.size()), ab(w.size()), share(w.size()), single(w.size());
    for (size_t k = 0; k < w.size(); ++k) {
        share[k] = 0.5 + (0.8333 - 0.5) * t[k] / sy.seconds;
        rc[k] = 3.1 + 0.9 * share[k] * w[k];          // volts, arbitrary gain and offset
        ab[k] = -1.0 - 0.4 * (1 - share[k]) * w[k];    // inverted belt
        single[k] = 2.0 + 0.7 * w[k] + 0.05 * t[k] / 60;  // slow baseline wander
    }
    pb::ImportedRecording rec;
    pb::ClipImportOptions o;
    o.belt_tidal_volume_l = 0.6f;
    REQUIRE(import(csv({t, single}, "time,RSP"), rec, o));
    CHECK(rec.kind == "belt");
    CHECK(rec.tidal_volume_l == doctest::Approx(0.6).epsilon(1e-6));
    CHECK(rec.share.empty());
    CHECK(has_line(rec, "belt scaled to a median tidal volume of 0.6 L"));

    pb::ImportedRecording two;
    REQUIRE(import(csv({t, rc, ab}, "time,ribcage (V),abdomen (V)"), two, o));
    CHECK(two.kind == "two belts");
    CHECK(has_line(two, "abdomen belt inspiration: negative"));
    REQUIRE(two.share.size() == two.volume_l.size());
    double worst = 0;
    for (const auto& b : two.breaths) {
        const double mid = 0.5 * (b.inhale_s + b.end_s);
        const size_t k = (size_t)std::lround(mid * sy.fs);
        const double truth = 0.5 + (0.8333 - 0.5) * (mid + two.trim_start_s) / sy.seconds;
        worst = std::max(worst, std::fabs(two.share[k] - truth));
    }
    MESSAGE("two belts: worst chest-share error at breath midpoints " << worst);
    CHECK(worst < 0.03);
    ClipAsset a;
    CHECK(runtime_fit_error(two, 0.01, a) <= 0.01);
    CHECK(a.clip.share != nullptr);
    double share_err = 0;
    for (size_t k = 0; k < two.share.size(); ++k) {
        float s;
        pn_clip_sample(&a.clip, (float)(k / two.rate_hz), 0, nullptr, nullptr, &s);
        share_err = std::max(share_err, std::fabs(s - two.share[k]));
    }
    CHECK(share_err <= 0.01);
    // A gas-factor drift correction makes no sense for belts.
    o.drift = pb::DriftMethod::gas_factor;
    CHECK(!import(csv({t, single}, "time,RSP"), rec, o));
}

namespace {

// One real belt recording (NeuroKit2, 100 Hz, an RSP column): rate within 0.5 /min of an
// independent count, the fit within 0.01 L at every sample, >= 20x compression.
void check_real_recording(const std::string& path) {
    CAPTURE(path);
    pb::AlignedBytes text;
    REQUIRE(pb::read_file(path, text));
    const std::string_view sv((const char*)text.data(), text.size());
    pb::ImportedRecording rec;
    pb::ClipImportOptions o;
    o.sample_rate_hz = 100.f;
    REQUIRE(pb::import_recording(sv, path, o, rec));
    for (const auto& l : rec.report) MESSAGE(l);

    // Independent count: RSP column, 1 s moving average, crossings of a 10 s running mean
    // with a dead band of a quarter of the signal's standard deviation.
    pb::Table t;
    REQUIRE(pb::parse_table(sv, path, t));
    size_t rsp = t.names.size();
    for (size_t c = 0; c < t.names.size(); ++c)
        if (t.names[c] == "RSP") rsp = c;
    REQUIRE(rsp < t.names.size());
    const std::vector<double>& x = t.columns[rsp];
    const size_t n = x.size();
    std::vector<double> sm(n), base(n);
    auto moving = [&](const std::vector<double>& in, size_t half, std::vector<double>& out) {
        for (size_t i = 0; i < n; ++i) {
            const size_t a = i > half ? i - half : 0, b = std::min(n - 1, i + half);
            out[i] = std::accumulate(in.begin() + a, in.begin() + b + 1, 0.0) / (double)(b - a + 1);
        }
    };
    moving(x, 50, sm);
    moving(sm, 500, base);
    double var = 0;
    for (size_t i = 0; i < n; ++i) var += (sm[i] - base[i]) * (sm[i] - base[i]);
    const double band = 0.25 * std::sqrt(var / n);
    std::vector<double> ups;
    int state = 0;
    for (size_t i = 0; i < n; ++i) {
        const double d = sm[i] - base[i];
        if (d > band && state <= 0) {
            if (state < 0) ups.push_back(i / 100.0);
            state = 1;
        } else if (d < -band) {
            state = -1;
        }
    }
    REQUIRE(ups.size() > 10);
    const double independent = 60.0 * (ups.size() - 1) / (ups.back() - ups.front());
    MESSAGE("breathing rate: importer " << rec.breath_rate_bpm << " /min, independent count " << independent << " /min ("
                                        << ups.size() << " crossings)");
    CHECK(std::fabs(rec.breath_rate_bpm - independent) <= 0.5);

    ClipAsset a;
    const double err = runtime_fit_error(rec, 0.01, a);
    const double raw = (std::floor(a.clip.info->duration_s * 100.0) + 1) * 4.0;
    const double curve = sizeof(pn_curve_header) + 2.0 * a.clip.volume->control_count;
    MESSAGE("real recording at 0.01 L: max error " << err << " L, volume curve " << curve << " bytes vs " << raw
                                                 << " raw float bytes at 100 Hz = " << raw / curve << "x; whole file "
                                                 << a.file.size() << " bytes = " << raw / a.file.size() << "x");
    CHECK(err <= 0.01);
    CHECK(raw / curve >= 20.0);
    CHECK(raw / (double)a.file.size() >= 20.0);
}

}  // namespace

TEST_CASE("real belt recordings: rate against an independent count, fit and compression") {
    // The recording in ../shared/data (required under CI=true), and the 5-minute resting one of
    // NeuroKit2 where someone has added it.
    const std::string path = require_shared_data("respiration/bio_eventrelated_100hz.csv");
    if (!path.empty()) check_real_recording(path);
    const std::string resting = shared_data("respiration/bio_resting_5min_100hz.csv");
    if (!resting.empty()) check_real_recording(resting);
}
