// Signal primitives of the spirometer / belt importer: statistics, the zero-phase low-pass,
// differentiation and integration, and hysteresis breath detection.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <numeric>

#include "clip_internal.hpp"

namespace pneuma::baker::clip_detail {

std::string lower(std::string s) {
    for (char& c : s) c = (char)std::tolower((unsigned char)c);
    return s;
}

bool contains(const std::string& s, const char* k) { return s.find(k) != std::string::npos; }

std::string fmt(const char* f, double x) {
    char b[64];
    std::snprintf(b, sizeof(b), f, x);
    return b;
}

double percentile(std::vector<double> x, double p) {
    if (x.empty()) return 0;
    const size_t k = std::min(x.size() - 1, (size_t)std::floor(p * (double)(x.size() - 1) + 0.5));
    std::nth_element(x.begin(), x.begin() + (ptrdiff_t)k, x.end());
    return x[k];
}
double median(std::vector<double> x) { return percentile(std::move(x), 0.5); }

double slope(const std::vector<double>& x, const std::vector<double>& y) {
    const double n = (double)x.size();
    if (n < 2) return 0;
    const double mx = std::accumulate(x.begin(), x.end(), 0.0) / n, my = std::accumulate(y.begin(), y.end(), 0.0) / n;
    double sxy = 0, sxx = 0;
    for (size_t i = 0; i < x.size(); ++i) sxy += (x[i] - mx) * (y[i] - my), sxx += (x[i] - mx) * (x[i] - mx);
    return sxx > 0 ? sxy / sxx : 0;
}

// Steady-state start and odd reflection padding, so the ends do not ring.
std::vector<double> lowpass_zero_phase(const std::vector<double>& x, double fc, double rate, double pivot_s) {
    const size_t n = x.size();
    if (n < 4 || !(fc > 0) || fc >= 0.5 * rate) return x;
    const double k = std::tan(M_PI * fc / rate), k2 = k * k, r2 = std::sqrt(2.0);
    const double norm = 1.0 / (1.0 + r2 * k + k2);
    const double b0 = k2 * norm, b1 = 2 * b0, b2 = b0, a1 = 2 * (k2 - 1) * norm, a2 = (1 - r2 * k + k2) * norm;
    const size_t pad = std::min(n - 1, std::max<size_t>(6, (size_t)(3.0 * rate / fc)));
    double p0 = x[0], p1 = x[n - 1];
    if (pivot_s > 0) {
        const size_t m = std::min(n, std::max<size_t>(1, (size_t)(pivot_s * rate)));
        p0 = std::accumulate(x.begin(), x.begin() + (ptrdiff_t)m, 0.0) / (double)m;
        p1 = std::accumulate(x.end() - (ptrdiff_t)m, x.end(), 0.0) / (double)m;
    }
    std::vector<double> y(n + 2 * pad);
    for (size_t i = 0; i < pad; ++i) y[i] = 2 * p0 - x[pad - i];
    for (size_t i = 0; i < n; ++i) y[pad + i] = x[i];
    for (size_t i = 0; i < pad; ++i) y[pad + n + i] = 2 * p1 - x[n - 2 - i];
    auto run = [&](std::vector<double>& s) {
        double z1 = (1 - b0) * s[0], z2 = (b2 - a2) * s[0];
        for (double& v : s) {
            const double in = v, out = b0 * in + z1;
            z1 = b1 * in - a1 * out + z2;
            z2 = b2 * in - a2 * out;
            v = out;
        }
    };
    run(y);
    std::reverse(y.begin(), y.end());
    run(y);
    std::reverse(y.begin(), y.end());
    return std::vector<double>(y.begin() + (ptrdiff_t)pad, y.begin() + (ptrdiff_t)(pad + n));
}

std::vector<double> derivative(const std::vector<double>& x, double rate) {
    const size_t n = x.size();
    std::vector<double> d(n, 0.0);
    if (n < 2) return d;
    d[0] = (x[1] - x[0]) * rate;
    d[n - 1] = (x[n - 1] - x[n - 2]) * rate;
    for (size_t i = 1; i + 1 < n; ++i) d[i] = (x[i + 1] - x[i - 1]) * 0.5 * rate;
    return d;
}

std::vector<double> integrate(const std::vector<double>& q, double rate) {
    std::vector<double> v(q.size(), 0.0);
    for (size_t i = 1; i < q.size(); ++i) v[i] = v[i - 1] + 0.5 * (q[i - 1] + q[i]) / rate;  // trapezoid
    return v;
}

std::vector<double> detrend_moving(const std::vector<double>& x, double rate, double window_s) {
    const size_t n = x.size(), half = std::max<size_t>(1, (size_t)(0.5 * window_s * rate));
    std::vector<double> pre(n + 1, 0.0), d(n);
    for (size_t i = 0; i < n; ++i) pre[i + 1] = pre[i] + x[i];
    for (size_t i = 0; i < n; ++i) {
        const size_t a = i > half ? i - half : 0, b = std::min(n, i + half + 1);
        d[i] = x[i] - (pre[b] - pre[a]) / (double)(b - a);
    }
    return d;
}

Onsets detect_breaths(const std::vector<double>& v, const std::vector<double>& q, double rate, double hysteresis,
                      double min_phase_s, double min_depth) {
    std::vector<double> aq(q.size());
    for (size_t i = 0; i < q.size(); ++i) aq[i] = std::fabs(q[i]);
    const double thr = hysteresis * percentile(aq, 0.95);
    struct Seg {
        size_t start;
        int sign;
    };
    std::vector<Seg> segs;
    int cur = 0;
    for (size_t i = 0; i < q.size(); ++i) {
        const int s = q[i] > thr ? 1 : (q[i] < -thr ? -1 : 0);
        if (s != 0 && s != cur) {
            segs.push_back({i, s});
            cur = s;
        }
    }
    // Merge phases shorter than the minimum into their neighbours, shortest first.
    const size_t min_len = (size_t)std::max(1.0, min_phase_s * rate);
    for (;;) {
        size_t best = SIZE_MAX, best_len = SIZE_MAX;
        for (size_t i = 0; i + 1 < segs.size(); ++i) {
            const size_t len = segs[i + 1].start - segs[i].start;
            if (len < min_len && len < best_len) best = i, best_len = len;
        }
        if (best == SIZE_MAX) break;
        segs.erase(segs.begin() + (ptrdiff_t)best);
        if (best > 0 && best < segs.size() && segs[best - 1].sign == segs[best].sign) segs.erase(segs.begin() + (ptrdiff_t)best);
        if (best == 0 && segs.size() > 1 && segs[0].sign == segs[1].sign) segs.erase(segs.begin() + 1);
    }
    Onsets o;
    auto argext = [&](size_t a, size_t b, bool want_min) {
        size_t k = a;
        for (size_t i = a; i <= b && i < v.size(); ++i)
            if (want_min ? v[i] < v[k] : v[i] > v[k]) k = i;
        return k;
    };
    for (size_t i = 1; i < segs.size(); ++i) {
        if (segs[i].sign > 0 && segs[i - 1].sign < 0) {
            const size_t k = argext(segs[i - 1].start, segs[i].start, true);
            if (!o.inhale.empty() && o.exhale.size() < o.inhale.size()) o.inhale.pop_back();  // no exhale seen: keep the later
            o.inhale.push_back(k);
        } else if (segs[i].sign < 0 && segs[i - 1].sign > 0 && o.exhale.size() < o.inhale.size()) {
            o.exhale.push_back(argext(segs[i - 1].start, segs[i].start, false));
        }
    }
    if (o.exhale.size() < o.inhale.size() && o.inhale.size() > o.exhale.size() + 1) o.inhale.resize(o.exhale.size() + 1);
    // Volume hysteresis: an inspiration rise or an expiration fall smaller than `min_depth` x
    // the median tidal volume is not a breath of its own. A small fall between two rises is a
    // stacked inspiration (a sigh's second inhale); a small rise during an expiration is a bump.
    // Merge the smallest offender first, until none is left.
    for (int pass = 0; pass < 100000 && o.exhale.size() >= 3; ++pass) {
        std::vector<double> rise;
        for (size_t j = 0; j < o.exhale.size(); ++j) rise.push_back(v[o.exhale[j]] - v[o.inhale[j]]);
        const double med = median(rise);
        double worst = min_depth;
        size_t at = SIZE_MAX;
        bool is_fall = false;
        for (size_t j = 0; j < o.exhale.size(); ++j) {
            if (j >= 1 && rise[j] / med < worst) worst = rise[j] / med, at = j, is_fall = false;
            if (j + 1 < o.inhale.size()) {
                const double fall = v[o.exhale[j]] - v[o.inhale[j + 1]];
                if (j + 1 < o.exhale.size() && fall / med < worst) worst = fall / med, at = j, is_fall = true;
            }
        }
        if (at == SIZE_MAX) break;
        if (is_fall) {
            // drop exhale j and inhale j+1: breath j rises on to the higher of the two peaks
            const size_t keep = v[o.exhale[at + 1]] > v[o.exhale[at]] ? o.exhale[at + 1] : o.exhale[at];
            o.exhale.erase(o.exhale.begin() + (ptrdiff_t)at);
            o.inhale.erase(o.inhale.begin() + (ptrdiff_t)at + 1);
            o.exhale[at] = keep;
        } else {
            // drop inhale j and exhale j: breath j-1 keeps the higher peak and falls on
            const size_t keep = v[o.exhale[at]] > v[o.exhale[at - 1]] ? o.exhale[at] : o.exhale[at - 1];
            o.inhale.erase(o.inhale.begin() + (ptrdiff_t)at);
            o.exhale.erase(o.exhale.begin() + (ptrdiff_t)at);
            o.exhale[at - 1] = keep;
        }
    }
    return o;
}

}  // namespace pneuma::baker::clip_detail
