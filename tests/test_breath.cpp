// Procedural breathing: the paper's sinusoid exactly, and the physiological generator's
// rate, depth, timing, shape, variability, sighs, exertion with recovery, panting and speech,
// each measured from the generator's output by the test itself.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

#include "alloc_counter.hpp"
#include "pneuma/clip.h"

namespace {

struct Run {
    double dt;
    std::vector<double> v, s;
    std::vector<double> inhale, exhale, sigh;  // event times
};

Run run(const pn_breath_params& p, double seconds, uint32_t seed = 1, double rate = 200.0, pn_breath_gen* state = nullptr,
        double t0 = 0.0) {
    pn_breath_gen local;
    pn_breath_gen* g = state ? state : &local;
    if (!state) pn_breath_gen_init(g, seed);
    Run r;
    r.dt = 1.0 / rate;
    const size_t n = (size_t)(seconds * rate) + 1;
    for (size_t k = 0; k < n; ++k) {
        uint32_t kinds[8];
        float ages[8];
        float v, s;
        const bool first = k == 0 && !state;
        const uint32_t c = pn_breath_gen_step(g, &p, first ? 0.f : (float)r.dt, &v, &s, kinds, ages, 8);
        const double t = t0 + k * r.dt;
        for (uint32_t e = 0; e < c && e < 8; ++e) {
            const double when = t - ages[e];
            (kinds[e] == PN_EVENT_INHALE ? r.inhale : kinds[e] == PN_EVENT_EXHALE ? r.exhale : r.sigh).push_back(when);
        }
        r.v.push_back(v);
        r.s.push_back(s);
    }
    return r;
}

double rate_bpm(const std::vector<double>& onsets) {
    if (onsets.size() < 2) return 0;
    return 60.0 * (onsets.size() - 1) / (onsets.back() - onsets.front());
}

// Breaths counted from the volume alone: upward crossings of the mean with a dead band.
size_t count_breaths(const std::vector<double>& v, double band) {
    const double m = std::accumulate(v.begin(), v.end(), 0.0) / v.size();
    size_t n = 0;
    int state = 0;
    for (double x : v) {
        if (x > m + band && state <= 0) {
            if (state < 0) ++n;
            state = 1;
        } else if (x < m - band) {
            state = -1;
        }
    }
    return n;
}

pn_breath_params preset(pn_breath_state s) {
    pn_breath_params p;
    REQUIRE(pn_breath_params_preset(s, &p) == PN_OK);
    REQUIRE(pn_breath_params_validate(&p) == PN_OK);
    return p;
}

}  // namespace

TEST_CASE("the sinusoid is the paper's v = A sin(2 pi f t)") {
    pn_breath_params p = preset(PN_BREATH_SINUSOID);
    p.amplitude_l = 0.4f;
    p.frequency_hz = 0.2f;
    const Run r = run(p, 60.0, 1, 100.0);
    double worst = 0;
    for (size_t k = 0; k < r.v.size(); ++k) worst = std::max(worst, std::fabs(r.v[k] - 0.4 * std::sin(2 * M_PI * 0.2 * k * r.dt)));
    // Float clock accumulation (6000 steps) is the only error: well below a millilitre.
    MESSAGE("sinusoid: largest deviation from A sin(2 pi f t) over 60 s: " << worst << " L");
    CHECK(worst < 1e-3);
    // Inhale onsets at the troughs (phase 3/4), exhale onsets at the peaks (phase 1/4).
    REQUIRE(r.inhale.size() >= 11);
    for (double t : r.inhale) CHECK(std::fabs(std::remainder(t - 3.75, 5.0)) < 1e-3);
    for (double t : r.exhale) CHECK(std::fabs(std::remainder(t - 1.25, 5.0)) < 1e-3);
    CHECK(rate_bpm(r.inhale) == doctest::Approx(12.0).epsilon(1e-4));
}

