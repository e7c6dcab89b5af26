// What a recording's own shape says: which kind of signal it is (flow, or a volume-like trace:
// spirometer volume or belt) and which sign inspiration has. Both rest on what holds across
// people breathing at rest (PHYSIOLOGY.md, "Spirometer and belt recordings"): inspiration is
// active and shorter than expiration (I:E about 1:1.5 to 1:2); expiration is passive recoil, its
// flow peaks early and decays; the end-expiratory pause sits at the volume minimum, where the
// flow is zero.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>

#include "clip_internal.hpp"

namespace pneuma::baker::clip_detail {
namespace {

// Dominant breathing period: the first autocorrelation peak after it turns negative, on the
// signal detrended over 10 s and decimated to about 10 Hz; lags 0.4 s (150 /min) to 20 s.
double breathing_period(const std::vector<double>& x, double rate) {
    const size_t step = std::max<size_t>(1, (size_t)std::floor(rate / 10.0));
    const std::vector<double> d = detrend_moving(x, rate, 10.0);
    std::vector<double> y;
    for (size_t i = 0; i < d.size(); i += step) y.push_back(d[i]);
    const double fs = rate / (double)step;
    const size_t n = y.size(), lag_lo = std::max<size_t>(1, (size_t)(0.4 * fs)), lag_hi = std::min(n / 2, (size_t)(20.0 * fs));
    double r0 = 0;
    for (double v : y) r0 += v * v;
    if (!(r0 > 0) || lag_hi <= lag_lo + 2) return 0;
    std::vector<double> r(lag_hi + 2, 0.0);
    for (size_t lag = 1; lag <= lag_hi + 1 && lag < n; ++lag) {
        double s = 0;
        for (size_t i = 0; i + lag < n; ++i) s += y[i] * y[i + lag];
        r[lag] = s / r0 * (double)n / (double)(n - lag);
    }
    bool negative = false;
    for (size_t lag = 1; lag <= lag_hi; ++lag) {
        negative = negative || r[lag] < 0;
        if (negative && lag >= lag_lo && r[lag] > r[lag - 1] && r[lag] >= r[lag + 1] && r[lag] > 0.1) return (double)lag / fs;
    }
    return 0;
}

}  // namespace

KindEvidence detect_kind(const std::vector<double>& x, double rate) {
    KindEvidence e;
    const size_t n = x.size();
    e.period_s = breathing_period(x, rate);
    const double period = e.period_s > 0 ? e.period_s : 4.0;
    const size_t win = std::max<size_t>(4, (size_t)(period * rate));

    // 1. The physical zero: a flow changes sign in (nearly) every breath, with balanced areas.
    size_t windows = 0, crossing = 0;
    for (size_t a = 0; a + win <= n; a += win) {
        const auto [lo, hi] = std::minmax_element(x.begin() + (ptrdiff_t)a, x.begin() + (ptrdiff_t)(a + win));
        ++windows;
        crossing += *lo < 0 && *hi > 0;
    }
    double sum = 0, sum_abs = 0;
    for (double v : x) sum += v, sum_abs += std::fabs(v);
    e.crossing = windows ? (double)crossing / (double)windows : 0;
    e.balance = sum_abs > 0 ? std::fabs(sum) / sum_abs : 1;

    // 2. Where the pauses sit: plateau samples (|slope| under 8 % of its 95th percentile) placed
    //    in the range of their breath-long window: at an extreme (0-20 %, 80-100 %) or mid-range.
    const std::vector<double> d = derivative(lowpass_zero_phase(x, std::min(2.0, 0.4 * rate), rate), rate);
    std::vector<double> ad(n);
    for (size_t i = 0; i < n; ++i) ad[i] = std::fabs(d[i]);
    const double flat = 0.08 * percentile(ad, 0.95);
    size_t bottom = 0, mid = 0, top = 0;
    for (size_t a = 0; a < n; a += win) {
        const size_t b = std::min(n, a + win);
        const std::vector<double> w(x.begin() + (ptrdiff_t)a, x.begin() + (ptrdiff_t)b);
        const double lo = percentile(w, 0.02), hi = percentile(w, 0.98);
        if (!(hi > lo)) continue;
        for (size_t i = a; i < b; ++i) {
            if (ad[i] > flat) continue;
            const double p = (x[i] - lo) / (hi - lo);
            (p < 0.2 ? bottom : p > 0.8 ? top : mid) += 1;
        }
    }
    const double plateau = (double)(bottom + mid + top);
    e.plateau_fraction = plateau / (double)std::max<size_t>(1, n);
    e.pause_mid = plateau > 0 ? (double)mid / plateau : 0;
    const double one_side = plateau > 0 ? (double)std::max(bottom, top) / plateau : 0;

    // 3. Volume or belt: is the breath size plausible as litres or millilitres?
    std::vector<double> dx = detrend_moving(x, rate, 2 * period);
    const double range = percentile(dx, 0.95) - percentile(dx, 0.05);
    const auto [lo, hi] = std::minmax_element(x.begin(), x.end());
    e.normalised = std::fabs(*lo) < 0.02 && std::fabs(*hi - 1.0) < 0.02;
    e.volume_plausible_l = range > 0.1 && range < 5.0 && !e.normalised;
    e.volume_plausible_ml = range > 100.0 && range < 5000.0;

    // Each line of evidence scores -2..2 (+ flow, - volume-like); strong opposite scores of
    // equal weight, or no evidence at all, are a split.
    int zero = 0, pauses = 0;
    if (e.crossing >= 0.9 && e.balance <= 0.15) zero = 2;
    else if (e.crossing >= 0.7 && e.balance <= 0.35) zero = 1;
    else if (e.crossing <= 0.3) zero = -2;  // never through zero: a level, not a flow
    else if (e.balance >= 0.6 && e.crossing < 0.7) zero = -1;
    // (a flow with a large zero offset still changes sign in most breaths, only unbalanced: 0)
    if (e.plateau_fraction >= 0.05 && e.pause_mid >= 0.35) pauses = 2;
    else if (e.plateau_fraction >= 0.02 && e.pause_mid >= 0.35) pauses = 1;
    else if (e.plateau_fraction >= 0.1 && e.pause_mid <= 0.1 && one_side >= 0.7) pauses = -2;
    else if (e.plateau_fraction >= 0.02 && e.pause_mid <= 0.12 && one_side >= 0.7) pauses = -1;
    // (brief turnarounds at both extremes, as in a sinusoid, say nothing: 0)
    e.how = "it changes sign in " + fmt("%.0f", 100 * e.crossing) + " % of breath-long windows and its area balance about zero is " +
            fmt("%.2f", e.balance) + " (a flow: nearly all, near 0; a volume or belt level: few, near 1; score " + std::to_string(zero) +
            "); " + fmt("%.0f", 100 * e.plateau_fraction) + " % of the time on plateaus, " + fmt("%.0f", 100 * e.pause_mid) +
            " % of them mid-range, " + fmt("%.0f", 100 * one_side) + " % at one extreme (a flow pauses at zero, mid-range; a volume at its minimum; score " +
            std::to_string(pauses) + ")";
    const int total = zero + pauses;
    if ((zero == 0 && pauses == 0) || total == 0) e.kind = SignalKind::automatic;  // split, or nothing to go on
    else if (total > 0) e.kind = SignalKind::flow;
    else e.kind = (e.volume_plausible_l || e.volume_plausible_ml) ? SignalKind::volume : SignalKind::belt;
    if (e.kind == SignalKind::volume || e.kind == SignalKind::belt)
        e.how += "; breath range " + fmt("%.3g", range) +
                 (e.normalised ? " in a trace normalised to 0..1 (a belt or impedance trace)"
                  : e.kind == SignalKind::volume ? " (plausible as a volume in " + std::string(e.volume_plausible_l ? "L" : "mL") + ")"
                                                 : " (implausible as litres or millilitres: a belt)");
    return e;
}

SignEvidence detect_sign(const std::vector<double>& v, double rate, const ClipImportOptions& opt) {
    SignEvidence e;
    const std::vector<double> vd = detrend_moving(v, rate, 10.0);
    const Onsets on = detect_breaths(vd, derivative(vd, rate), rate, opt.hysteresis, opt.min_phase_s, opt.min_depth);
    double ie = 0, pause = 0, shape = 0;
    std::vector<double> rises, falls, bots, tops, rmid, fmid;
    for (size_t j = 0; j + 1 < on.inhale.size() && j < on.exhale.size(); ++j) {
        const size_t a = on.inhale[j], p = on.exhale[j], b = on.inhale[j + 1];
        const double lo = std::min(vd[a], vd[b]), hi = vd[p], depth = hi - lo;
        if (!(depth > 0) || p <= a || b <= p) continue;
        const double rise = (double)(p - a), fall = (double)(b - p);
        ie += fall > 1.1 * rise ? 1 : rise > 1.1 * fall ? -1 : 0;
        size_t bottom = 0, top = 0;
        for (size_t i = a; i <= b; ++i) bottom += vd[i] < lo + 0.15 * depth, top += vd[i] > hi - 0.15 * depth;
        const double len = (double)(b - a + 1);
        pause += (double)bottom > (double)top + 0.05 * len ? 1 : (double)top > (double)bottom + 0.05 * len ? -1 : 0;
        const double done_rise = (vd[(a + p) / 2] - vd[a]) / (hi - vd[a]);
        const double done_fall = (hi - vd[(p + b) / 2]) / (hi - vd[b]);
        shape += done_fall > done_rise + 0.05 ? 1 : done_rise > done_fall + 0.05 ? -1 : 0;
        rises.push_back(rise / rate), falls.push_back(fall / rate), bots.push_back((double)bottom / len), tops.push_back((double)top / len);
        rmid.push_back(done_rise), fmid.push_back(done_fall);
        ++e.breaths;
    }
    if (e.breaths < 2) {
        e.how = "too few breaths to judge (" + std::to_string(e.breaths) + ")";
        return e;
    }
    const double nb = (double)e.breaths;
    e.ie_vote = ie / nb, e.pause_vote = pause / nb, e.shape_vote = shape / nb;
    e.rise_s = median(rises), e.fall_s = median(falls), e.bottom_dwell = median(bots), e.top_dwell = median(tops);
    e.rise_mid = median(rmid), e.fall_mid = median(fmid);
    const double combined = (e.ie_vote + e.pause_vote + e.shape_vote) / 3.0;
    e.confidence = std::min(1.0, std::fabs(combined));
    e.sign = e.confidence < 0.15 ? 0 : combined > 0 ? 1 : -1;
    // Described as if the rising side were inspiration; the caller flips the wording.
    e.how = std::to_string(e.breaths) + " breaths: rise " + fmt("%.2f", e.rise_s) + " s vs fall " + fmt("%.2f", e.fall_s) +
            " s (vote " + fmt("%+.2f", e.ie_vote) + ": inspiration is the shorter phase); dwell " + fmt("%.0f", 100 * e.bottom_dwell) +
            " % near the minimum vs " + fmt("%.0f", 100 * e.top_dwell) + " % near the maximum (vote " + fmt("%+.2f", e.pause_vote) +
            ": the end-expiratory pause sits at the volume minimum); " + fmt("%.0f", 100 * e.fall_mid) + " % of the fall vs " +
            fmt("%.0f", 100 * e.rise_mid) + " % of the rise done at mid-phase (vote " + fmt("%+.2f", e.shape_vote) +
            ": expiratory flow peaks early and decays)";
    return e;
}

int sign_from_words(const std::string& text, std::string& said) {
    // Tokens: words, and the sign marks '+', '-', ">0" (as '+'), "<0" (as '-'); each with
    // whether it touches the token before it.
    struct Tok {
        std::string s;
        bool glued;
        size_t at, end;
    };
    std::vector<Tok> toks;
    const std::string t = lower(text);
    bool glued = false;
    for (size_t i = 0; i < t.size();) {
        const unsigned char c = (unsigned char)t[i];
        if (std::isalpha(c)) {
            size_t j = i;
            while (j < t.size() && std::isalpha((unsigned char)t[j])) ++j;
            toks.push_back({t.substr(i, j - i), glued, i, j});
            i = j, glued = true;
        } else if (c == '+' || c == '-') {
            toks.push_back({std::string(1, (char)c), glued, i, i + 1});
            ++i, glued = true;
        } else if ((c == '>' || c == '<') && i + 1 < t.size()) {
            size_t j = i + 1;
            while (j < t.size() && t[j] == ' ') ++j;
            if (j < t.size() && t[j] == '0' && (j + 1 >= t.size() || !std::isdigit((unsigned char)t[j + 1]))) {
                toks.push_back({c == '>' ? "+" : "-", glued, i, j + 1});
                i = j + 1, glued = true;
            } else {
                ++i, glued = false;
            }
        } else {
            ++i, glued = false;
        }
    }
    auto stem = [](const std::string& w) {
        if (w.rfind("insp", 0) == 0 || w.rfind("inhal", 0) == 0 || w == "in" || w == "inh") return 1;
        if (w.rfind("expir", 0) == 0 || w.rfind("exhal", 0) == 0 || w == "exp" || w == "ex" || w == "out") return -1;
        return 0;
    };
    auto mark = [](const std::string& w) {
        if (w == "+" || w == "positive" || w == "pos") return 1;
        if (w == "-" || w == "negative" || w == "neg") return -1;
        return 0;
    };
    auto is_word = [](const Tok& k) { return std::isalpha((unsigned char)k.s[0]) != 0; };
    for (size_t i = 0; i < toks.size(); ++i) {
        const int st = stem(toks[i].s);
        if (!st) continue;
        const bool short_word = toks[i].s.size() <= 3;
        // the mark after the stem (skipping "is", "flow"), or before it
        size_t k = i + 1;
        while (k < toks.size() && (toks[k].s == "is" || toks[k].s == "flow")) ++k;
        int after = k < toks.size() ? mark(toks[k].s) : 0;
        if (after && !is_word(toks[k]) && k + 1 < toks.size() && toks[k + 1].glued && is_word(toks[k + 1])) after = 0;  // a hyphenated word
        if (after && short_word && (k != i + 1 || !toks[k].glued)) after = 0;  // "in" / "out" take only a touching mark
        int before = i > 0 ? mark(toks[i - 1].s) : 0;
        if (before && !is_word(toks[i - 1]) && i >= 2 && toks[i - 1].glued && is_word(toks[i - 2])) before = 0;
        if (before && (short_word || !is_word(toks[i - 1])) && !toks[i].glued) before = 0;
        if (after && before) continue;  // "-in-": a separator, not a sign
        const int m = after ? after : before;
        if (!m) continue;
        const size_t from = before ? toks[i - 1].at : toks[i].at, to = before ? toks[i].end : toks[k].end;
        said = text.substr(from, to - from);
        return st * m;
    }
    return 0;
}

}  // namespace pneuma::baker::clip_detail
