// The clock of an imported recording: a stated rate, the time column, or the uniform clock a
// time column quantised by its printing implies (a session clock printed to 5 significant
// digits repeats values past 100 s at 125 Hz). Real gaps, reversals and stalls fail naming the
// line.
#include <algorithm>
#include <climits>
#include <cmath>
#include <map>

#include "clip_internal.hpp"

namespace pneuma::baker::clip_detail {
namespace {

constexpr double kMinRate = 10.0, kMaxRate = 10000.0;
// Below this many rows a repeated or reversed time is an error, not a printing effect: too
// few samples to tell a clock from a coincidence.
constexpr size_t kMinRowsForQuantised = 100;

// The step a value was printed with: the largest 10^-d (d = 0..12) of which it is a whole
// multiple, up to the binary representation.
double printed_step(double x) {
    double step = 1.0;
    for (int d = 0; d <= 12; ++d, step *= 0.1) {
        const double y = x / step;
        if (std::fabs(y - std::round(y)) <= 1e-7 * std::max(1.0, std::fabs(y))) return step;
    }
    return 0.0;
}

std::string at_line(const std::string& name, const Table& t, size_t r) { return name + ":" + std::to_string(t.lines[r]) + ": "; }

// The uniform clock t0 + k dt by least squares over the rows; true when every time lies within
// half its printed step of it (plus the fit's own error and a hair of floating point).
bool uniform_clock_explains(const std::vector<double>& time, const std::vector<double>& step, double& t0, double& dt,
                            double& worst) {
    const size_t n = time.size();
    const double km = 0.5 * (double)(n - 1);
    double tm = 0;
    for (double x : time) tm += x;
    tm /= (double)n;
    double sxy = 0, sxx = 0;
    for (size_t k = 0; k < n; ++k) sxy += ((double)k - km) * (time[k] - tm), sxx += ((double)k - km) * ((double)k - km);
    dt = sxy / sxx;
    t0 = tm - dt * km;
    worst = 0;
    bool ok = dt > 0;
    for (size_t k = 0; k < n && ok; ++k) {
        const double e = std::fabs(time[k] - (t0 + dt * (double)k));
        worst = std::max(worst, e);
        // (5 % of the half step for the fitted clock's own error, ~ step / sqrt(n))
        ok = e <= 0.525 * step[k] + 1e-9 * std::max(1.0, std::fabs(time[k])) + 1e-3 * dt;
    }
    return ok;
}

}  // namespace

std::vector<double> resample_uniform(const std::vector<double>& time, const std::vector<double>& x, double rate, size_t n) {
    std::vector<double> y(n);
    size_t j = 0;
    for (size_t i = 0; i < n; ++i) {
        const double ti = time.front() + (double)i / rate;
        while (j + 2 < time.size() && time[j + 1] < ti) ++j;
        const double a = (ti - time[j]) / (time[j + 1] - time[j]);
        y[i] = x[j] + (x[j + 1] - x[j]) * std::clamp(a, 0.0, 1.0);
    }
    return y;
}

Status resolve_clock(const Table& t, int tcol, const ClipImportOptions& opt, const std::string& name, Clock& out) {
    out = Clock{};
    const size_t n = t.rows();
    const bool header = !t.names.empty();
    double scale = opt.time_scale > 0 ? opt.time_scale : 1.0;
    if (tcol >= 0 && opt.time_scale <= 0 && header && contains(lower(t.names[(size_t)tcol]), "ms")) scale = 1e-3;
    if (opt.sample_rate_hz > 0) {
        out.rate_hz = opt.sample_rate_hz;
        if (!(out.rate_hz >= kMinRate && out.rate_hz <= kMaxRate))
            return Status::error(name + ": absurd sample rate " + fmt("%g", out.rate_hz) + " Hz: expected 10 Hz to 10 kHz");
        out.start_s = tcol >= 0 ? t.columns[(size_t)tcol][0] * scale : 0.0;
        out.how = "given rate";
        out.report.push_back("sample rate: " + fmt("%g", out.rate_hz) + " Hz (given)" +
                             (tcol >= 0 ? "; the clock starts at the time column's first value, " + fmt("%.6g", out.start_s) + " s"
                                        : std::string()));
        return {};
    }
    if (tcol < 0) return Status::error(name + ": no time column: give the sample rate with --rate HZ");
    if (n < 2) return Status::error(name + ": too short: one data row");
    const std::vector<double>& raw = t.columns[(size_t)tcol];
    std::vector<double> time(n), step(n);
    for (size_t r = 0; r < n; ++r) time[r] = raw[r] * scale;
    // A value's printed step from the finest one among the values of its decade: "%g" drops
    // trailing zeros and "%.2f" prints 100.00, which both read back as 100 (step 1, seemingly).
    std::map<int, double> finest;
    double finest_all = 1e300;
    auto decade = [](double x) { return x == 0 ? INT_MIN : (int)std::floor(std::log10(std::fabs(x))); };
    for (size_t r = 0; r < n; ++r) {
        const double ps = printed_step(raw[r]);
        const int d = decade(raw[r]);
        finest[d] = finest.count(d) ? std::min(finest[d], ps) : ps;
        finest_all = std::min(finest_all, ps);
    }
    for (size_t r = 0; r < n; ++r) step[r] = (raw[r] == 0 ? finest_all : finest[decade(raw[r])]) * scale;

    // 1. A uniform clock that every printed time rounds from (the usual case, and the clock a
    //    coarsely printed column implies: its repeats and jumps are the printing's, not the device's).
    double t0 = 0, dt = 0, worst = 0;
    if (n >= kMinRowsForQuantised && uniform_clock_explains(time, step, t0, dt, worst)) {
        out.rate_hz = 1.0 / dt;
        out.start_s = t0;
        if (!(out.rate_hz >= kMinRate && out.rate_hz <= kMaxRate))
            return Status::error(name + ": absurd sample rate " + fmt("%g", out.rate_hz) + " Hz from the time column: " +
                                 "expected 10 Hz to 10 kHz" + (scale == 1.0 ? "; if the times are milliseconds pass --time-unit ms" : ""));
        size_t first_coarse = n;
        for (size_t r = 1; r < n && first_coarse == n; ++r)
            if (std::fabs(time[r] - time[r - 1] - dt) > 0.25 * dt) first_coarse = r;
        out.how = first_coarse < n ? "time column quantised by its printing: the uniform clock it implies" : "time column";
        if (first_coarse < n) {
            out.report.push_back("sample rate: " + fmt("%.6g", out.rate_hz) + " Hz: the time column is quantised by its printing (steps of " +
                                 fmt("%g", step[first_coarse]) + " s from line " + std::to_string(t.lines[first_coarse]) +
                                 ", where times repeat or jump); replaced by the uniform clock it implies, " + fmt("%.6g", t0) +
                                 " s + k / " + fmt("%.6g", out.rate_hz) + " Hz (every printed time within half its printed step of it; largest difference " +
                                 fmt("%.3g", worst) + " s)");
        } else {
            out.report.push_back("sample rate: " + fmt("%.6g", out.rate_hz) + " Hz (from the time column)");
        }
        return {};
    }

    // 2. Otherwise find what is wrong, naming the line; an uneven but sound clock is resampled.
    std::vector<double> dts;
    for (size_t r = 1; r < n; ++r)
        if (time[r] > time[r - 1]) dts.push_back(time[r] - time[r - 1]);
    const double med = dts.empty() ? 0.0 : median(dts);
    // Rounding a rising clock never makes it fall, so a fall is real; a repeat is real only
    // where the printing is fine enough to show the step.
    size_t first_repeat = 0;
    for (size_t r = 1; r < n; ++r) {
        if (time[r] < time[r - 1])
            return Status::error(at_line(name, t, r) + "time goes backwards (" + fmt("%g", raw[r]) + " after " + fmt("%g", raw[r - 1]) + ")");
        if (time[r] == time[r - 1]) {
            if (n < kMinRowsForQuantised || step[r] < 0.5 * med)
                return Status::error(at_line(name, t, r) + "time does not advance (" + fmt("%g", raw[r]) + " repeated)");
            if (!first_repeat) first_repeat = r;
        }
    }
    const double rate = 1.0 / med;
    if (!(rate >= kMinRate && rate <= kMaxRate))
        return Status::error(name + ": absurd sample rate " + fmt("%g", rate) + " Hz from the time column (lines " +
                             std::to_string(t.lines[0]) + "-" + std::to_string(t.lines[n - 1]) + "): expected 10 Hz to 10 kHz" +
                             (scale == 1.0 ? "; if the times are milliseconds pass --time-unit ms" : ""));
    const double gap_med = first_repeat ? (time[n - 1] - time[0]) / (double)(n - 1) : med;  // printing: the mean step
    for (size_t r = 1; r < n; ++r)
        if (time[r] - time[r - 1] > std::max(5 * gap_med, 1.5 * step[r]))
            return Status::error(at_line(name, t, r) + "gap of " + fmt("%g", time[r] - time[r - 1]) +
                                 " s in the time column (typical step " + fmt("%g", gap_med) + " s)");
    if (first_repeat)
        return Status::error(at_line(name, t, first_repeat) + "time does not advance (" + fmt("%g", raw[first_repeat]) +
                             " repeated); the column is printed in steps of " + fmt("%g", step[first_repeat] / scale) +
                             " but no uniform clock explains it within half a step (largest difference " + fmt("%.3g", worst) +
                             " s): give the sample rate with --rate HZ");
    out.rate_hz = rate;
    out.start_s = time.front();
    bool uniform = true;
    for (size_t r = 1; r < n; ++r) uniform = uniform && std::fabs(time[r] - time[r - 1] - med) <= 0.25 * med;
    out.how = uniform ? "time column" : "time column, uneven: resampled";
    if (uniform) {
        out.report.push_back("sample rate: " + fmt("%.6g", rate) + " Hz (from the time column)");
    } else {
        out.resample = true;
        out.time = std::move(time);
        out.report.push_back("sample rate: " + fmt("%.6g", rate) + " Hz (time column, uneven: resampled to a uniform grid)");
    }
    return {};
}

}  // namespace pneuma::baker::clip_detail