TEST_CASE("rest breathing has the asked rate, depth and timing, and is not a sinusoid") {
    pn_breath_params p = preset(PN_BREATH_REST);
    p.variability = 0.f;
    p.sigh_interval_s = 0.f;
    const Run r = run(p, 600.0);
    CHECK(rate_bpm(r.inhale) == doctest::Approx(13.0).epsilon(1e-3));
    // Counted independently from the volume signal alone.
    const size_t counted = count_breaths(r.v, 0.1);
    CHECK(std::fabs((double)counted - (double)(r.inhale.size() - 1)) <= 1.0);
    // Depth and Ti/Ttot
    const double vmax = *std::max_element(r.v.begin(), r.v.end()), vmin = *std::min_element(r.v.begin(), r.v.end());
    CHECK(vmax - vmin == doctest::Approx(0.5).epsilon(0.01));
    const double period = 60.0 / 13.0;
    for (size_t j = 0; j < r.exhale.size() && j < r.inhale.size(); ++j)
        CHECK(r.exhale[j] - r.inhale[j] == doctest::Approx(0.41 * period).epsilon(1e-3));
    // v = 0 is the rest (mean) shape: the output averages to zero over whole breaths.
    const size_t a = (size_t)(r.inhale[1] / r.dt), b = (size_t)(r.inhale.back() / r.dt);
    const double mean = std::accumulate(r.v.begin() + a, r.v.begin() + b, 0.0) / (double)(b - a);
    CHECK(std::fabs(mean) < 0.005);
    // Shape within one breath: inspiratory flow peaks mid-inspiration (rounded), expiratory
    // flow peaks early and decays, then an end-expiratory pause with no flow.
    const size_t i0 = (size_t)std::lround(r.inhale[3] / r.dt), ie = (size_t)std::lround(r.exhale[3] / r.dt);
    const size_t i1 = (size_t)std::lround(r.inhale[4] / r.dt);
    std::vector<double> q;
    for (size_t k = i0; k < i1; ++k) q.push_back((r.v[k + 1] - r.v[k]) / r.dt);
    const size_t ip = (size_t)(std::max_element(q.begin(), q.begin() + (ie - i0)) - q.begin());
    const size_t ep = (size_t)(std::min_element(q.begin() + (ie - i0), q.end()) - q.begin()) - (ie - i0);
    const double ti = (double)(ie - i0), te_total = (double)(i1 - ie);
    CHECK(ip / ti == doctest::Approx(0.5).epsilon(0.05));
    CHECK(ep / te_total < 0.2);  // expiratory peak in the first fifth
    const double pause = 0.2 * (period - 0.41 * period);
    const size_t pause_samples = (size_t)(pause / r.dt) - 2;
    double pause_flow = 0;
    for (size_t k = q.size() - pause_samples; k < q.size(); ++k) pause_flow = std::max(pause_flow, std::fabs(q[k]));
    CHECK(pause_flow < 1e-3);
    // A sinusoid of the same rate and depth differs by far more than the fit tolerance.
    double diff = 0;
    for (size_t k = i0; k < i1; ++k) {
        const double ph = (k - i0) * r.dt / period;
        diff = std::max(diff, std::fabs((r.v[k] - vmin) - 0.25 * (1 - std::cos(2 * M_PI * ph))));
    }
    CHECK(diff > 0.05);
}

TEST_CASE("breath-to-breath variability is seeded per NPC") {
    pn_breath_params p = preset(PN_BREATH_REST);
    p.sigh_interval_s = 0.f;
    const Run a = run(p, 300.0, 7), b = run(p, 300.0, 7), c = run(p, 300.0, 8);
    CHECK(a.v == b.v);
    CHECK(a.v != c.v);
    // Period coefficient of variation close to the asked 0.1.
    std::vector<double> periods;
    for (size_t j = 1; j < a.inhale.size(); ++j) periods.push_back(a.inhale[j] - a.inhale[j - 1]);
    const double m = std::accumulate(periods.begin(), periods.end(), 0.0) / periods.size();
    double var = 0;
    for (double x : periods) var += (x - m) * (x - m);
    const double cv = std::sqrt(var / periods.size()) / m;
    MESSAGE("period CV " << cv << " (asked 0.1), mean period " << m << " s (seed 7) vs "
                         << (c.inhale.back() - c.inhale.front()) / (c.inhale.size() - 1) << " s (seed 8)");
    CHECK(cv > 0.05);
    CHECK(cv < 0.15);
    // Rates stay around the asked 13 /min: signature (+-8%) plus noise.
    CHECK(rate_bpm(a.inhale) > 11.0);
    CHECK(rate_bpm(a.inhale) < 15.5);
}

TEST_CASE("sighs: a stacked inspiration to 2-3 x VT, a long expiration and a pause") {
    pn_breath_params p = preset(PN_BREATH_REST);
    p.variability = 0.f;
    p.sigh_interval_s = 40.f;
    const Run r = run(p, 600.0, 3, 100.0);
    MESSAGE(r.sigh.size() << " sighs in 10 min at a mean interval of 40 s");
    CHECK(r.sigh.size() >= 6);
    CHECK(r.sigh.size() <= 30);
    for (double ts : r.sigh) {
        // Each sigh starts with an inhale; its peak is sigh_factor x VT above the start.
        CHECK(std::any_of(r.inhale.begin(), r.inhale.end(), [&](double t) { return std::fabs(t - ts) < 1e-6; }));
        const size_t k0 = (size_t)std::lround(ts / r.dt);
        const size_t k1 = std::min(r.v.size(), k0 + (size_t)(12.0 / r.dt));
        const double peak = *std::max_element(r.v.begin() + k0, r.v.begin() + k1);
        const double depth = peak - r.v[k0];
        CHECK(depth / 0.5 >= 2.0);
        CHECK(depth / 0.5 <= 3.0);
        // Pause: flat for at least 2 s before the next inhale.
        const auto next = std::upper_bound(r.inhale.begin(), r.inhale.end(), ts + 1e-6);
        if (next == r.inhale.end()) continue;
        const size_t kn = (size_t)std::lround(*next / r.dt);
        CHECK(std::fabs(r.v[kn - 1] - r.v[kn - (size_t)(1.9 / r.dt)]) < 1e-4);
    }
}

