// Calibration (docs/characters.md): on the measurement surface, at s knots over the union of
// the model's s range and the control range and at calibration_v_knots volumes over the union
// of both v ranges, the weights w = lambda v dw/dv + mu d (d the direction that changes the
// chest share at constant volume) are solved by Newton on the exact enclosed volumes so that
// the volume change is v and the chest share s. The result is stored as a CUBIC_S_LINEAR_V
// table when that holds the volume within linear_table_tolerance, else as a BICUBIC table.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "context.hpp"

namespace pneuma::baker::bake {

namespace {

// The directions the calibration moves along, from the bases' linear responses.
struct Directions {
    std::vector<double> gV, gC;  // volume and chest response per basis at unit weight
    std::vector<double> vol;     // weights of unit volume change along the volume gradient
    std::vector<double> chest;   // changes the chest volume at constant total volume
    bool chest_control = false;
};

Directions directions(const MeasureSurface& s, uint32_t M) {
    Directions d;
    linear_response(s, d.gV, d.gC);
    double vv = 0, cv = 0;
    for (uint32_t m = 0; m < M; ++m) vv += d.gV[m] * d.gV[m], cv += d.gC[m] * d.gV[m];
    d.vol.resize(M), d.chest.resize(M);
    double dn = 0;
    for (uint32_t m = 0; m < M; ++m) {
        d.chest[m] = d.gC[m] - (vv > 0 ? cv / vv : 0) * d.gV[m];
        d.vol[m] = vv > 0 ? d.gV[m] / vv : 0;
        dn += d.chest[m] * d.chest[m];
    }
    d.chest_control = M >= 2 && dn > 1e-12 * std::max(1.0, vv);
    return d;
}

// Newton on (p0, p1) for dV = v and, with `chest`, dChest = s dTorso, where w = p0 a + p1 d
// (numeric Jacobian). Returns whether it converged to a sane point.
bool newton(const MeasureSurface& S, const std::vector<double>& a, const std::vector<double>& d, bool chest, double s, double v,
            std::vector<float>& tmp, double p[2], double f[2]) {
    const size_t M = a.size();
    auto make = [&](const double q[2]) {
        std::vector<double> w(M);
        for (size_t m = 0; m < M; ++m) w[m] = q[0] * a[m] + q[1] * d[m];
        return w;
    };
    auto F = [&](const double q[2], double out[2]) {
        const Measure r = measure_weights(S, make(q), tmp);
        out[0] = r.dv - v;
        out[1] = chest ? r.chest - s * r.torso : 0.0;  // chest share s (template_mesh.hpp)
    };
    F(p, f);
    const double tol = 1e-6 * std::max(1.0, std::fabs(v));
    for (int it = 0; it < 30; ++it) {
        if (std::fabs(f[0]) < tol && std::fabs(f[1]) < tol) break;
        const double h0 = 1e-4 * std::max(1.0, std::fabs(p[0])), h1 = 1e-4 * std::max(1.0, std::fabs(p[1]));
        double q[2] = {p[0] + h0, p[1]}, fa[2], fb[2];
        F(q, fa);
        q[0] = p[0], q[1] = p[1] + h1;
        F(q, fb);
        const double J00 = (fa[0] - f[0]) / h0, J10 = (fa[1] - f[1]) / h0, J01 = (fb[0] - f[0]) / h1, J11 = (fb[1] - f[1]) / h1;
        const double det = J00 * J11 - J01 * J10;
        double dp0, dp1;
        if (chest && std::fabs(det) > 1e-12) {
            dp0 = (-f[0] * J11 + f[1] * J01) / det;
            dp1 = (-J00 * f[1] + J10 * f[0]) / det;
        } else if (std::fabs(J00) > 1e-12) {
            dp0 = -f[0] / J00, dp1 = 0;
        } else {
            return false;
        }
        // Damped: halve the step until the residual shrinks (large deformations are nonlinear).
        const double norm = std::hypot(f[0], f[1]);
        double step = 1, np[2] = {p[0], p[1]}, nf[2] = {f[0], f[1]};
        for (int k = 0; k < 8; ++k, step *= 0.5) {
            np[0] = p[0] + step * dp0, np[1] = p[1] + step * dp1;
            if (!std::isfinite(np[0]) || !std::isfinite(np[1]) || std::fabs(np[0]) > 1e4 || std::fabs(np[1]) > 1e4) continue;
            F(np, nf);
            if (std::hypot(nf[0], nf[1]) < norm) break;
        }
        if (!std::isfinite(np[0]) || !std::isfinite(np[1]) || std::fabs(np[0]) > 1e4 || std::fabs(np[1]) > 1e4) return false;
        p[0] = np[0], p[1] = np[1], f[0] = nf[0], f[1] = nf[1];
    }
    return std::fabs(f[0]) < 1e-3 * std::max(1.0, std::fabs(v)) && std::fabs(f[1]) < 1e-3 * std::max(1.0, std::fabs(v));
}

// The model's direction in v at breathing type s, dw/dv = (w(s, v_max) - w(s, v_min)) over the v
// range, s clamped to the table's range. The character is the rest shape: the deltas vanish at
// v = 0, and the model's intercept w(s, 0) (the mean shape of the type's trials relative to their
// subjects' means) is left out: scaling the full w would put a pole where the intercept's volume
// cancels v dw/dv, with weights in the hundreds and metre-sized deltas.
std::vector<double> model_slope(const BreathingModelView& m, double s) {
    const size_t M = m.basis_count;
    std::vector<double> a(M), b(M), d(M);
    model_view_weights(m, s, m.v_min, a.data());
    model_view_weights(m, s, m.v_max, b.data());
    for (size_t i = 0; i < M; ++i) d[i] = (b[i] - a[i]) / (m.v_max - m.v_min);
    return d;
}

// Calibrated weights at (s, v): w = p0 a + p1 d (a = the model's direction w0, or the volume
// direction where w0 barely changes the volume; d changes the chest share at constant volume). Where volume and
// share cannot both be held (a mesh too coarse to tell chest from stomach motion), the volume
// alone is, along a; `share_held` says which.
std::vector<double> calibrate_point(const MeasureSurface& S, const std::vector<double>& w0, const Directions& dir, double s, double v,
                                    std::vector<float>& tmp, double* err, bool* share_held) {
    const size_t M = w0.size();
    // The model's direction, unless it barely changes the volume on this character (more than
    // 20 times its weights needed: a mesh whose few moving vertices cancel each other's volume):
    // then the steepest volume direction.
    double gv0 = 0;
    for (size_t m = 0; m < M; ++m) gv0 += dir.gV[m] * w0[m];
    const bool own = std::fabs(gv0) >= 0.05 * std::fabs(v) && std::fabs(gv0) > 1e-12;
    const std::vector<double>& a = own ? w0 : dir.vol;
    const double p0 = own ? 1.0 : v;
    *share_held = dir.chest_control;
    if (v == 0) {
        *err = 0;
        return std::vector<double>(M, 0.0);
    }
    double p[2] = {p0, 0.0}, f[2];
    bool ok = dir.chest_control && newton(S, a, dir.chest, true, s, v, tmp, p, f);
    if (!ok) {
        *share_held = false;
        p[0] = p0, p[1] = 0.0;
        if (!newton(S, a, dir.chest, false, s, v, tmp, p, f)) p[0] = p0, p[1] = 0.0, f[0] = INFINITY;
    }
    *err = std::fabs(f[0]);
    std::vector<double> w(M);
    for (size_t m = 0; m < M; ++m) w[m] = p[0] * a[m] + p[1] * dir.chest[m];
    return w;
}

// The asset's control range: the model's table range and the control range together (a learned
// table spans only its training trials' types and volumes; the runtime clamps to the asset's
// range, so a narrower table would cap the volume change and the chest share). Knots at least
// as dense as the model's.
void control_range(Context& cx) {
    const BreathingModelView& m = cx.model;
    RawBaked& raw = cx.out.raw;
    raw.s_min = std::min(m.s_min, cx.o.control_s_min), raw.s_max = std::max(m.s_max, cx.o.control_s_max);
    raw.v_min = std::min(m.v_min, cx.o.control_v_min), raw.v_max = std::max(m.v_max, cx.o.control_v_max);
    if (raw.s_min < m.s_min || raw.s_max > m.s_max || raw.v_min < m.v_min || raw.v_max > m.v_max) {
        char b[300];
        std::snprintf(b, sizeof b,
                      "the model's table covers s in [%.2f, %.2f], v in [%.2f, %.2f] L; the asset is calibrated over s in [%.2f, %.2f], "
                      "v in [%.2f, %.2f] L (outside the model's range its weights are continued: s clamped, linear in v)",
                      m.s_min, m.s_max, m.v_min, m.v_max, raw.s_min, raw.s_max, raw.v_min, raw.v_max);
        cx.out.report.notes.push_back(b);
    }
    const double step = (m.s_max - m.s_min) / std::max(1u, m.s_knots - 1);
    raw.s_knots = std::max<uint32_t>(m.s_knots, std::min<uint32_t>(64, 1 + (uint32_t)std::ceil((raw.s_max - raw.s_min) / step - 1e-6)));
}

// The calibrated weights on the knot grid, and how far they are from the model's own.
struct Grid {
    std::vector<double> v;                     // J volumes
    std::vector<std::vector<double>> w;        // [k * J + j] -> weights
    double worst_newton = 0, lambda_lo = INFINITY, lambda_hi = 0, worst_correction = 0;
    uint32_t share_not_held = 0, points = 0;
};

Status calibrate_grid(Context& cx, const Directions& dir, Grid& g) {
    const BreathingModelView& model = cx.model;
    const RawBaked& raw = cx.out.raw;
    const uint32_t K = raw.s_knots, J = std::max(2u, cx.o.calibration_v_knots), M = cx.M;
    g.v.resize(J);
    for (uint32_t j = 0; j < J; ++j) g.v[j] = raw.v_min + (raw.v_max - raw.v_min) * j / (J - 1);
    g.w.assign(size_t(K) * J, {});
    std::vector<float> tmp;
    for (uint32_t k = 0; k < K; ++k) {
        const double s = raw.s_min + (raw.s_max - raw.s_min) * k / (K - 1);
        const std::vector<double> slope = model_slope(model, s);
        for (uint32_t j = 0; j < J; ++j) {
            std::vector<double> w0(M);
            for (uint32_t m = 0; m < M; ++m) w0[m] = g.v[j] * slope[m];
            double e = 0;
            std::vector<double>& wc = g.w[size_t(k) * J + j];
            bool share = true;
            wc = calibrate_point(cx.surface, w0, dir, s, g.v[j], tmp, &e, &share);
            g.worst_newton = std::max(g.worst_newton, e);
            if (std::fabs(g.v[j]) >= 0.5) g.share_not_held += dir.chest_control && !share, ++g.points;
            if (std::fabs(g.v[j]) < 0.5) continue;
            double gv0 = 0, n0 = 0, nc = 0;
            for (uint32_t m = 0; m < M; ++m) gv0 += dir.gV[m] * w0[m];
            const double lam = std::fabs(gv0) > 1e-12 ? g.v[j] / gv0 : INFINITY;
            g.lambda_lo = std::min(g.lambda_lo, lam), g.lambda_hi = std::max(g.lambda_hi, lam);
            for (uint32_t m = 0; m < M; ++m) {
                const double base = std::isfinite(lam) ? lam * w0[m] : 0.0;
                n0 += base * base, nc += (wc[m] - base) * (wc[m] - base);
            }
            g.worst_correction = std::max(g.worst_correction, std::sqrt(nc / std::max(n0 + nc, 1e-300)));
        }
        if (cx.cancelled(0.7f + 0.15f * (k + 1) / K, "calibrate")) return cx.cancel();
    }
    return {};
}

// Notes on how much the calibration had to move the model's own weights.
void report_calibration(Context& cx, const Grid& g) {
    BakeReport& rep = cx.out.report;
    if (g.worst_newton > 1e-3) rep.notes.push_back("calibration did not converge everywhere (residual " + std::to_string(g.worst_newton) + " L)");
    if (g.share_not_held) {
        char b[300];
        std::snprintf(b, sizeof b,
                      "calibration: the chest share could not be held at %u of %u knots with |v| >= 0.5 L (the mesh cannot separate chest "
                      "and stomach motion there); the volume is held along the model's own breathing type",
                      g.share_not_held, g.points);
        rep.notes.push_back(b);
    }
    rep.calibration_scale_min = std::isfinite(g.lambda_lo) ? g.lambda_lo : 0;
    rep.calibration_scale_max = std::isfinite(g.lambda_hi) ? g.lambda_hi : 0;
    rep.calibration_correction = g.worst_correction;
    if (!(g.lambda_lo > 0.5 && g.lambda_hi < 2.0)) {
        char b[300];
        std::snprintf(b, sizeof b,
                      cx.exact ? "WEAK MODEL: on this character the model's weights give between %.3g and %.3g times the asked volume change "
                                 "(calibration scales them by %.3g..%.3g); check the model's training report"
                               : "calibration: the transferred bases with the model's weights give between %.3g and %.3g times the asked "
                                 "volume change (scaled by %.3g..%.3g): the transfer changed their volume response, or the model is weak",
                      g.lambda_hi > 0 ? 1 / g.lambda_hi : 0.0, g.lambda_lo > 0 ? 1 / g.lambda_lo : 0.0, g.lambda_lo, g.lambda_hi);
        rep.notes.push_back(b);
    }
    if (g.worst_correction > 0.5) {
        char b[300];
        std::snprintf(b, sizeof b,
                      cx.exact ? "WEAK MODEL: up to %.0f%% of the calibrated weights are the chest-share correction rather than the model's own "
                                 "breathing type (its types are poorly separated; more subjects or trials help)"
                               : "calibration: up to %.0f%% of the calibrated weights are the chest-share correction rather than the model's own "
                                 "breathing type (the transfer changed the bases' chest response, or the model's types are poorly separated)",
                      g.worst_correction * 100);
        rep.notes.push_back(b);
    }
}

// The table: least squares in v per s knot when that holds the volume, else bicubic.
void store_table(Context& cx, const Grid& g) {
    RawBaked& raw = cx.out.raw;
    BakeReport& rep = cx.out.report;
    const uint32_t K = raw.s_knots, J = (uint32_t)g.v.size(), M = cx.M;
    std::vector<float> lin(size_t(K) * M * 2);
    double mv = 0;
    for (double v : g.v) mv += v / J;
    double sxx = 0;
    for (double v : g.v) sxx += (v - mv) * (v - mv);
    double lin_err = 0;
    std::vector<float> tmp;
    for (uint32_t k = 0; k < K; ++k) {
        for (uint32_t m = 0; m < M; ++m) {
            double mw = 0, sxy = 0;
            for (uint32_t j = 0; j < J; ++j) mw += g.w[size_t(k) * J + j][m] / J;
            for (uint32_t j = 0; j < J; ++j) sxy += (g.v[j] - mv) * (g.w[size_t(k) * J + j][m] - mw);
            const double slope = sxy / sxx, icpt = mw - slope * mv;
            lin[(size_t(k) * M + m) * 2] = (float)icpt, lin[(size_t(k) * M + m) * 2 + 1] = (float)slope;
        }
        for (uint32_t j = 0; j < J; ++j) {
            std::vector<double> w(M);
            for (uint32_t m = 0; m < M; ++m) w[m] = lin[(size_t(k) * M + m) * 2] + g.v[j] * lin[(size_t(k) * M + m) * 2 + 1];
            const Measure r = measure_weights(cx.surface, w, tmp);
            lin_err = std::max(lin_err, std::fabs(r.dv - g.v[j]) / std::max(std::fabs(g.v[j]), 0.5));
        }
    }
    const bool bicubic = cx.o.table == TableChoice::Bicubic || (cx.o.table == TableChoice::Auto && lin_err > cx.o.linear_table_tolerance);
    if (!bicubic) {
        raw.table_kind = PN_TABLE_CUBIC_S_LINEAR_V;
        raw.table = lin;
        rep.table = "cubic_s_linear_v";
        return;
    }
    raw.table_kind = PN_TABLE_BICUBIC;
    raw.v_knots = J;
    raw.table.resize(size_t(K) * J * M);
    for (uint32_t k = 0; k < K; ++k)
        for (uint32_t j = 0; j < J; ++j)
            for (uint32_t m = 0; m < M; ++m) raw.table[(size_t(k) * J + j) * M + m] = (float)g.w[size_t(k) * J + j][m];
    rep.table = "bicubic";
    char b[200];
    std::snprintf(b, sizeof b, "a linear-in-v table would miss the volume by %.2f%%: bicubic table with %u v knots (pn_collapse fits a line over v)",
                  lin_err * 100, J);
    rep.notes.push_back(b);
}

}  // namespace

Status calibrate_weights(Context& cx) {
    if (cx.cancelled(0.7f, "calibrate")) return cx.cancel();
    const BreathingModelView& model = cx.model;
    RawBaked& raw = cx.out.raw;
    BakeReport& rep = cx.out.report;
    rep.rest_volume_l = cx.surface.v0;
    if (!(cx.surface.v0 > 0)) rep.notes.push_back("the measurement surface encloses no positive volume; is it closed and outward?");
    raw.vertex_count = cx.N;
    raw.s_min = model.s_min, raw.s_max = model.s_max, raw.v_min = model.v_min, raw.v_max = model.v_max;
    raw.s_knots = model.s_knots;
    if (!cx.o.calibrate) {
        raw.table_kind = PN_TABLE_CUBIC_S_LINEAR_V;
        raw.table = model.table;
        rep.table = "cubic_s_linear_v";
        rep.notes.push_back("calibration disabled: the model's weight table is used as it is");
        return {};
    }
    const Directions dir = directions(cx.surface, cx.M);

    if (!dir.chest_control) rep.notes.push_back("the chest share cannot be calibrated (the bases do not separate chest and stomach)");
    control_range(cx);
    Grid g;
    if (Status s = calibrate_grid(cx, dir, g); !s) return s;
    report_calibration(cx, g);
    store_table(cx, g);
    return {};
}

}  // namespace pneuma::baker::bake
