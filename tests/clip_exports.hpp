// Spirometer and belt exports made from a real breathing recording whose true volume curve is
// known, in the conventions devices use (units, sign, header or none, delimiters, decimal
// commas, zero offsets, inspired/expired gas factors, a drifting zero, a clock quantised by its
// printing), and the measures that judge a clip against the truth on the source's own clock.
//
// The truth: the RSP belt column of the NeuroKit2 recording (100 Hz, 150 s), scaled so that its
// median tidal volume is a known value, interpolated (Catmull-Rom) between its samples; its flow
// is the interpolant's derivative. Everything here is computed independently of the importer:
// its own breath picking, its own high-pass, the clip sampled through the runtime (pn_clip_sample)
// at times taken from the .pnc's metadata (source_start_s).
#pragma once

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "clip_support.hpp"

namespace pneuma_test {

struct TrueBreathing {
    double rate = 100;      // samples per second of v
    std::vector<double> v;  // litres (BTPS), t = k / rate on the source's clock
    double duration() const { return (double)(v.size() - 1) / rate; }
    // Catmull-Rom between samples: value and derivative.
    double eval(double t, bool derivative) const {
        const double u = std::clamp(t * rate, 0.0, (double)(v.size() - 1));
        const size_t i = std::min((size_t)u, v.size() - 2);
        const double f = u - (double)i;
        auto at = [&](ptrdiff_t k) { return v[(size_t)std::clamp<ptrdiff_t>(k, 0, (ptrdiff_t)v.size() - 1)]; };
        const double p0 = at((ptrdiff_t)i - 1), p1 = at((ptrdiff_t)i), p2 = at((ptrdiff_t)i + 1), p3 = at((ptrdiff_t)i + 2);
        const double a = -0.5 * p0 + 1.5 * p1 - 1.5 * p2 + 0.5 * p3, b = p0 - 2.5 * p1 + 2 * p2 - 0.5 * p3,
                     c = -0.5 * p0 + 0.5 * p2, d = p1;
        if (derivative) return (3 * a * f * f + 2 * b * f + c) * rate;
        return ((a * f + b) * f + c) * f + d;
    }
    double volume(double t) const { return eval(t, false); }
    double flow(double t) const { return eval(t, true); }
};

std::vector<double> remove_slower_than(const std::vector<double>& x, double rate, double period_s);

// Median tidal volume of a breathing curve sampled at `rate`, by the test's own picking:
// alternating extrema with a hysteresis of a quarter of the 5-95 percentile range of the curve
// without what is slower than 30 s; tidal volume = peak minus the trough before it.
inline double picked_tidal_volume(const std::vector<double>& x, double rate) {
    const size_t n = x.size();
    std::vector<double> sorted = remove_slower_than(x, rate, 30);
    std::sort(sorted.begin(), sorted.end());
    const double band = 0.25 * (sorted[n * 95 / 100] - sorted[n * 5 / 100]);
    std::vector<double> tidal;
    double lo = x[0], hi = x[0], trough = NAN;
    int dir = 0;  // +1 rising (looking for a peak), -1 falling (looking for a trough)
    for (size_t i = 1; i < n; ++i) {
        lo = std::min(lo, x[i]);
        hi = std::max(hi, x[i]);
        if (dir >= 0 && x[i] < hi - band) {  // a peak at hi
            if (dir > 0 && std::isfinite(trough)) tidal.push_back(hi - trough);
            dir = -1, lo = x[i];
        } else if (dir <= 0 && x[i] > lo + band) {  // a trough at lo
            trough = lo, dir = 1, hi = x[i];
        }
    }
    if (tidal.empty()) return 0;
    std::nth_element(tidal.begin(), tidal.begin() + (ptrdiff_t)(tidal.size() / 2), tidal.end());
    return tidal[tidal.size() / 2];
}

// What is slower than `period_s` removed: x minus its zero-phase low-pass (a 2nd-order
// Butterworth run forward and backward, reflection-padded).
inline std::vector<double> remove_slower_than(const std::vector<double>& x, double rate, double period_s) {
    const double w = std::tan(M_PI / (period_s * rate)), q = std::sqrt(2.0);
    const double n0 = 1 / (1 + q * w + w * w), b0 = w * w * n0, a1 = 2 * (w * w - 1) * n0, a2 = (1 - q * w + w * w) * n0;
    const size_t n = x.size(), pad = std::min(n - 1, (size_t)(2 * period_s * rate));
    std::vector<double> y;
    for (size_t i = pad; i > 0; --i) y.push_back(2 * x[0] - x[i]);
    y.insert(y.end(), x.begin(), x.end());
    for (size_t i = 1; i <= pad; ++i) y.push_back(2 * x[n - 1] - x[n - 1 - i]);
    for (int pass = 0; pass < 2; ++pass) {
        double x1 = y[0], x2 = y[0], y1 = y[0], y2 = y[0];
        for (double& v : y) {
            const double out = b0 * (v + 2 * x1 + x2) - a1 * y1 - a2 * y2;
            x2 = x1, x1 = v, y2 = y1, y1 = out, v = out;
        }
        std::reverse(y.begin(), y.end());
    }
    std::vector<double> r(n);
    for (size_t i = 0; i < n; ++i) r[i] = x[i] - y[pad + i];
    return r;
}

// The real recording's RSP column scaled to a median tidal volume of `tidal_l`.
inline bool load_true_breathing(const std::string& path, double tidal_l, TrueBreathing& out) {
    pneuma::baker::AlignedBytes text;
    if (!pneuma::baker::read_file(path, text)) return false;
    pneuma::baker::Table t;
    if (!pneuma::baker::parse_table(std::string_view((const char*)text.data(), text.size()), path, t)) return false;
    const auto it = std::find(t.names.begin(), t.names.end(), "RSP");
    if (it == t.names.end()) return false;
    out.v = t.columns[(size_t)(it - t.names.begin())];
    const double k = tidal_l / picked_tidal_volume(out.v, out.rate);
    for (double& x : out.v) x *= k;
    return true;
}

// One export convention.
struct ExportSpec {
    std::string name;
    enum Kind { flow, volume, belt } kind = flow;
    double rate_hz = 100;
    double unit = 1;                // multiplies L/s (flow) or L (volume): 60 = L/min, 1000 = mL/s or mL
    int inspiration_sign = 1;       // sign of inspiratory flow (or of the volume change) in the file
    std::string header;             // first line; empty = none
    std::vector<std::string> preamble;  // lines before it (device comments, '#' lines)
    char delimiter = ',';
    bool decimal_comma = false;
    bool time_column = true;
    double time_origin_s = 0;       // the file's clock at the truth's t = 0
    int time_digits = 0;            // > 0: time printed with this many significant digits (%.Ng)
    double offset_l_s = 0;          // zero-flow offset at the start, L/s
    double offset_end_l_s = NAN;    // at the end (a drifting zero); NaN = constant
    double inspired_factor = 1;     // the device reads inspired flow / this (gas cooler and drier than BTPS)
    double expired_factor = 1;      // and expired flow / this
    double volume_level_l = 2.5;    // volume exports: the level the device's integration starts from
    double noise_l_s = 0;           // sensor noise, white, L/s RMS (flow exports), seeded by the name
    double seconds = 0;             // > 0: only the first this many seconds of the recording
};

inline double export_offset(const ExportSpec& s, double t, double duration) {
    return std::isfinite(s.offset_end_l_s) ? s.offset_l_s + (s.offset_end_l_s - s.offset_l_s) * t / duration : s.offset_l_s;
}

// The measured flow (L/s, the file's sign) the device would report at truth time t.
inline double measured_flow(const TrueBreathing& truth, const ExportSpec& s, double t) {
    const double q = truth.flow(t);
    const double read = q > 0 ? q / s.inspired_factor : q / s.expired_factor;
    return s.inspiration_sign * read + export_offset(s, t, truth.duration());
}

inline std::string export_text(const TrueBreathing& truth, const ExportSpec& s) {
    std::string out;
    for (const std::string& p : s.preamble) out += p + "\n";
    if (!s.header.empty()) out += s.header + "\n";
    const double span = s.seconds > 0 ? std::min(s.seconds, truth.duration()) : truth.duration();
    const size_t n = (size_t)std::floor(span * s.rate_hz + 1e-9) + 1;
    std::vector<double> sig(n);
    double lo = 1e300, hi = -1e300;
    std::mt19937 rng((uint32_t)std::hash<std::string>{}(s.name));
    std::normal_distribution<double> noise(0.0, s.noise_l_s > 0 ? s.noise_l_s : 1.0);
    for (size_t k = 0; k < n; ++k) {
        const double t = (double)k / s.rate_hz;
        if (s.kind == ExportSpec::flow) sig[k] = (measured_flow(truth, s, t) + (s.noise_l_s > 0 ? noise(rng) : 0.0)) * s.unit;
        if (s.kind == ExportSpec::belt) sig[k] = s.inspiration_sign * truth.volume(t);
        lo = std::min(lo, sig[k]), hi = std::max(hi, sig[k]);
    }
    if (s.kind == ExportSpec::volume) {  // the device integrates what it measured (trapezoid at 10x the rate)
        double v = s.volume_level_l, tprev = 0, qprev = measured_flow(truth, s, 0);
        sig[0] = v * s.unit;
        for (size_t k = 1; k < n; ++k)
            for (int j = 1; j <= 10; ++j) {
                const double t = ((double)(k - 1) + j / 10.0) / s.rate_hz, q = measured_flow(truth, s, t);
                v += 0.5 * (q + qprev) * (t - tprev), tprev = t, qprev = q;
                if (j == 10) sig[k] = v * s.unit;
            }
    }
    if (s.kind == ExportSpec::belt)  // an impedance trace normalised to 0..1
        for (double& x : sig) x = (x - lo) / (hi - lo);
    char cell[64];
    auto put = [&](double x, const char* f) {
        std::snprintf(cell, sizeof(cell), f, x);
        if (s.decimal_comma)
            for (char* c = cell; *c; ++c)
                if (*c == '.') *c = ',';
        out += cell;
    };
    char tf[16];
    std::snprintf(tf, sizeof(tf), "%%.%dg", s.time_digits > 0 ? s.time_digits : 10);
    for (size_t k = 0; k < n; ++k) {
        if (s.time_column) put(s.time_origin_s + (double)k / s.rate_hz, tf), out += s.delimiter;
        put(sig[k], "%.5g");
        out += '\n';
    }
    return out;
}

// A clip judged against the truth on the source's clock, from the .pnc alone: the clip's
// first sample lies at metadata source_start_s on the file's clock, i.e. at truth time
// source_start_s - time_origin_s.
struct CaseScore {
    double correlation = 0;      // after removing what is slower than 30 s from both
    double correlation_raw = 0;  // as they are (for the record: drift removal and the loop closure lower it)
    double tidal_error = 1;      // clip / truth median tidal volume - 1
    double rms_fast_l = 1;       // RMS of clip - truth after removing what is slower than 30 s
    double source_start_s = NAN, truth_tidal_l = 0, clip_tidal_l = 0;
};

inline double correlation(const std::vector<double>& x, const std::vector<double>& y) {
    const size_t n = x.size();
    double mx = 0, my = 0;
    for (size_t i = 0; i < n; ++i) mx += x[i], my += y[i];
    mx /= (double)n, my /= (double)n;
    double sxy = 0, sxx = 0, syy = 0;
    for (size_t i = 0; i < n; ++i) sxy += (x[i] - mx) * (y[i] - my), sxx += (x[i] - mx) * (x[i] - mx), syy += (y[i] - my) * (y[i] - my);
    return sxy / std::sqrt(sxx * syy);
}

inline CaseScore score_clip(const TrueBreathing& truth, const ExportSpec& s, const ClipAsset& a) {
    CaseScore r;
    uint64_t size = 0;
    const char* meta = pn_clip_metadata(&a.clip, &size);
    const nlohmann::json m = nlohmann::json::parse(meta, meta + size, nullptr, false);
    if (m.is_discarded() || !m.contains("source_start_s")) return r;
    r.source_start_s = m["source_start_s"].get<double>();
    const double t0 = r.source_start_s - s.time_origin_s, dur = pn_clip_duration(&a.clip);
    std::vector<double> clip, ref;
    pn_clip_cursor cur;
    pn_clip_cursor_reset(&cur);
    for (double t = 0; t <= dur; t += 0.01) {
        float v;
        pn_clip_sample(&a.clip, (float)t, 0, &cur, &v, nullptr);
        clip.push_back(v);
        ref.push_back(truth.volume(t0 + t));
    }
    const size_t n = clip.size();
    r.correlation_raw = correlation(clip, ref);
    r.correlation = correlation(remove_slower_than(clip, 100, 30), remove_slower_than(ref, 100, 30));
    r.truth_tidal_l = picked_tidal_volume(ref, 100);
    r.clip_tidal_l = picked_tidal_volume(clip, 100);
    r.tidal_error = r.clip_tidal_l / r.truth_tidal_l - 1;
    std::vector<double> diff(n);
    for (size_t i = 0; i < n; ++i) diff[i] = clip[i] - ref[i];
    const std::vector<double> fast = remove_slower_than(diff, 100, 30);
    double ss = 0;
    for (double d : fast) ss += d * d;
    r.rms_fast_l = std::sqrt(ss / (double)n);
    return r;
}

}  // namespace pneuma_test