TEST_CASE("exertion: VT first, then rate, EELV drops, recovery toward rest afterwards") {
    pn_breath_params rest = preset(PN_BREATH_REST), ex = preset(PN_BREATH_EXERTION);
    rest.variability = ex.variability = 0.f;
    rest.sigh_interval_s = ex.sigh_interval_s = 0.f;
    // Fresh in the exertion state: full effort.
    pn_breath_gen g;
    pn_breath_gen_init(&g, 5);
    const Run full = run(ex, 60.0, 5, 100.0, &g);
    CHECK(rate_bpm(full.inhale) == doctest::Approx(36.0).epsilon(0.03));
    const double vmax = *std::max_element(full.v.begin() + 1000, full.v.end());
    const double vmin = *std::min_element(full.v.begin() + 1000, full.v.end());
    CHECK(vmax - vmin == doctest::Approx(2.2).epsilon(0.03));
    const Run quiet = run(rest, 60.0, 5, 100.0);
    const double rest_min = *std::min_element(quiet.v.begin(), quiet.v.end());
    CHECK(vmin < rest_min - 0.3);  // end-expiratory volume below rest (part of ERV)
    // Stop exercising: the same generator now gets the rest state and recovers.
    const Run rec = run(rest, 240.0, 5, 100.0, &g, 60.0);
    auto rate_between = [&](const Run& r, double a, double b) {
        std::vector<double> on;
        for (double t : r.inhale)
            if (t >= a && t < b) on.push_back(t);
        return rate_bpm(on);
    };
    auto depth_between = [&](const Run& r, double a, double b) {
        const size_t i = (size_t)((a - 60.0) / r.dt), j = (size_t)((b - 60.0) / r.dt);
        return *std::max_element(r.v.begin() + i, r.v.begin() + j) - *std::min_element(r.v.begin() + i, r.v.begin() + j);
    };
    const double r1 = rate_between(rec, 60, 90), r2 = rate_between(rec, 120, 150), r3 = rate_between(rec, 270, 300);
    const double d1 = depth_between(rec, 60, 90), d2 = depth_between(rec, 120, 150), d3 = depth_between(rec, 270, 300);
    MESSAGE("recovery: rate " << r1 << " /min (0-30 s after), " << r2 << " (60-90 s), " << r3 << " (210-240 s); depth "
                              << d1 << " L, " << d2 << " L, " << d3 << " L");
    CHECK(r1 > r2 + 5);
    CHECK(r2 >= r3 - 0.01);
    CHECK(d1 > d2 + 0.2);
    CHECK(d2 > d3 + 0.05);
    CHECK(r3 == doctest::Approx(13.0).epsilon(0.02));
    CHECK(d3 == doctest::Approx(0.5).epsilon(0.1));
    CHECK(g.effort < 0.02f);
    // From rest into exertion: VT has risen further toward its maximum than the rate has.
    pn_breath_gen_init(&g, 6);
    run(rest, 30.0, 6, 100.0, &g);
    const Run rise = run(ex, 12.0, 6, 100.0, &g, 30.0);
    CHECK(g.effort > 0.2f);
    CHECK(g.effort < 0.7f);
    // Measured on the last complete breath: depth and period relative to rest -> full effort.
    REQUIRE(rise.inhale.size() >= 3);
    const size_t n = rise.inhale.size();
    const double t0 = rise.inhale[n - 2], t1 = rise.inhale[n - 1];
    const size_t k0 = (size_t)((t0 - 30.0) / rise.dt), k1 = (size_t)((t1 - 30.0) / rise.dt);
    const double vt = *std::max_element(rise.v.begin() + k0, rise.v.begin() + k1) - rise.v[k0];
    const double bpm = 60.0 / (t1 - t0);
    const double vt_frac = (vt - 0.5) / (2.2 - 0.5), rate_frac = (bpm - 13.0) / (36.0 - 13.0);
    MESSAGE("12 s into exertion: VT " << vt << " L (" << vt_frac * 100 << "% of the way), rate " << bpm << " /min ("
                                      << rate_frac * 100 << "%)");
    CHECK(vt_frac > rate_frac + 0.2);
}

