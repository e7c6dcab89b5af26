// Spirometer and respiration-belt import: columns, units, inspiration sign, zero offset,
// zero-phase low-pass, trapezoid integration, hysteresis breath detection, drift correction
// (end-expiratory baseline or inspired/expired gas factor), BTPS, belt scaling and the chest
// share from two belts. Numbers and methods: PHYSIOLOGY.md ("Spirometer and belt recordings").
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <numeric>

#include "pneuma/baker/clip.hpp"

namespace pneuma::baker {
namespace {

constexpr double kMinRate = 10.0, kMaxRate = 10000.0, kMinSeconds = 10.0;

std::string lower(std::string s) {
    for (char& c : s) c = (char)std::tolower((unsigned char)c);
    return s;
}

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

// Second-order Butterworth low-pass, run forward and backward (zero phase), with odd
// reflection padding and steady-state start so the ends do not ring. The reflection is about
// the end samples, or with `pivot_s` > 0 about the mean of the first/last pivot_s seconds
// (for cutoffs far below the breathing rate, where an end sample is not the local level).
std::vector<double> lowpass_zero_phase(const std::vector<double>& x, double fc, double rate, double pivot_s = 0) {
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

// Breath phases: zero crossings of the flow with hysteresis (+-thr) and a minimum phase.
struct Onsets {
    std::vector<size_t> inhale, exhale;  // inhale[j] < exhale[j] < inhale[j+1]
};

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

// Resolves a column given by name (case-insensitive) or 1-based index.
Status find_column(const Table& t, const std::string& spec, const std::string& what, const std::string& name, int& out) {
    char* end = nullptr;
    const long idx = std::strtol(spec.c_str(), &end, 10);
    if (end != spec.c_str() && *end == '\0') {
        if (idx < 1 || (size_t)idx > t.columns.size())
            return Status::error(name + ": " + what + " column " + spec + " does not exist (the file has " +
                                 std::to_string(t.columns.size()) + " columns)");
        out = (int)idx - 1;
        return {};
    }
    for (size_t c = 0; c < t.names.size(); ++c)
        if (lower(t.names[c]) == lower(spec)) {
            out = (int)c;
            return {};
        }
    std::string names;
    for (const auto& n : t.names) names += (names.empty() ? "" : ", ") + n;
    return Status::error(name + ": no " + what + " column named '" + spec + "' (columns: " + (names.empty() ? "none, no header" : names) + ")");
}

bool contains(const std::string& s, const char* k) { return s.find(k) != std::string::npos; }

SignalUnit unit_from_name(const std::string& raw) {
    const std::string n = lower(raw);
    if (contains(n, "ml/s") || contains(n, "ml_s") || contains(n, "mlps") || contains(n, "ml/sec")) return SignalUnit::millilitres_per_second;
    if (contains(n, "l/min") || contains(n, "lpm") || contains(n, "l_min") || contains(n, "l/m)")) return SignalUnit::litres_per_minute;
    if (contains(n, "l/s") || contains(n, "lps") || contains(n, "l_s") || contains(n, "l/sec")) return SignalUnit::litres_per_second;
    if (contains(n, "(ml)") || contains(n, "[ml]") || contains(n, "_ml")) return SignalUnit::millilitres;
    if (contains(n, "(l)") || contains(n, "[l]") || (n.size() > 2 && n.compare(n.size() - 2, 2, "_l") == 0)) return SignalUnit::litres;
    if (contains(n, "(v)") || contains(n, "(mv)") || contains(n, "volt") || contains(n, "(au)") || contains(n, "a.u")) return SignalUnit::arbitrary;
    return SignalUnit::automatic;
}

bool is_flow_unit(SignalUnit u) {
    return u == SignalUnit::litres_per_second || u == SignalUnit::litres_per_minute || u == SignalUnit::millilitres_per_second;
}
bool is_volume_unit(SignalUnit u) { return u == SignalUnit::litres || u == SignalUnit::millilitres; }

const char* unit_name(SignalUnit u) {
    switch (u) {
        case SignalUnit::litres_per_second: return "L/s";
        case SignalUnit::litres_per_minute: return "L/min";
        case SignalUnit::millilitres_per_second: return "mL/s";
        case SignalUnit::litres: return "L";
        case SignalUnit::millilitres: return "mL";
        case SignalUnit::arbitrary: return "arbitrary (belt)";
        default: return "?";
    }
}
double unit_to_si(SignalUnit u) {
    switch (u) {
        case SignalUnit::litres_per_minute: return 1.0 / 60.0;
        case SignalUnit::millilitres_per_second:
        case SignalUnit::millilitres: return 1e-3;
        default: return 1.0;
    }
}

SignalKind kind_from_name(const std::string& raw) {
    const std::string n = lower(raw);
    if (contains(n, "flow")) return SignalKind::flow;
    if (contains(n, "vol")) return SignalKind::volume;
    if (contains(n, "rsp") || contains(n, "resp") || contains(n, "belt") || contains(n, "chest") || contains(n, "rib") ||
        contains(n, "thor") || contains(n, "abd") || contains(n, "rip"))
        return SignalKind::belt;
    return SignalKind::automatic;
}

bool is_time_name(const std::string& raw) {
    const std::string n = lower(raw);
    return n == "t" || n == "s" || n == "sec" || n == "seconds" || n == "ms" || n.rfind("time", 0) == 0 ||
           n.rfind("timestamp", 0) == 0 || n.rfind("t_", 0) == 0 || n.rfind("t (", 0) == 0;
}

// Inspiration sign from the shape of the volume: breathing dwells at its end-expiratory level
// (passive, exponential-like expiration and the pause) and passes quickly through its
// end-inspiratory peak, so the detrended volume is skewed toward its inspiration side.
// Returns +1 / -1, or 0 when the skewness is too small to tell (a near-sinusoid).
int detect_sign(const std::vector<double>& v, double rate, double& skew) {
    const size_t n = v.size(), half = std::max<size_t>(1, (size_t)(5.0 * rate));
    // Detrend with a centred 10 s moving average (prefix sums).
    std::vector<double> pre(n + 1, 0.0);
    for (size_t i = 0; i < n; ++i) pre[i + 1] = pre[i] + v[i];
    std::vector<double> d(n);
    for (size_t i = 0; i < n; ++i) {
        const size_t a = i > half ? i - half : 0, b = std::min(n, i + half + 1);
        d[i] = v[i] - (pre[b] - pre[a]) / (double)(b - a);
    }
    double m = 0, m2 = 0, m3 = 0;
    for (double x : d) m += x;
    m /= (double)n;
    for (double x : d) m2 += (x - m) * (x - m), m3 += (x - m) * (x - m) * (x - m);
    m2 /= (double)n;
    m3 /= (double)n;
    skew = m2 > 0 ? m3 / std::pow(m2, 1.5) : 0.0;
    if (std::fabs(skew) < 0.1) return 0;
    return skew > 0 ? 1 : -1;
}

// Zero offset of a flow: the median level of the flattest 0.2 s windows (end-expiratory pauses).
double zero_offset(const std::vector<double>& q, double rate) {
    const size_t w = std::max<size_t>(3, (size_t)(0.2 * rate));
    std::vector<std::pair<double, double>> win;  // (std, mean)
    for (size_t a = 0; a + w <= q.size(); a += w) {
        double m = 0, s = 0;
        for (size_t i = a; i < a + w; ++i) m += q[i];
        m /= (double)w;
        for (size_t i = a; i < a + w; ++i) s += (q[i] - m) * (q[i] - m);
        win.emplace_back(std::sqrt(s / (double)w), m);
    }
    if (win.empty()) return 0;
    std::sort(win.begin(), win.end());
    const size_t keep = std::max<size_t>(1, win.size() / 20);
    std::vector<double> means;
    for (size_t i = 0; i < keep; ++i) means.push_back(win[i].second);
    return median(means);
}

// Line slope of y over x (least squares).
double slope(const std::vector<double>& x, const std::vector<double>& y) {
    const double n = (double)x.size();
    if (n < 2) return 0;
    const double mx = std::accumulate(x.begin(), x.end(), 0.0) / n, my = std::accumulate(y.begin(), y.end(), 0.0) / n;
    double sxy = 0, sxx = 0;
    for (size_t i = 0; i < x.size(); ++i) sxy += (x[i] - mx) * (y[i] - my), sxx += (x[i] - mx) * (x[i] - mx);
    return sxx > 0 ? sxy / sxx : 0;
}

// Subtracts the piecewise-linear baseline through the end-expiratory minima (held flat
// before the first and after the last).
void subtract_baseline(std::vector<double>& v, const std::vector<size_t>& minima) {
    if (minima.empty()) return;
    std::vector<double> base(v.size());
    for (size_t i = 0; i < v.size(); ++i) {
        if (i <= minima.front()) {
            base[i] = v[minima.front()];
        } else if (i >= minima.back()) {
            base[i] = v[minima.back()];
        }
    }
    for (size_t j = 0; j + 1 < minima.size(); ++j) {
        const size_t a = minima[j], b = minima[j + 1];
        for (size_t i = a; i <= b; ++i)
            base[i] = v[a] + (v[b] - v[a]) * (double)(i - a) / (double)std::max<size_t>(1, b - a);
    }
    for (size_t i = 0; i < v.size(); ++i) v[i] -= base[i];
}

}  // namespace

double btps_factor(double temperature_c, double pressure_mmhg) {
    const double ph2o_hpa = 6.1094 * std::exp(17.625 * temperature_c / (temperature_c + 243.04));  // Magnus
    const double ph2o = ph2o_hpa * 0.750062;                                                    // mmHg
    return (310.0 / (273.0 + temperature_c)) * (pressure_mmhg - ph2o) / (pressure_mmhg - 47.0);
}

Status import_recording(std::string_view text, const std::string& name, const ClipImportOptions& opt,
                        ImportedRecording& out) {
    out = ImportedRecording{};
    Table t;
    if (Status s = parse_table(text, name, t); !s) return s;
    const bool header = !t.names.empty();
    const size_t ncols = t.columns.size();
    auto label = [&](int c) { return header ? "'" + t.names[c] + "'" : "column " + std::to_string(c + 1); };
    auto lines = [&](size_t a, size_t b) {
        return "lines " + std::to_string(t.lines[a]) + "-" + std::to_string(t.lines[b]);
    };

    // ---- columns
    int tcol = -1, scol = -1, acol = -1;
    if (!opt.time_column.empty() && lower(opt.time_column) != "none") {
        if (Status s = find_column(t, opt.time_column, "time", name, tcol); !s) return s;
    } else if (opt.time_column.empty()) {
        for (size_t c = 0; c < t.names.size() && tcol < 0; ++c)
            if (is_time_name(t.names[c])) tcol = (int)c;
        if (tcol < 0 && !header && ncols >= 2 && opt.sample_rate_hz <= 0) {
            bool increasing = true;
            for (size_t r = 1; r < t.rows() && increasing; ++r) increasing = t.columns[0][r] > t.columns[0][r - 1];
            if (increasing) tcol = 0;
        }
    }
    if (!opt.signal_column.empty()) {
        if (Status s = find_column(t, opt.signal_column, "signal", name, scol); !s) return s;
    } else {
        // By name: flow, then volume, then a belt; else the only column left.
        for (SignalKind want : {SignalKind::flow, SignalKind::volume, SignalKind::belt})
            for (size_t c = 0; c < t.names.size() && scol < 0; ++c)
                if ((int)c != tcol && kind_from_name(t.names[c]) == want && !contains(lower(t.names[c]), "abd")) scol = (int)c;
        if (scol < 0) {
            std::vector<int> rest;
            for (size_t c = 0; c < ncols; ++c)
                if ((int)c != tcol) rest.push_back((int)c);
            if (rest.size() == 1) {
                scol = rest[0];
            } else {
                std::string names;
                for (int c : rest) names += (names.empty() ? "" : ", ") + label(c);
                return Status::error(name + ": cannot tell which column holds the signal (" + names +
                                     "): pass --column NAME|INDEX");
            }
        }
    }
    if (!opt.abdomen_column.empty()) {
        if (Status s = find_column(t, opt.abdomen_column, "abdomen belt", name, acol); !s) return s;
    } else {
        for (size_t c = 0; c < t.names.size() && acol < 0; ++c)
            if ((int)c != scol && (int)c != tcol && contains(lower(t.names[c]), "abd")) acol = (int)c;
    }
    if (scol == tcol) return Status::error(name + ": the signal column and the time column are the same");

    // ---- kind and unit
    SignalUnit unit = opt.unit;
    out.unit_how = "given";
    if (unit == SignalUnit::automatic && header) {
        unit = unit_from_name(t.names[scol]);
        out.unit_how = "from the header";
    }
    SignalKind kind = opt.kind;
    if (kind == SignalKind::automatic) {
        if (acol >= 0) kind = SignalKind::belt;
        else if (is_flow_unit(unit)) kind = SignalKind::flow;
        else if (is_volume_unit(unit)) kind = SignalKind::volume;
        else if (unit == SignalUnit::arbitrary) kind = SignalKind::belt;
        else if (header) kind = kind_from_name(t.names[scol]);
    }
    if (kind == SignalKind::automatic)
        return Status::error(name + ": cannot tell whether " + label(scol) +
                             " is a flow, a volume or a belt: pass --signal flow|volume|belt");
    if (acol >= 0 && kind != SignalKind::belt) return Status::error(name + ": a second (abdomen) column needs --signal belt");
    if (kind == SignalKind::belt) unit = SignalUnit::arbitrary, out.unit_how = "belt";
    if (kind == SignalKind::flow && (is_volume_unit(unit) || unit == SignalUnit::arbitrary))
        return Status::error(name + ": unit " + unit_name(unit) + " is not a flow unit (L/s, L/min, mL/s)");
    if (kind == SignalKind::volume && (is_flow_unit(unit) || unit == SignalUnit::arbitrary))
        return Status::error(name + ": unit " + unit_name(unit) + " is not a volume unit (L, mL)");
    out.kind = kind == SignalKind::flow ? "flow" : kind == SignalKind::volume ? "volume" : (acol >= 0 ? "two belts" : "belt");
    out.columns = (tcol >= 0 ? "time " + label(tcol) + ", " : std::string()) + "signal " + label(scol) +
                  (acol >= 0 ? ", abdomen " + label(acol) : std::string());

    // ---- sample rate
    const size_t n0 = t.rows();
    double rate = 0;
    std::vector<double> sig = t.columns[scol], abd = acol >= 0 ? t.columns[acol] : std::vector<double>{};
    if (opt.sample_rate_hz > 0) {
        rate = opt.sample_rate_hz;
        if (!(rate >= kMinRate && rate <= kMaxRate))
            return Status::error(name + ": absurd sample rate " + fmt("%g", rate) + " Hz: expected 10 Hz to 10 kHz");
        out.report.push_back("sample rate: " + fmt("%g", rate) + " Hz (given)");
    } else if (tcol >= 0) {
        double scale = opt.time_scale > 0 ? opt.time_scale : 1.0;
        if (opt.time_scale <= 0 && header && contains(lower(t.names[tcol]), "ms")) scale = 1e-3;
        std::vector<double> time = t.columns[tcol];
        for (double& x : time) x *= scale;
        if (n0 < 2) return Status::error(name + ": too short: one data row");
        std::vector<double> dt;
        for (size_t r = 1; r < n0; ++r) {
            if (time[r] < time[r - 1])
                return Status::error(name + ":" + std::to_string(t.lines[r]) + ": time goes backwards (" +
                                     fmt("%g", t.columns[tcol][r]) + " after " + fmt("%g", t.columns[tcol][r - 1]) + ")");
            if (time[r] == time[r - 1])
                return Status::error(name + ":" + std::to_string(t.lines[r]) + ": time does not advance (" +
                                     fmt("%g", t.columns[tcol][r]) + " repeated)");
            dt.push_back(time[r] - time[r - 1]);
        }
        const double med = median(dt);
        rate = 1.0 / med;
        if (!(rate >= kMinRate && rate <= kMaxRate))
            return Status::error(name + ": absurd sample rate " + fmt("%g", rate) + " Hz from the time column (" +
                                 lines(0, n0 - 1) + "): expected 10 Hz to 10 kHz" +
                                 (scale == 1.0 ? "; if the times are milliseconds pass --time-unit ms" : ""));
        for (size_t r = 0; r < dt.size(); ++r)
            if (dt[r] > 5 * med)
                return Status::error(name + ":" + std::to_string(t.lines[r + 1]) + ": gap of " + fmt("%g", dt[r]) +
                                     " s in the time column (typical step " + fmt("%g", med) + " s)");
        bool uniform = true;
        for (double d : dt) uniform = uniform && std::fabs(d - med) <= 0.25 * med;
        if (!uniform) {
            // Resample onto a uniform grid by linear interpolation.
            const size_t n = (size_t)std::floor((time.back() - time.front()) * rate) + 1;
            auto resample = [&](const std::vector<double>& x) {
                std::vector<double> y(n);
                size_t j = 0;
                for (size_t i = 0; i < n; ++i) {
                    const double ti = time.front() + (double)i / rate;
                    while (j + 2 < time.size() && time[j + 1] < ti) ++j;
                    const double a = (ti - time[j]) / (time[j + 1] - time[j]);
                    y[i] = x[j] + (x[j + 1] - x[j]) * std::clamp(a, 0.0, 1.0);
                }
                return y;
            };
            sig = resample(sig);
            if (acol >= 0) abd = resample(abd);
            out.report.push_back("sample rate: " + fmt("%.6g", rate) + " Hz (time column, uneven: resampled to a uniform grid)");
        } else {
            out.report.push_back("sample rate: " + fmt("%.6g", rate) + " Hz (from the time column)");
        }
    } else {
        return Status::error(name + ": no time column: give the sample rate with --rate HZ");
    }
    out.rate_hz = rate;
    const size_t n = sig.size();
    if ((double)(n - 1) / rate < kMinSeconds)
        return Status::error(name + ": too short: " + fmt("%.3g", (double)(n - 1) / rate) + " s of data (" +
                             lines(0, n0 - 1) + "); need at least 10 s");

    // ---- low-pass (zero phase)
    const bool belt = kind == SignalKind::belt;
    double fc = opt.lowpass_hz > 0 ? opt.lowpass_hz : (belt ? 2.0 : 12.0);
    fc = std::min(fc, 0.4 * rate);
    out.lowpass_hz = fc;
    sig = lowpass_zero_phase(sig, fc, rate);
    if (acol >= 0) abd = lowpass_zero_phase(abd, fc, rate);

    // ---- zero offset (flow), inspiration sign
    if (kind == SignalKind::flow) {
        out.zero_offset = zero_offset(sig, rate);
        for (double& x : sig) x -= out.zero_offset;
    }
    auto orient = [&](std::vector<double>& x, const std::string& what) {
        double skew = 0;
        int sign = opt.inspiration_sign;
        std::string how = "given";
        if (sign == 0) {
            sign = detect_sign(kind == SignalKind::flow ? integrate(x, rate) : x, rate, skew);
            how = "detected: volume skewness " + fmt("%+.2f", skew) +
                  ", the signal dwells at its end-expiratory side (pause, passive expiration)";
            if (sign == 0) {
                sign = 1;
                how = "ambiguous (volume skewness " + fmt("%+.2f", skew) +
                      ", near-symmetric breathing): assumed positive; pass --inspiration negative if wrong";
            }
        }
        if (sign < 0)
            for (double& v : x) v = -v;
        out.report.push_back(what + "inspiration: " + (sign > 0 ? "positive" : "negative") + " (" + how + ")");
        if (what.empty()) out.inspiration = sign > 0 ? "positive" : "negative", out.inspiration_how = how;
    };
    orient(sig, acol >= 0 ? "rib cage belt " : "");
    if (acol >= 0) {
        orient(abd, "abdomen belt ");
        out.inspiration = "per belt";
        out.inspiration_how = "see report";
    }

    // ---- volume and flow in the signal's units; two belts are combined first
    std::vector<double> v, q;
    std::vector<double> rc_n, ab_n;  // normalised belts (two-belt mode)
    if (acol >= 0) {
        auto depth = [&](const std::vector<double>& x) {
            const Onsets o = detect_breaths(x, derivative(x, rate), rate, opt.hysteresis, opt.min_phase_s, opt.min_depth);
            std::vector<double> vt;
            for (size_t j = 0; j < o.exhale.size(); ++j) vt.push_back(x[o.exhale[j]] - x[o.inhale[j]]);
            return vt.empty() ? 0.0 : median(vt);
        };
        const double drc = depth(sig), dab = depth(abd);
        if (!(drc > 0) || !(dab > 0)) return Status::error(name + ": no breaths found in one of the two belts");
        rc_n = sig, ab_n = abd;
        for (double& x : rc_n) x /= drc;
        for (double& x : ab_n) x /= dab;
        v.resize(n);
        const double r = opt.belt_ratio;
        for (size_t i = 0; i < n; ++i) v[i] = (r * rc_n[i] + ab_n[i]) / (r + 1.0);
        q = derivative(v, rate);
    } else if (kind == SignalKind::flow) {
        q = sig;
        v = integrate(q, rate);
    } else {
        v = sig;
        q = derivative(v, rate);
    }

    // ---- breaths
    Onsets on = detect_breaths(v, q, rate, opt.hysteresis, opt.min_phase_s, opt.min_depth);
    if (on.inhale.size() < 3)
        return Status::error(name + ": too short: " + std::to_string(on.inhale.size() ? on.inhale.size() - 1 : 0) +
                             " complete breaths detected in " + lines(0, n0 - 1) + "; need at least 2");

    // ---- units (spirometer): given, from the header, or detected from a plausible tidal volume
    if (!belt) {
        if (unit == SignalUnit::automatic) {
            std::vector<double> vt;
            for (size_t j = 0; j < on.exhale.size(); ++j) vt.push_back(v[on.exhale[j]] - v[on.inhale[j]]);
            const double raw = median(vt);
            const SignalUnit flows[] = {SignalUnit::litres_per_second, SignalUnit::litres_per_minute,
                                        SignalUnit::millilitres_per_second};
            const SignalUnit vols[] = {SignalUnit::litres, SignalUnit::millilitres};
            double best = 1e30;
            std::string others;
            auto consider = [&](SignalUnit u) {
                const double litres = raw * unit_to_si(u);
                const double d = std::fabs(std::log(std::max(litres, 1e-12) / 0.6));
                others += std::string(others.empty() ? "" : ", ") + fmt("%.3g L", litres) + " in " + unit_name(u);
                if (d < best) best = d, unit = u;
            };
            if (kind == SignalKind::flow)
                for (SignalUnit u : flows) consider(u);
            else
                for (SignalUnit u : vols) consider(u);
            out.unit_how = "detected from the median tidal volume: " + others + "; closest to a plausible 0.6 L";
        }
        const double k = unit_to_si(unit);
        for (double& x : v) x *= k;
        for (double& x : q) x *= k;
        out.zero_offset *= k;
    }
    out.unit = unit_name(unit);
    out.report.insert(out.report.begin(), std::string("signal: ") + out.kind + " (" + out.columns + ")");
    out.report.push_back(std::string("units: ") + out.unit + " (" + out.unit_how + ")");
    if (kind == SignalKind::flow) out.report.push_back("zero offset removed: " + fmt("%.4g", out.zero_offset) + " L/s");
    out.report.push_back("low-pass: " + fmt("%g", fc) + " Hz, zero phase (2nd-order Butterworth, forward and backward)");

    // ---- BTPS (spirometer volumes)
    if (!belt && opt.btps_factor != 1.f) {
        if (!(opt.btps_factor > 0.5f && opt.btps_factor < 1.5f))
            return Status::error(name + ": BTPS factor " + fmt("%g", opt.btps_factor) + " is outside 0.5..1.5");
        for (double& x : v) x *= opt.btps_factor;
        for (double& x : q) x *= opt.btps_factor;
        out.btps = opt.btps_factor;
        out.report.push_back("BTPS factor: " + fmt("%.4g", out.btps));
    }

    // ---- drift
    DriftMethod drift = opt.drift;
    if (drift == DriftMethod::automatic) drift = kind == SignalKind::flow ? DriftMethod::gas_factor : DriftMethod::baseline;
    if (drift == DriftMethod::gas_factor && belt)
        return Status::error(name + ": the gas-factor drift correction needs a spirometer flow or volume, not a belt");
    auto ee_levels = [&](const std::vector<double>& x) {
        std::vector<double> tt, lv;
        for (size_t i : on.inhale) tt.push_back((double)i / rate), lv.push_back(x[i]);
        return std::make_pair(tt, lv);
    };
    {
        auto [tt, lv] = ee_levels(v);
        out.report.push_back("drift before correction: " + fmt("%.4g", slope(tt, lv) * 60.0) + " L/min (end-expiratory levels)");
    }
    if (drift == DriftMethod::baseline) {
        subtract_baseline(v, on.inhale);
        out.drift = "baseline";
        out.report.push_back("drift: end-expiratory baseline (piecewise linear through every inhale onset)");
    } else if (drift == DriftMethod::gas_factor) {
        // Expired gas is warmer and wetter: scale expired flow by g so that the end-expiratory
        // levels I_j + g X_j stay level (least squares), then a very weak high-pass.
        std::vector<double> ins(n), exs(n);
        for (size_t i = 0; i < n; ++i) ins[i] = std::max(q[i], 0.0), exs[i] = std::min(q[i], 0.0);
        const std::vector<double> I = integrate(ins, rate), X = integrate(exs, rate);
        std::vector<double> Ij, Xj;
        for (size_t i : on.inhale) Ij.push_back(I[i]), Xj.push_back(X[i]);
        const double mi = std::accumulate(Ij.begin(), Ij.end(), 0.0) / Ij.size();
        const double mx = std::accumulate(Xj.begin(), Xj.end(), 0.0) / Xj.size();
        double cov = 0, var = 0;
        for (size_t j = 0; j < Ij.size(); ++j) cov += (Ij[j] - mi) * (Xj[j] - mx), var += (Xj[j] - mx) * (Xj[j] - mx);
        double g = var > 0 ? -cov / var : 1.0;
        if (!(g > 0.75 && g < 1.33)) {
            out.report.push_back("warning: inspired/expired ratio " + fmt("%.3g", g) +
                                 " is far from 1 (leak?); clamped to 0.75..1.33");
            g = std::clamp(g, 0.75, 1.33);
        }
        out.gas_factor = g;
        for (size_t i = 0; i < n; ++i) v[i] = I[i] + g * X[i];
        // Pivot about the mean of whole breaths at each end (about 20 s).
        const std::vector<double> slow = lowpass_zero_phase(v, 0.005, rate, 20.0);
        for (size_t i = 0; i < n; ++i) v[i] -= slow[i];
        out.drift = "gas_factor";
        out.report.push_back("drift: inspired/expired gas factor " + fmt("%.4f", g) +
                             " on expired flow, then a 0.005 Hz zero-phase high-pass");
    } else {
        out.drift = "none";
        out.report.push_back("drift: not corrected");
    }
    {
        // Zero at the median end-expiratory level.
        auto [tt, lv] = ee_levels(v);
        const double z = median(lv);
        for (double& x : v) x -= z;
        for (double& x : lv) x -= z;
        out.residual_drift_l_per_min = slope(tt, lv) * 60.0;
    }

    // ---- belts: scale to the given tidal volume
    auto tidal = [&](const std::vector<double>& x) {
        std::vector<double> vt;
        for (size_t j = 0; j + 1 < on.inhale.size() && j < on.exhale.size(); ++j) vt.push_back(x[on.exhale[j]] - x[on.inhale[j]]);
        return vt;
    };
    if (belt) {
        const double raw = median(tidal(v));
        if (!(raw > 0)) return Status::error(name + ": the belt signal shows no breaths");
        if (!(opt.belt_tidal_volume_l > 0.f && opt.belt_tidal_volume_l < 6.f))
            return Status::error(name + ": belt tidal volume must be in (0, 6) L");
        const double k = opt.belt_tidal_volume_l / raw;
        for (double& x : v) x *= k;
        out.report.push_back("belt scaled to a median tidal volume of " + fmt("%g", opt.belt_tidal_volume_l) + " L");
    }
    if (drift != DriftMethod::none)
        out.report.push_back("residual drift: " + fmt("%.4g", out.residual_drift_l_per_min) + " L/min");

    // ---- breaths, sighs, statistics
    const std::vector<double> vt = tidal(v);
    const double med_vt = median(vt);
    for (size_t j = 0; j + 1 < on.inhale.size() && j < on.exhale.size(); ++j) {
        DetectedBreath b;
        b.inhale_s = (double)on.inhale[j] / rate;
        b.exhale_s = (double)on.exhale[j] / rate;
        b.end_s = (double)on.inhale[j + 1] / rate;
        b.tidal_volume_l = vt[j];
        b.sigh = vt[j] > opt.sigh_factor * med_vt;
        out.breaths.push_back(b);
    }
    const double span = (double)(on.inhale.back() - on.inhale.front()) / rate;
    out.breath_rate_bpm = 60.0 * (double)(on.inhale.size() - 1) / span;
    out.tidal_volume_l = med_vt;

    // ---- two belts: chest share per breath, interpolated between breath midpoints
    if (acol >= 0) {
        const double r = opt.belt_ratio;
        std::vector<double> tm, sh;
        for (size_t j = 0; j + 1 < on.inhale.size() && j < on.exhale.size(); ++j) {
            const double erc = r * (rc_n[on.exhale[j]] - rc_n[on.inhale[j]]), eab = ab_n[on.exhale[j]] - ab_n[on.inhale[j]];
            const double tot = erc + eab;
            tm.push_back(0.5 * (on.inhale[j] + on.inhale[j + 1]));
            sh.push_back(tot > 1e-9 ? std::clamp(erc / tot, 0.0, 1.0) : r / (r + 1.0));
        }
        out.share.resize(n);
        for (size_t i = 0; i < n; ++i) {
            const double x = (double)i;
            if (x <= tm.front()) out.share[i] = sh.front();
            else if (x >= tm.back()) out.share[i] = sh.back();
            else {
                const size_t j = (size_t)(std::upper_bound(tm.begin(), tm.end(), x) - tm.begin()) - 1;
                out.share[i] = sh[j] + (sh[j + 1] - sh[j]) * (x - tm[j]) / (tm[j + 1] - tm[j]);
            }
        }
        out.report.push_back("chest share from the two belts (rib cage : abdomen weight " + fmt("%g", r) +
                             " : 1 after normalising each): mean " +
                             fmt("%.3f", std::accumulate(sh.begin(), sh.end(), 0.0) / sh.size()));
    }

    // ---- trim to whole breaths so the clip loops
    size_t a = 0, b = n - 1;
    if (opt.trim_to_breaths) {
        a = on.inhale.front();
        b = on.inhale.back();
        out.trimmed = true;
    }
    out.trim_start_s = (double)a / rate;
    out.trim_end_s = (double)b / rate;
    std::vector<double> vv(v.begin() + (ptrdiff_t)a, v.begin() + (ptrdiff_t)b + 1);
    if (out.trimmed) {
        out.loop_mismatch_l = vv.back() - vv.front();
        const double len = (double)(vv.size() - 1);
        for (size_t i = 0; i < vv.size(); ++i) vv[i] -= out.loop_mismatch_l * (double)i / len;
        out.report.push_back("trimmed to whole breaths: " + fmt("%.3f", out.trim_start_s) + " s to " +
                             fmt("%.3f", out.trim_end_s) + " s (loop mismatch " + fmt("%.4f", out.loop_mismatch_l) +
                             " L spread over the clip)");
    }
    if (!out.share.empty()) out.share = std::vector<double>(out.share.begin() + (ptrdiff_t)a, out.share.begin() + (ptrdiff_t)b + 1);
    out.volume_l = std::move(vv);
    const double dur = (double)(out.volume_l.size() - 1) / rate;
    for (DetectedBreath& br : out.breaths) br.inhale_s -= out.trim_start_s, br.exhale_s -= out.trim_start_s, br.end_s -= out.trim_start_s;
    auto add_event = [&](double time, uint32_t k) {
        if (time < 0 || time >= dur) return;
        out.events.push_back(pn_clip_event{(float)time, k});
    };
    for (const DetectedBreath& br : out.breaths) {
        add_event(br.inhale_s, PN_EVENT_INHALE);
        if (br.sigh) add_event(br.inhale_s, PN_EVENT_SIGH);
        add_event(br.exhale_s, PN_EVENT_EXHALE);
    }
    std::stable_sort(out.events.begin(), out.events.end(),
                     [](const pn_clip_event& x, const pn_clip_event& y) { return x.time_s < y.time_s; });
    out.rest_level_l = std::accumulate(out.volume_l.begin(), out.volume_l.end(), 0.0) / (double)out.volume_l.size();
    size_t sighs = 0;
    for (const DetectedBreath& br : out.breaths) sighs += br.sigh;
    out.report.push_back("breaths: " + std::to_string(out.breaths.size()) + " (" + std::to_string(sighs) +
                         " sighs), rate " + fmt("%.2f", out.breath_rate_bpm) + " /min, median tidal volume " +
                         fmt("%.3f", out.tidal_volume_l) + " L");
    return {};
}

}  // namespace pneuma::baker
