// The two things that make integrated spirometer flow drift, told apart: the zero-flow offset
// of the sensor, read where the true flow is zero (the end-expiratory pause, at the volume
// minimum), and the inspired/expired gas factors, from physics (BTPS) or the header, with the
// recording's own balance of expired to inspired volume choosing between "the device already
// reports BTPS" and "it reads ambient gas" when neither the header nor the user says.
#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "clip_internal.hpp"

namespace pneuma::baker {
namespace {

// Saturated water vapour pressure, mmHg: the Magnus formula (Alduchov & Eskridge 1996),
// 6.1094 exp(17.625 T / (T + 243.04)) hPa; 47.0 mmHg at 37 C, 19.8 at 22 C.
double saturated_vapour_mmhg(double temperature_c) {
    return 0.750062 * 6.1094 * std::exp(17.625 * temperature_c / (temperature_c + 243.04));
}

}  // namespace

// The dry part of the gas is conserved (ideal gas law); in the lungs it is at 37 C, saturated.
double btps_factor(double temperature_c, double pressure_mmhg, double relative_humidity) {
    const double body = saturated_vapour_mmhg(37.0);
    return (310.15 / (273.15 + temperature_c)) * (pressure_mmhg - relative_humidity * saturated_vapour_mmhg(temperature_c)) /
           (pressure_mmhg - body);
}

}  // namespace pneuma::baker