TEST_CASE("panting is fast, shallow and near sinusoidal") {
    pn_breath_params p = preset(PN_BREATH_PANTING);
    p.variability = 0.f;
    const Run r = run(p, 20.0, 2, 400.0);
    CHECK(rate_bpm(r.inhale) == doctest::Approx(150.0).epsilon(0.01));
    const double vmax = *std::max_element(r.v.begin(), r.v.end()), vmin = *std::min_element(r.v.begin(), r.v.end());
    CHECK(vmax - vmin == doctest::Approx(0.2).epsilon(0.01));
    CHECK(r.s.back() == doctest::Approx(0.85));
    // Compare one cycle with a cosine through the same extremes.
    const size_t a = (size_t)std::lround(r.inhale[5] / r.dt), b = (size_t)std::lround(r.inhale[6] / r.dt);
    double worst = 0;
    for (size_t k = a; k < b; ++k) {
        const double ph = (double)(k - a) / (double)(b - a);
        worst = std::max(worst, std::fabs(r.v[k] - (vmin + (vmax - vmin) * 0.5 * (1 - std::cos(2 * M_PI * ph)))));
    }
    CHECK(worst < 0.01);
}

TEST_CASE("speech: a quick inhale before each phrase, a slow linear exhale through it") {
    pn_breath_params p = preset(PN_BREATH_SPEECH);
    p.variability = 0.f;
    const pn_speech_phrase phrases[] = {{3.f, 2.f}, {6.f, 6.f}, {13.f, 2.5f}, {30.f, 4.f}};
    p.phrases = phrases;
    p.phrase_count = 4;
    REQUIRE(pn_breath_params_validate(&p) == PN_OK);
    const Run r = run(p, 40.0, 4, 100.0);
    double peak_short = 0, peak_long = 0;
    for (const pn_speech_phrase& ph : phrases) {
        CAPTURE(ph.start_s);
        // an inhale onset within 0.85 s before the phrase
        const bool inhale_before = std::any_of(r.inhale.begin(), r.inhale.end(), [&](double t) {
            return t <= ph.start_s + 1e-3 && t >= ph.start_s - 0.85;
        });
        CHECK(inhale_before);
        // monotone, near-linear fall during the phrase (middle 80%)
        const size_t a = (size_t)((ph.start_s + 0.1 * ph.duration_s) / r.dt), b = (size_t)((ph.start_s + 0.9 * ph.duration_s) / r.dt);
        bool falling = true;
        for (size_t k = a + 1; k < b; ++k) falling = falling && r.v[k] <= r.v[k - 1] + 1e-6;
        CHECK(falling);
        const double x0 = a, x1 = b - 1, y0 = r.v[a], y1 = r.v[b - 1];
        double dev = 0;
        for (size_t k = a; k < b; ++k) dev = std::max(dev, std::fabs(r.v[k] - (y0 + (y1 - y0) * (k - x0) / (x1 - x0))));
        CHECK(dev < 0.1 * (y0 - y1));
        const double peak = r.v[(size_t)(ph.start_s / r.dt) + 5];
        if (ph.duration_s == 2.f) peak_short = peak;
        if (ph.duration_s == 6.f) peak_long = peak;
    }
    CHECK(peak_long > peak_short + 0.2);  // deeper breaths before longer phrases
    // Between 16 s and 29 s there is room for quiet breaths.
    const auto quiet = std::count_if(r.inhale.begin(), r.inhale.end(), [](double t) { return t > 16.0 && t < 28.0; });
    CHECK(quiet >= 2);
}

TEST_CASE("long generator steps report every breath with its age, stepping allocates nothing") {
    pn_breath_params p = preset(PN_BREATH_REST);
    p.variability = 0.f;
    p.sigh_interval_s = 0.f;
    pn_breath_gen g;
    pn_breath_gen_init(&g, 1);
    float v, s;
    uint32_t kinds[32];
    float ages[32];
    pn_breath_gen_step(&g, &p, 0.f, &v, &s, kinds, ages, 32);
    pneuma_test::AllocationScope scope;
    const uint32_t n = pn_breath_gen_step(&g, &p, 30.f, &v, &s, kinds, ages, 32);
    for (int i = 0; i < 100000; ++i) pn_breath_gen_step(&g, &p, 1 / 60.f, &v, &s, nullptr, nullptr, 0);
    CHECK(scope.stop() == 0);
    // 30 s at 13 /min: 6 or 7 inhales and as many exhales.
    uint32_t inh = 0;
    for (uint32_t i = 0; i < n && i < 32; ++i) {
        CHECK(ages[i] >= 0.f);
        CHECK(ages[i] <= 30.f);
        inh += kinds[i] == PN_EVENT_INHALE;
        if (i > 0) CHECK(ages[i] <= ages[i - 1] + 1e-5f);  // oldest first
    }
    CHECK(inh >= 6);
    CHECK(inh <= 7);
    CHECK(std::isfinite(v));
}
