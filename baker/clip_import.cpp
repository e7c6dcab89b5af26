// Spirometer and respiration-belt import, as named stages over one shared state: the table and
// its columns, the clock, the signal kind, the zero-phase low-pass, then per signal either the
// spirometer path (inspiration sign, zero-flow offset, units, gas factors, integration) or the
// belt path (sign per belt, two belts combined), then breaths, residual drift, belt scaling,
// breath statistics and the chest share, and the trim to whole breaths with the source clock.
// Every estimate goes into the report and the metadata. Numbers and methods: PHYSIOLOGY.md
// ("Spirometer and belt recordings") and docs/recording.md.
#include <algorithm>
#include <cmath>
#include <numeric>

#include "clip_internal.hpp"

namespace pneuma::baker {
namespace {

using namespace clip_detail;

constexpr double kMinSeconds = 10.0;

// What the stages share.
struct Work {
    const Table& t;
    const ClipImportOptions& opt;
    const std::string& name;
    ImportedRecording& out;
    Columns col;
    Clock clock;
    size_t n = 0;
    std::vector<double> sig, abd;    // uniform samples of the signal and the abdomen belt
    SignalKind kind = SignalKind::automatic;
    SignalUnit unit = SignalUnit::automatic;
    std::vector<double> v, q;        // volume (L; belts: their units until scaled) and its flow
    std::vector<double> rc_n, ab_n;  // two belts, each normalised to its median breath
    Onsets on;

