// A synthetic breathing recording for the importer's tests, and the small helpers that turn
// it into delimited text and check the import report.
#pragma once

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "clip_support.hpp"

namespace pneuma_test {

namespace pb = pneuma::baker;

// An analytic breathing volume (independent of the runtime generator): half-cosine
// inspiration, exponential expiration, end-expiratory pause; `deep` lists breaths made
// `factor` times deeper.
struct Synth {
    double rate_bpm = 15, vt = 0.5, fs = 100, seconds = 120, ti_frac = 0.4, pause_frac = 0.25;
    std::vector<int> deep;
    double factor = 2.5;
};

inline double synth_volume(const Synth& s, double t) {
    const double period = 60.0 / s.rate_bpm;
    const int j = (int)std::floor(t / period);
    const double ph = t / period - j;
    const double vt = std::find(s.deep.begin(), s.deep.end(), j) != s.deep.end() ? s.vt * s.factor : s.vt;
    const double ti = s.ti_frac, te = (1 - s.ti_frac) * (1 - s.pause_frac);
    if (ph < ti) return vt * 0.5 * (1 - std::cos(M_PI * ph / ti));
    if (ph < ti + te) {
        const double u = (ph - ti) / te, k = 5.0;
        return vt * (std::exp(-k * u) - std::exp(-k)) / (1 - std::exp(-k)) * (0.5 - 0.5 * std::cos(M_PI * std::min(1.0, u * 8 + 1)));
    }
    return 0.0;
}

inline std::vector<double> synth_series(const Synth& s) {
    std::vector<double> v;
    const size_t n = (size_t)(s.seconds * s.fs) + 1;
    for (size_t k = 0; k < n; ++k) v.push_back(synth_volume(s, k / s.fs));
    return v;
}

inline std::string csv(const std::vector<std::vector<double>>& cols, const std::string& header, char sep = ',') {
    std::ostringstream o;
    o.precision(10);
    if (!header.empty()) o << header << '\n';
    for (size_t r = 0; r < cols[0].size(); ++r) {
        for (size_t c = 0; c < cols.size(); ++c) o << (c ? std::string(1, sep) : "") << cols[c][r];
        o << '\n';
    }
    return o.str();
}

inline std::vector<double> times(size_t n, double fs, double scale = 1.0) {
    std::vector<double> t(n);
    for (size_t k = 0; k < n; ++k) t[k] = k / fs * scale;
    return t;
}

inline std::vector<double> flow_of(const std::vector<double>& v, double fs) {
    std::vector<double> q(v.size());
    for (size_t k = 0; k < v.size(); ++k)
        q[k] = (v[std::min(k + 1, v.size() - 1)] - v[k ? k - 1 : 0]) * fs / ((k && k + 1 < v.size()) ? 2.0 : 1.0);
    return q;
}

inline pb::Status import(const std::string& text, pb::ImportedRecording& rec, pb::ClipImportOptions o = {}) {
    return pb::import_recording(text, "rec.csv", o, rec);
}

inline bool has_line(const pb::ImportedRecording& r, const std::string& needle) {
    return std::any_of(r.report.begin(), r.report.end(), [&](const std::string& l) { return l.find(needle) != std::string::npos; });
}

}  // namespace pneuma_test