namespace pneuma::baker::clip_detail {

ZeroOffset estimate_zero_offset(const std::vector<double>& q, double rate, const Onsets& on) {
    ZeroOffset z;
    const size_t n = q.size();
    z.end_s = n > 1 ? (double)(n - 1) / rate : 0;
    if (on.inhale.size() < 3 || on.exhale.empty()) return z;
    std::vector<double> aq(n), pre(n + 1, 0.0), pre2(n + 1, 0.0);
    for (size_t i = 0; i < n; ++i) aq[i] = std::fabs(q[i]), pre[i + 1] = pre[i] + q[i], pre2[i + 1] = pre2[i] + q[i] * q[i];
    const double peak = percentile(aq, 0.95);
    const size_t w = std::max<size_t>(4, (size_t)std::lround(0.2 * rate)), h = w / 2;
    const size_t stride = std::max<size_t>(1, (size_t)std::lround(0.01 * rate));  // candidates every 10 ms
    auto mean = [&](size_t s, size_t len) { return (pre[s + len] - pre[s]) / (double)len; };
    auto spread = [&](size_t s) {
        const double m = mean(s, w);
        return std::sqrt(std::max(0.0, (pre2[s + w] - pre2[s]) / (double)w - m * m));
    };
    // Flat: a window's spread within 2 x the noise floor (the spread of the flattest 1 % of all
    // windows: what sensor noise alone gives) plus 0.4 % of the peak flow.
    std::vector<double> spreads;
    for (size_t s = 0; s + w <= n; s += h) spreads.push_back(spread(s));
    const double flat = 2 * percentile(spreads, 0.01) + 0.004 * peak;
    const std::vector<double> v = integrate(q, rate);

    // 1. Candidates: flat windows, not ramps (halves that differ: the start of inspiration, a
    //    decaying tail), at the volume minimum of each breath, between halfway back to the last
    //    end-inspiration and halfway on to the next. They are the pause (zero flow) where a
    //    breath has one, and otherwise a steady slow end of expiration (negative) or a hesitant
    //    start of inspiration (positive), at levels that differ from breath to breath.
    struct Cand {
        double t, level, weight;
        size_t breath;
    };
    std::vector<Cand> cand;
    for (size_t j = 0; j < on.inhale.size(); ++j) {
        const size_t i = on.inhale[j];
        const size_t a = j > 0 && j - 1 < on.exhale.size() ? (on.exhale[j - 1] + i) / 2 : (i > (size_t)rate ? i - (size_t)rate : 0);
        const size_t b = std::min(n, j < on.exhale.size() ? (i + on.exhale[j]) / 2 : i + (size_t)rate);
        if (b < a + w) continue;
        ++z.candidates;
        const double depth = j < on.exhale.size() ? v[on.exhale[j]] - v[i] : 0;
        const size_t first = cand.size();
        for (size_t s = a; s + w <= b; s += stride) {
            const double m = mean(s, w), sd = spread(s);
            if (depth > 0 && 0.5 * (v[s] + v[s + w - 1]) - v[i] > 0.06 * depth) continue;
            if (!(sd <= flat && std::fabs(m) <= 0.2 * peak)) continue;
            if (std::fabs(mean(s + w - h, h) - mean(s, h)) > sd + 0.5 * flat / std::sqrt((double)h)) continue;
            cand.push_back({((double)s + 0.5 * (double)w) / rate, m, 1.0, j});
        }
        for (size_t k = first; k < cand.size(); ++k) cand[k].weight = 1.0 / (double)(cand.size() - first);
    }
    if (cand.size() < 3) return z;

    // 2. The zero is where the pauses of many breaths agree: the densest line level(t) = c0 +
    //    c1 (t - tm) through the candidates (kernel half-width: the flatness), over slopes up to
    //    a drift of 20 % of the peak flow across the recording (a drifting zero), 0 preferred.
    const double bw = 0.5 * flat, tm = 0.5 * z.end_s, span = std::max(1.0, z.end_s);
    double best_score = -1, best_c0 = 0, best_c1 = 0;
    const int steps = 40;
    const size_t nc = cand.size();
    std::vector<std::pair<double, double>> yw(nc);  // (level less the line's slope part, weight), sorted
    std::vector<double> sw(nc + 1), swy(nc + 1), swyy(nc + 1);
    for (int k = -steps; k <= steps; ++k) {
        const double c1 = 0.2 * peak / span * (double)k / steps;
        for (size_t i = 0; i < nc; ++i) yw[i] = {cand[i].level - c1 * (cand[i].t - tm), cand[i].weight};
        std::sort(yw.begin(), yw.end());
        for (size_t i = 0; i < nc; ++i) {
            const auto [y, wt] = yw[i];
            sw[i + 1] = sw[i] + wt, swy[i + 1] = swy[i] + wt * y, swyy[i + 1] = swyy[i] + wt * y * y;
        }
        // Epanechnikov kernel density at each candidate: sum of w (1 - ((y_j - y) / bw)^2) over
        // |y_j - y| < bw, from prefix sums over the sorted levels.
        size_t lo = 0, hi = 0;
        for (size_t i = 0; i < nc; ++i) {
            const double y = yw[i].first;
            while (yw[lo].first <= y - bw) ++lo;
            while (hi < nc && yw[hi].first < y + bw) ++hi;
            const double w = sw[hi] - sw[lo], wy = swy[hi] - swy[lo], wyy = swyy[hi] - swyy[lo];
            const double score = w - (wyy - 2 * y * wy + y * y * w) / (bw * bw) - 1e-3 * std::abs(k);  // ties: the flatter line
            if (score > best_score) best_score = score, best_c0 = y, best_c1 = c1;
        }
    }
    // 3. The breaths on that line: each one's closest candidate, then their mean level (and,
    //    for a drifting zero, their least-squares line).
    std::vector<double> ts, ys;
    for (size_t j = 0, k = 0; k < cand.size(); ++j) {
        double best = 2 * bw, t = 0, y = 0;
        for (; k < cand.size() && cand[k].breath <= j; ++k) {
            const double e = std::fabs(cand[k].level - best_c0 - best_c1 * (cand[k].t - tm));
            if (cand[k].breath == j && e < best) best = e, t = cand[k].t, y = cand[k].level;
        }
        if (best < bw) ts.push_back(t), ys.push_back(y);
    }
    if (ys.size() < 3) return z;
    double c1 = best_c1 != 0 ? slope(ts, ys) : 0.0, c0 = 0;
    for (size_t k = 0; k < ts.size(); ++k) c0 += ys[k] - c1 * ts[k];
    c0 /= (double)ts.size();
    z.measured = true;
    z.pauses = ys.size();
    z.at_start = c0 + c1 * z.start_s;
    z.at_end = c0 + c1 * z.end_s;
    return z;
}

void gas_balance(const std::vector<double>& q, double rate, const Onsets& on, double& median_ratio, double& iqr, size_t& breaths) {
    std::vector<double> ratio;
    for (size_t j = 0; j + 1 < on.inhale.size(); ++j) {
        double in = 0, ex = 0;
        for (size_t i = on.inhale[j]; i < on.inhale[j + 1]; ++i) {
            const double m = 0.5 * (q[i] + q[i + 1]) / rate;
            (m > 0 ? in : ex) += std::fabs(m);
        }
        if (in > 0) ratio.push_back(ex / in);
    }
    breaths = ratio.size();
    median_ratio = median(ratio);
    iqr = percentile(ratio, 0.75) - percentile(ratio, 0.25);
}

bool gas_from_words(const std::string& text, ClipImportOptions::Gas& mode, double& factor, std::string& said) {
    const std::string t = lower(text);
    const size_t b = t.find("btps"), a = t.find("atps");
    if (b != std::string::npos) {
        // "BTPS factor 1.10", "btps=1.095", "BTPS: 1,1": a number within a few characters.
        size_t i = b + 4;
        while (i < t.size() && i < b + 16 && !std::isdigit((unsigned char)t[i])) ++i;
        if (i < t.size() && i < b + 16) {
            std::string num = t.substr(i, 8);
            std::replace(num.begin(), num.end(), ',', '.');
            const double f = std::strtod(num.c_str(), nullptr);
            if (f > 0.5 && f < 1.5) {
                mode = ClipImportOptions::Gas::factor, factor = f;
                said = text.substr(b, i - b + std::min<size_t>(num.size(), 5));
                return true;
            }
        }
        const bool negated = (b >= 3 && t.compare(b - 3, 3, "no ") == 0) || (b >= 4 && t.compare(b - 4, 4, "not ") == 0);
        mode = negated ? ClipImportOptions::Gas::ambient : ClipImportOptions::Gas::btps;
        said = text.substr(negated ? b - (t.compare(b - 3, 3, "no ") == 0 ? 3 : 4) : b, negated ? 8 : 4);
        return true;
    }
    if (a != std::string::npos) {
        mode = ClipImportOptions::Gas::ambient;
        said = text.substr(a, 4);
        return true;
    }
    return false;
}

}  // namespace pneuma::baker::clip_detail