    Work(const Table& table, const ClipImportOptions& o, const std::string& n, ImportedRecording& r) : t(table), opt(o), name(n), out(r) {}
    bool belt() const { return kind == SignalKind::belt; }
    std::string label(int c) const {
        return t.names.empty() ? "column " + std::to_string(c + 1) : "'" + t.names[(size_t)c] + "'";
    }
    std::string span() const {
        return "lines " + std::to_string(t.lines.front()) + "-" + std::to_string(t.lines.back());
    }
    // A column's header cell and the file's comment lines: where devices state sign and gas.
    std::string words(int c) const {
        std::string s = t.names.empty() ? std::string() : t.names[(size_t)c];
        for (const std::string& l : t.comments) s += "\n" + l;
        return s;
    }
    std::vector<double> tidal(const std::vector<double>& x) const {
        std::vector<double> vt;
        for (size_t j = 0; j + 1 < on.inhale.size() && j < on.exhale.size(); ++j) vt.push_back(x[on.exhale[j]] - x[on.inhale[j]]);
        return vt;
    }
};

Status stage_clock(Work& w) {
    if (Status s = resolve_clock(w.t, w.col.time, w.opt, w.name, w.clock); !s) return s;
    w.sig = w.t.columns[(size_t)w.col.signal];
    if (w.col.abdomen >= 0) w.abd = w.t.columns[(size_t)w.col.abdomen];
    const double rate = w.clock.rate_hz;
    if (w.clock.resample) {
        const size_t n = (size_t)std::floor((w.clock.time.back() - w.clock.time.front()) * rate) + 1;
        w.sig = resample_uniform(w.clock.time, w.sig, rate, n);
        if (!w.abd.empty()) w.abd = resample_uniform(w.clock.time, w.abd, rate, n);
    }
    w.n = w.sig.size();
    w.out.rate_hz = rate;
    w.out.clock = w.clock.how;
    for (const std::string& l : w.clock.report) w.out.report.push_back(l);
    if ((double)(w.n - 1) / rate < kMinSeconds)
        return Status::error(w.name + ": too short: " + fmt("%.3g", (double)(w.n - 1) / rate) + " s of data (" + w.span() +
                             "); need at least 10 s");
    return {};
}

// Kind and unit: given, from the header, else from the signal itself (KindEvidence).
Status stage_kind(Work& w) {
    const bool header = !w.t.names.empty();
    const int scol = w.col.signal;
    w.unit = w.opt.unit;
    w.out.unit_how = "given";
    if (w.unit == SignalUnit::automatic && header) {
        w.unit = unit_from_name(w.t.names[(size_t)scol]);
        w.out.unit_how = "from the header";
    }
    w.kind = w.opt.kind;
    w.out.kind_how = "given";
    std::string how;
    if (w.kind == SignalKind::automatic) {
        w.out.kind_how = "from the header";
        if (w.col.abdomen >= 0) w.kind = SignalKind::belt, w.out.kind_how = "two belt columns";
        else if (is_flow_unit(w.unit)) w.kind = SignalKind::flow;
        else if (is_volume_unit(w.unit)) w.kind = SignalKind::volume;
        else if (w.unit == SignalUnit::arbitrary) w.kind = SignalKind::belt;
        else if (header) w.kind = kind_from_name(w.t.names[(size_t)scol]);
    }
    if (w.kind == SignalKind::automatic) {
        const KindEvidence e = detect_kind(w.sig, w.clock.rate_hz);
        if (e.kind == SignalKind::automatic)
            return Status::error(w.name + ": cannot tell whether " + w.label(scol) + " is a flow, a volume or a belt: " + e.how +
                                 "; the evidence is split: pass --signal flow|volume|belt");
        w.kind = e.kind;
        w.out.kind_how = "detected from the signal";
        w.out.kind_evidence[0] = e.crossing, w.out.kind_evidence[1] = e.balance, w.out.kind_evidence[2] = e.pause_mid;
        how = ": " + e.how;
    }
    if (w.col.abdomen >= 0 && !w.belt()) return Status::error(w.name + ": a second (abdomen) column needs --signal belt");
    if (w.belt()) w.unit = SignalUnit::arbitrary, w.out.unit_how = "belt";
    if (w.kind == SignalKind::flow && (is_volume_unit(w.unit) || w.unit == SignalUnit::arbitrary))
        return Status::error(w.name + ": unit " + unit_name(w.unit) + " is not a flow unit (L/s, L/min, mL/s)");
    if (w.kind == SignalKind::volume && (is_flow_unit(w.unit) || w.unit == SignalUnit::arbitrary))
        return Status::error(w.name + ": unit " + unit_name(w.unit) + " is not a volume unit (L, mL)");
    ImportedRecording& o = w.out;
    o.kind = w.kind == SignalKind::flow ? "flow" : w.kind == SignalKind::volume ? "volume" : (w.col.abdomen >= 0 ? "two belts" : "belt");
    o.columns = (w.col.time >= 0 ? "time " + w.label(w.col.time) + ", " : std::string()) + "signal " + w.label(scol) +
                (w.col.abdomen >= 0 ? ", abdomen " + w.label(w.col.abdomen) : std::string());
    o.report.insert(o.report.begin(), "signal: " + o.kind + " (" + o.columns + "; " + o.kind_how + how + ")");
    return {};
}

void stage_lowpass(Work& w) {
    double fc = w.opt.lowpass_hz > 0 ? w.opt.lowpass_hz : (w.belt() ? 2.0 : 12.0);
    fc = std::min(fc, 0.4 * w.clock.rate_hz);
    w.out.lowpass_hz = fc;
    w.sig = lowpass_zero_phase(w.sig, fc, w.clock.rate_hz);
    if (!w.abd.empty()) w.abd = lowpass_zero_phase(w.abd, fc, w.clock.rate_hz);
}

// The inspiration sign of a volume-like curve (rising = +): the option, the header's words, or
// physiology (SignEvidence), in that order; `what` prefixes the report line.
int decide_sign(Work& w, const std::vector<double>& vol, int column, const std::string& what) {
    const SignEvidence ev = detect_sign(vol, w.clock.rate_hz, w.opt);
    int sign = w.opt.inspiration_sign;
    std::string how, by, said;
    double confidence = 1;
    const int worded = sign_from_words(w.words(column), said);
    const std::string physiology = "physiology, as recorded: " + ev.how;
    if (sign != 0) {
        how = "given; " + physiology;
        by = "option";
    } else if (worded != 0) {
        sign = worded;
        how = "from the header: '" + said + "'";
        by = "header";
        if (ev.sign == -worded && ev.confidence >= 0.5)
            w.out.report.push_back("warning: " + what + "the header says inspiration is " + (worded > 0 ? "positive" : "negative") +
                                   " but the breathing says the opposite (confidence " + fmt("%.2f", ev.confidence) +
                                   "); kept the header; pass --inspiration to decide");
    } else if (ev.sign != 0) {
        sign = ev.sign;
        confidence = ev.confidence;
        const double votes[3] = {ev.ie_vote, ev.pause_vote, ev.shape_vote};
        const char* names[3] = {"I:E", "pause at the volume minimum", "flow shape"};
        for (int k = 0; k < 3; ++k)
            if (votes[k] * sign >= 0.2) by += (by.empty() ? "" : ", ") + std::string(names[k]);
        how = "confidence " + fmt("%.2f", confidence) + ", decided by " + by + "; " + physiology;
    } else {
        sign = 1;
        confidence = 0;
        by = "none";
        how = "undecided (" + physiology + "): assumed positive; pass --inspiration negative if wrong";
    }
    w.out.report.push_back(what + "inspiration: " + (sign > 0 ? "positive" : "negative") + " (" + how + ")");
    if (what.empty()) {
        w.out.inspiration = sign > 0 ? "positive" : "negative";
        w.out.inspiration_how = how;
        w.out.inspiration_decided_by = by;
        w.out.inspiration_confidence = confidence;
        w.out.inspiration_votes[0] = ev.ie_vote, w.out.inspiration_votes[1] = ev.pause_vote, w.out.inspiration_votes[2] = ev.shape_vote;
    }
    return sign;
}

// The zero-flow offset, read at the end-expiratory pauses (ZeroOffset). `f` is the oriented
// flow in the file's units less the provisional zero z0, corrected in place.
void remove_zero_offset(Work& w, std::vector<double>& f, double z0, int sign, const std::vector<double>& m) {
    const double rate = w.clock.rate_hz;
    const Onsets on = detect_breaths(integrate(f, rate), f, rate, w.opt.hysteresis, w.opt.min_phase_s, w.opt.min_depth);
    const ZeroOffset total = estimate_zero_offset(f, rate, on);
    if (total.measured)
        for (size_t i = 0; i < f.size(); ++i) f[i] -= total.at((double)i / rate);
    ImportedRecording& o = w.out;
    if (total.measured) {
        o.zero_offset = z0 + sign * total.at_start, o.zero_offset_end = z0 + sign * total.at_end;  // file units for now
        o.offset_pauses = total.pauses;
        o.offset_source = "end-expiratory pauses";
        o.offset_how = "the level where the flat end-expiratory pauses of " + std::to_string(total.pauses) + " of " +
                       std::to_string(total.candidates) + " breaths agree: at the volume minimum the true flow is zero" +
                       (o.zero_offset_end != o.zero_offset ? "; a line through them over time (a drifting zero)" : "; constant");
    } else {
        for (size_t i = 0; i < f.size(); ++i) f[i] = sign * m[i];
        o.zero_offset = o.zero_offset_end = 0;
        o.offset_source = "device zero";
        o.offset_how = "no flat end-expiratory pause to read it from: the device's zero is kept (a constant remainder goes with the drift line)";
    }
}

// Units of a spirometer signal: given, from the header, or the one that makes the median
// breath a plausible 0.6 L.
void choose_units(Work& w, const std::vector<double>& f) {
    if (w.unit != SignalUnit::automatic) return;
    const double rate = w.clock.rate_hz;
    const std::vector<double> vol = integrate(f, rate);
    const Onsets on = detect_breaths(vol, f, rate, w.opt.hysteresis, w.opt.min_phase_s, w.opt.min_depth);
    std::vector<double> vt;
    for (size_t j = 0; j < on.exhale.size(); ++j) vt.push_back(vol[on.exhale[j]] - vol[on.inhale[j]]);
    const double raw = median(vt);
    const SignalUnit flows[] = {SignalUnit::litres_per_second, SignalUnit::litres_per_minute, SignalUnit::millilitres_per_second};
    const SignalUnit vols[] = {SignalUnit::litres, SignalUnit::millilitres};
    double best = 1e30;
    std::string others;
    auto consider = [&](SignalUnit u) {
        const double litres = raw * unit_to_si(u);
        const double d = std::fabs(std::log(std::max(litres, 1e-12) / 0.6));
        others += std::string(others.empty() ? "" : ", ") + fmt("%.3g L", litres) + " in " + unit_name(u);
        if (d < best) best = d, w.unit = u;
    };
    if (w.kind == SignalKind::flow)
        for (SignalUnit u : flows) consider(u);
    else
        for (SignalUnit u : vols) consider(u);
    w.out.unit_how = "detected from the median tidal volume: " + others + "; closest to a plausible 0.6 L";
}

// `--drift gas`: the factor on expired flow that keeps the end-expiratory levels I_j + g X_j
// level (least squares), clamped to 0.75..1.33 with a warning.
double fitted_expired_ratio(Work& w, const std::vector<double>& f, const Onsets& on) {
    const double rate = w.clock.rate_hz;
    std::vector<double> ins(w.n), exs(w.n);
    for (size_t i = 0; i < w.n; ++i) ins[i] = std::max(f[i], 0.0), exs[i] = std::min(f[i], 0.0);
    const std::vector<double> I = integrate(ins, rate), X = integrate(exs, rate);
    std::vector<double> Ij, Xj;
    for (size_t i : on.inhale) Ij.push_back(I[i]), Xj.push_back(X[i]);
    const double mi = std::accumulate(Ij.begin(), Ij.end(), 0.0) / (double)std::max<size_t>(1, Ij.size());
    const double mx = std::accumulate(Xj.begin(), Xj.end(), 0.0) / (double)std::max<size_t>(1, Xj.size());
    double cov = 0, var = 0;
    for (size_t j = 0; j < Ij.size(); ++j) cov += (Ij[j] - mi) * (Xj[j] - mx), var += (Xj[j] - mx) * (Xj[j] - mx);
    double g = var > 0 ? -cov / var : 1.0;
    if (!(g > 0.75 && g < 1.33)) {
        w.out.report.push_back("warning: inspired/expired ratio " + fmt("%.3g", g) + " is far from 1 (leak?); clamped to 0.75..1.33");
        g = std::clamp(g, 0.75, 1.33);
    }
    return g;
}

// Gas factors (measured -> BTPS) from the option, the header, or physics with the recording's
// own balance choosing "ambient" or "already BTPS"; `--drift gas` fits the ratio instead.
Status apply_gas(Work& w, std::vector<double>& f) {
    using Gas = ClipImportOptions::Gas;
    const ClipImportOptions& opt = w.opt;
    ImportedRecording& o = w.out;
    const double rate = w.clock.rate_hz;
    const Onsets on = detect_breaths(integrate(f, rate), f, rate, opt.hysteresis, opt.min_phase_s, opt.min_depth);
    double ratio = 0, iqr = 0;
    size_t nb = 0;
    gas_balance(f, rate, on, ratio, iqr, nb);
    o.gas_balance = ratio;
    const bool zero_read = o.offset_source == "end-expiratory pauses";
    const std::string balance = "the recording's expired/inspired volume " + fmt("%.3f", ratio) + " per breath (median of " +
                                std::to_string(nb) + ", IQR " + fmt("%.3f", iqr) +
                                (zero_read ? ", after the zero offset)" : "; the zero could not be read, so any offset is in it)");
    if (!(opt.room_humidity >= 0 && opt.room_humidity <= 1) || !(opt.pressure_mmhg > 400 && opt.pressure_mmhg < 1100) ||
        !(opt.room_temperature_c > -20 && opt.room_temperature_c < 50) || !(opt.expired_temperature_c > 20 && opt.expired_temperature_c < 42))
        return Status::error(w.name + ": room conditions out of range: temperature -20..50 C, humidity 0..1, pressure 400..1100 mmHg, "
                                      "expired gas 20..42 C");
    const double amb_i = btps_factor(opt.room_temperature_c, opt.pressure_mmhg, opt.room_humidity);
    const double amb_e = btps_factor(opt.expired_temperature_c, opt.pressure_mmhg, 1.0);
    const std::string physics = fmt("%.3f", amb_i / amb_e) + " of room air at " + fmt("%g", opt.room_temperature_c) + " C, " +
                                fmt("%g", 100 * opt.room_humidity) + " % RH, " + fmt("%g", opt.pressure_mmhg) +
                                " mmHg inspired and gas at " + fmt("%g", opt.expired_temperature_c) + " C, saturated, expired";
    Gas mode = opt.gas;
    double factor = opt.inspired_gas_factor;
    std::string said, how;
    if (opt.drift == DriftMethod::gas_factor) {
        const double g = fitted_expired_ratio(w, f, on);
        o.gas_inspired = 1, o.gas_expired = g, o.gas_mode = "fitted", o.gas_source = "fitted";
        how = "fitted to the end-expiratory levels (--drift gas); inspired gas taken as measured" +
              std::string(opt.gas != Gas::automatic ? " (--btps is not used with --drift gas)" : "") + "; " + balance;
    } else {
        o.gas_source = "given";
        if (mode == Gas::automatic && gas_from_words(w.words(w.col.signal), mode, factor, said))
            how = "from the header: '" + said + "'", o.gas_source = "header";
        if (mode == Gas::automatic) {
            o.gas_source = "balance";
            const double d_btps = std::fabs(std::log(ratio)), d_amb = std::fabs(std::log(ratio * amb_e / amb_i));
            mode = d_btps <= d_amb ? Gas::btps : Gas::ambient;
            how = balance + " is nearer the " + (mode == Gas::btps ? "1.000 of a device that reports BTPS than the " + physics
                                                                   : physics + " than the 1.000 of a device that reports BTPS");
            if (!zero_read)
                o.report.push_back("warning: no end-expiratory pauses to read the zero from: the gas balance cannot tell a zero "
                                   "offset from a gas factor; pass --btps device|ambient|FACTOR if you know the device");
            else if (std::min(d_btps, d_amb) > 0.04)
                o.report.push_back("warning: the expired/inspired balance " + fmt("%.3f", ratio) +
                                   " is far from both (a leak, a zero offset the pauses did not show, or a real change of the "
                                   "end-expiratory level); pass --btps device|ambient|FACTOR if you know the device");
        } else if (how.empty()) {
            how = "given";
        }
        if (mode == Gas::ambient) o.gas_inspired = amb_i, o.gas_expired = amb_e, o.gas_mode = "ambient";
        if (mode == Gas::btps) o.gas_inspired = 1, o.gas_expired = 1, o.gas_mode = "btps";
        if (mode == Gas::factor) {
            if (!(factor > 0.5 && factor < 1.5)) return Status::error(w.name + ": gas factor " + fmt("%g", factor) + " is outside 0.5..1.5");
            o.gas_inspired = factor, o.gas_expired = 1, o.gas_mode = "factor";
        }
        if (mode == Gas::ambient)
            how += "; inspired: room air at " + fmt("%g", opt.room_temperature_c) + " C, " + fmt("%g", 100 * opt.room_humidity) +
                   " % RH, " + fmt("%g", opt.pressure_mmhg) + " mmHg, warmed to 37 C and saturated in the lungs, x (310.15 / (273.15 + T)) "
                   "(Pb - RH PH2O(T)) / (Pb - PH2O(37 C)); expired: gas at " + fmt("%g", opt.expired_temperature_c) + " C, saturated";
        if (o.gas_mode != "fitted" && how.find("expired/inspired") == std::string::npos) how += "; " + balance;
    }
    o.gas_how = how;
    for (double& x : f) x *= x > 0 ? o.gas_inspired : o.gas_expired;
    o.report.push_back("gas: inspired x " + fmt("%.4f", o.gas_inspired) + ", expired x " + fmt("%.4f", o.gas_expired) + " (" +
                       o.gas_mode + ": " + how + ")");
    return {};
}

// Spirometer (flow, or volume through its derivative): sign, zero offset, units, gas, volume.
Status stage_spirometer(Work& w) {
    const double rate = w.clock.rate_hz;
    const std::vector<double> m = w.kind == SignalKind::flow ? w.sig : derivative(w.sig, rate);
    const double z0 = median(m);  // a provisional zero, refined at the pauses
    std::vector<double> f(w.n);
    for (size_t i = 0; i < w.n; ++i) f[i] = m[i] - z0;
    const int sign = decide_sign(w, integrate(f, rate), w.col.signal, "");
    for (double& x : f) x *= sign;
    remove_zero_offset(w, f, z0, sign, m);
    choose_units(w, f);
    const double k = unit_to_si(w.unit);
    for (double& x : f) x *= k;
    ImportedRecording& o = w.out;
    o.zero_offset *= k, o.zero_offset_end *= k;
    o.unit = unit_name(w.unit);
    o.report.push_back("units: " + o.unit + " (" + o.unit_how + ")");
    const char* per = w.kind == SignalKind::flow ? " L/s" : " L/s (the volume's drift rate)";
    o.report.push_back("zero offset: " + fmt("%+.4f", o.zero_offset) + per +
                       (o.zero_offset_end != o.zero_offset ? " at the start, " + fmt("%+.4f", o.zero_offset_end) + " L/s at the end" : "") +
                       " (" + o.offset_how + "), removed");
    if (Status s = apply_gas(w, f); !s) return s;
    w.q = std::move(f);
    w.v = integrate(w.q, rate);
    return {};
}

// Belts: the sign of each, then two belts normalised and combined belt_ratio : 1.
Status stage_belts(Work& w) {
    const double rate = w.clock.rate_hz;
    const bool two = w.col.abdomen >= 0;
    const int s1 = decide_sign(w, w.sig, w.col.signal, two ? "rib cage belt " : "");
    for (double& x : w.sig) x *= s1;
    w.out.unit = unit_name(w.unit);
    w.out.report.push_back("units: " + w.out.unit + " (" + w.out.unit_how + ")");
    if (!two) {
        w.v = w.sig;
        w.q = derivative(w.v, rate);
        return {};
    }
    const int s2 = decide_sign(w, w.abd, w.col.abdomen, "abdomen belt ");
    for (double& x : w.abd) x *= s2;
    w.out.inspiration = "per belt";
    w.out.inspiration_how = "see report";
    w.out.inspiration_decided_by = "per belt";
    auto depth = [&](const std::vector<double>& x) {
        const Onsets o = detect_breaths(x, derivative(x, rate), rate, w.opt.hysteresis, w.opt.min_phase_s, w.opt.min_depth);
        std::vector<double> vt;
        for (size_t j = 0; j < o.exhale.size(); ++j) vt.push_back(x[o.exhale[j]] - x[o.inhale[j]]);
        return vt.empty() ? 0.0 : median(vt);
    };
    const double drc = depth(w.sig), dab = depth(w.abd);
    if (!(drc > 0) || !(dab > 0)) return Status::error(w.name + ": no breaths found in one of the two belts");
    w.rc_n = w.sig, w.ab_n = w.abd;
    for (double& x : w.rc_n) x /= drc;
    for (double& x : w.ab_n) x /= dab;
    w.v.resize(w.n);
    const double r = w.opt.belt_ratio;
    for (size_t i = 0; i < w.n; ++i) w.v[i] = (r * w.rc_n[i] + w.ab_n[i]) / (r + 1.0);
    w.q = derivative(w.v, rate);
    return {};
}

Status stage_breaths(Work& w) {
    w.on = detect_breaths(w.v, w.q, w.clock.rate_hz, w.opt.hysteresis, w.opt.min_phase_s, w.opt.min_depth);
    if (w.on.inhale.size() < 3)
        return Status::error(w.name + ": too short: " + std::to_string(w.on.inhale.size() ? w.on.inhale.size() - 1 : 0) +
                             " complete breaths detected in " + w.span() + "; need at least 2");
    w.out.report.push_back("low-pass: " + fmt("%g", w.out.lowpass_hz) + " Hz, zero phase (2nd-order Butterworth, forward and backward)");
    return {};
}

// The piecewise-linear curve through the end-expiratory levels (flat before the first and after the last).
std::vector<double> end_expiratory_baseline(const std::vector<double>& v, const std::vector<size_t>& minima) {
    std::vector<double> base(v.size());
    for (size_t i = 0; i < v.size(); ++i) base[i] = v[i <= minima.front() ? minima.front() : minima.back()];
    for (size_t j = 0; j + 1 < minima.size(); ++j) {
        const size_t a = minima[j], b = minima[j + 1];
        for (size_t i = a; i <= b; ++i) base[i] = v[a] + (v[b] - v[a]) * (double)(i - a) / (double)std::max<size_t>(1, b - a);
    }
    return base;
}

// What drift the zero offset and the gas factors left; then v = 0 at the median end-expiratory level.
Status stage_drift(Work& w) {
    const double rate = w.clock.rate_hz;
    DriftMethod d = w.opt.drift;
    if (d == DriftMethod::automatic) d = w.belt() ? DriftMethod::slow : DriftMethod::line;
    if (d == DriftMethod::gas_factor && w.belt())
        return Status::error(w.name + ": the gas-factor drift correction needs a spirometer flow or volume, not a belt");
    std::vector<double> tt, lv;
    auto levels = [&]() {
        tt.clear(), lv.clear();
        for (size_t i : w.on.inhale) tt.push_back((double)i / rate), lv.push_back(w.v[i]);
    };
    levels();
    ImportedRecording& o = w.out;
    o.drift_before_l_per_min = slope(tt, lv) * 60.0;
    const std::string unit = w.belt() ? " belt units/min" : " L/min";
    o.report.push_back("drift before correction: " + fmt("%.4g", o.drift_before_l_per_min) + unit + " (end-expiratory levels)");
    std::string how;
    if (d == DriftMethod::line || d == DriftMethod::gas_factor) {
        const double b = slope(tt, lv);
        double c = 0;
        for (size_t j = 0; j < tt.size(); ++j) c += lv[j] - b * tt[j];
        c /= (double)tt.size();
        for (size_t i = 0; i < w.n; ++i) w.v[i] -= c + b * (double)i / rate;
        o.drift = d == DriftMethod::line ? "line" : "gas_factor";
        how = "a straight line through the end-expiratory levels, subtracted (breath-to-breath changes of the level are kept)";
    } else if (d == DriftMethod::slow) {
        const std::vector<double> base = lowpass_zero_phase(end_expiratory_baseline(w.v, w.on.inhale), 1.0 / 120.0, rate);
        for (size_t i = 0; i < w.n; ++i) w.v[i] -= base[i];
        o.drift = "slow";
        how = "the end-expiratory levels low-passed at 1/120 Hz, subtracted (changes faster than 2 minutes are kept)";
    } else if (d == DriftMethod::baseline) {
        const std::vector<double> base = end_expiratory_baseline(w.v, w.on.inhale);
        for (size_t i = 0; i < w.n; ++i) w.v[i] -= base[i];
        o.drift = "baseline";
        how = "end-expiratory baseline (piecewise linear through every inhale onset)";
    } else {
        o.drift = "none";
        how = "not corrected";
    }
    o.report.push_back("drift: " + how);
    levels();
    const double z = median(lv);
    for (double& x : w.v) x -= z;
    for (double& x : lv) x -= z;
    o.residual_drift_l_per_min = slope(tt, lv) * 60.0;
    return {};
}

Status stage_scale_belt(Work& w) {
    if (!w.belt()) return {};
    const double raw = median(w.tidal(w.v));
    if (!(raw > 0)) return Status::error(w.name + ": the belt signal shows no breaths");
    if (!(w.opt.belt_tidal_volume_l > 0.f && w.opt.belt_tidal_volume_l < 6.f))
        return Status::error(w.name + ": belt tidal volume must be in (0, 6) L");
    const double k = w.opt.belt_tidal_volume_l / raw;
    for (double& x : w.v) x *= k;
    w.out.residual_drift_l_per_min *= k;
    w.out.report.push_back("belt scaled to a median tidal volume of " + fmt("%g", w.opt.belt_tidal_volume_l) + " L");
    return {};
}

void stage_breath_stats(Work& w) {
    ImportedRecording& o = w.out;
    if (o.drift != "none") o.report.push_back("residual drift: " + fmt("%.4g", o.residual_drift_l_per_min) + " L/min");
    const std::vector<double> vt = w.tidal(w.v);
    const double med_vt = median(vt);
    const double rate = w.clock.rate_hz;
    for (size_t j = 0; j + 1 < w.on.inhale.size() && j < w.on.exhale.size(); ++j) {
        DetectedBreath b;
        b.inhale_s = (double)w.on.inhale[j] / rate;
        b.exhale_s = (double)w.on.exhale[j] / rate;
        b.end_s = (double)w.on.inhale[j + 1] / rate;
        b.tidal_volume_l = vt[j];
        b.sigh = vt[j] > w.opt.sigh_factor * med_vt;
        o.breaths.push_back(b);
    }
    const double span = (double)(w.on.inhale.back() - w.on.inhale.front()) / rate;
    o.breath_rate_bpm = 60.0 * (double)(w.on.inhale.size() - 1) / span;
    o.tidal_volume_l = med_vt;
    // What a physiologist would question before using the take.
    if (o.breath_rate_bpm < 3 || o.breath_rate_bpm > 60)
        o.report.push_back("warning: a breathing rate of " + fmt("%.1f", o.breath_rate_bpm) +
                           " /min is outside 3-60 /min: check the time column or --rate, and --hysteresis");
    if (!w.belt() && (med_vt < 0.1 || med_vt > 4.0))
        o.report.push_back("warning: a median tidal volume of " + fmt("%.3f", med_vt) +
                           " L is outside 0.1-4 L: check --units and --signal");
}

// Two belts: the chest share per breath, interpolated between breath midpoints.
void stage_share(Work& w) {
    if (w.col.abdomen < 0) return;
    const double r = w.opt.belt_ratio;
    const Onsets& on = w.on;
    std::vector<double> tm, sh;
    for (size_t j = 0; j + 1 < on.inhale.size() && j < on.exhale.size(); ++j) {
        const double erc = r * (w.rc_n[on.exhale[j]] - w.rc_n[on.inhale[j]]), eab = w.ab_n[on.exhale[j]] - w.ab_n[on.inhale[j]];
        const double tot = erc + eab;
        tm.push_back(0.5 * (double)(on.inhale[j] + on.inhale[j + 1]));
        sh.push_back(tot > 1e-9 ? std::clamp(erc / tot, 0.0, 1.0) : r / (r + 1.0));
    }
    std::vector<double>& share = w.out.share;
    share.resize(w.n);
    for (size_t i = 0; i < w.n; ++i) {
        const double x = (double)i;
        if (x <= tm.front()) share[i] = sh.front();
        else if (x >= tm.back()) share[i] = sh.back();
        else {
            const size_t j = (size_t)(std::upper_bound(tm.begin(), tm.end(), x) - tm.begin()) - 1;
            share[i] = sh[j] + (sh[j + 1] - sh[j]) * (x - tm[j]) / (tm[j + 1] - tm[j]);
        }
    }
    w.out.report.push_back("chest share from the two belts (rib cage : abdomen weight " + fmt("%g", r) +
                           " : 1 after normalising each): mean " +
                           fmt("%.3f", std::accumulate(sh.begin(), sh.end(), 0.0) / (double)sh.size()));
}

// Trim to whole breaths so the clip loops, keeping where it starts on the source's clock.
void stage_trim(Work& w) {
    ImportedRecording& o = w.out;
    const double rate = w.clock.rate_hz;
    size_t a = 0, b = w.n - 1;
    if (w.opt.trim_to_breaths) {
        a = w.on.inhale.front();
        b = w.on.inhale.back();
        o.trimmed = true;
    }
    o.trim_start_s = (double)a / rate;
    o.trim_end_s = (double)b / rate;
    o.source_start_s = w.clock.start_s + o.trim_start_s;
    std::vector<double> vv(w.v.begin() + (ptrdiff_t)a, w.v.begin() + (ptrdiff_t)b + 1);
    if (o.trimmed) {
        o.loop_mismatch_l = vv.back() - vv.front();
        const double len = (double)(vv.size() - 1);
        for (size_t i = 0; i < vv.size(); ++i) vv[i] -= o.loop_mismatch_l * (double)i / len;
        o.report.push_back("trimmed to whole breaths: " + fmt("%.3f", o.trim_start_s) + " s to " + fmt("%.3f", o.trim_end_s) +
                           " s (loop mismatch " + fmt("%.4f", o.loop_mismatch_l) + " L spread over the clip)");
    }
    o.report.push_back("source clock: the clip's t = 0 is " + fmt("%.6g", o.source_start_s) +
                       " s on the recording's clock (stored as source_start_s)");
    if (!o.share.empty()) o.share = std::vector<double>(o.share.begin() + (ptrdiff_t)a, o.share.begin() + (ptrdiff_t)b + 1);
    o.volume_l = std::move(vv);
    const double dur = (double)(o.volume_l.size() - 1) / rate;
    for (DetectedBreath& br : o.breaths) br.inhale_s -= o.trim_start_s, br.exhale_s -= o.trim_start_s, br.end_s -= o.trim_start_s;
    auto add_event = [&](double time, uint32_t k) {
        if (time < 0 || time >= dur) return;
        o.events.push_back(pn_clip_event{(float)time, k});
    };
    for (const DetectedBreath& br : o.breaths) {
        add_event(br.inhale_s, PN_EVENT_INHALE);
        if (br.sigh) add_event(br.inhale_s, PN_EVENT_SIGH);
        add_event(br.exhale_s, PN_EVENT_EXHALE);
    }
    std::stable_sort(o.events.begin(), o.events.end(), [](const pn_clip_event& x, const pn_clip_event& y) { return x.time_s < y.time_s; });
    o.rest_level_l = std::accumulate(o.volume_l.begin(), o.volume_l.end(), 0.0) / (double)o.volume_l.size();
    size_t sighs = 0;
    for (const DetectedBreath& br : o.breaths) sighs += br.sigh;
    o.report.push_back("breaths: " + std::to_string(o.breaths.size()) + " (" + std::to_string(sighs) + " sighs), rate " +
                       fmt("%.2f", o.breath_rate_bpm) + " /min, median tidal volume " + fmt("%.3f", o.tidal_volume_l) + " L");
}

}  // namespace



Status import_recording(std::string_view text, const std::string& name, const ClipImportOptions& opt, ImportedRecording& out) {
    out = ImportedRecording{};
    Table t;
    if (Status s = parse_table(text, name, t); !s) return s;
    Work w(t, opt, name, out);
    if (Status s = choose_columns(t, opt, name, w.col); !s) return s;
    if (Status s = stage_clock(w); !s) return s;
    if (Status s = stage_kind(w); !s) return s;
    if (t.decimal == ',')
        out.report.push_back(std::string("decimal commas read (") + (t.delimiter == '\t' ? "TAB" : t.delimiter == ';' ? "';'" : "blanks") +
                             " between cells)");
    stage_lowpass(w);
    if (Status s = w.belt() ? stage_belts(w) : stage_spirometer(w); !s) return s;
    if (Status s = stage_breaths(w); !s) return s;
    if (Status s = stage_drift(w); !s) return s;
    if (Status s = stage_scale_belt(w); !s) return s;
    stage_breath_stats(w);
    stage_share(w);
    stage_trim(w);
    return {};
}

}  // namespace pneuma::baker
