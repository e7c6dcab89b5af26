// Curve fitting for breath clips: uniform cubic B-splines with int16 control points, the
// fewest knots that keep every sample within a tolerance.
//
// For a knot count the control points come from weighted least squares (a banded normal
// system, half-bandwidth 3) with a tiny second-difference penalty that keeps it regular when
// knots outnumber samples; Lawson's iteration (w_k <- w_k |e_k|) then pushes the solution toward
// the minimax fit, which is what a max-error tolerance asks for. The knot count is the
// smallest that passes, found by bisection (error falls with the knot count).
#include <algorithm>
#include <cmath>
#include <limits>

#include "pneuma/baker/clip.hpp"

namespace pneuma::baker {
namespace {

struct Basis {
    uint32_t seg;
    double b[4];
};

Basis basis_at(double t, double h, uint32_t segments) {
    const double u = std::max(0.0, t / h);
    uint32_t i = u >= (double)segments ? segments - 1 : (uint32_t)u;
    double f = std::clamp(u - (double)i, 0.0, 1.0);
    const double f2 = f * f, f3 = f2 * f, g = 1.0 - f;
    return Basis{i, {g * g * g / 6.0, (3 * f3 - 6 * f2 + 4) / 6.0, (-3 * f3 + 3 * f2 + 3 * f + 1) / 6.0, f3 / 6.0}};
}

// Solves the symmetric positive definite band system A x = r in place (A(i, i+d) = a[i*4+d]).
bool solve_band(std::vector<double>& a, std::vector<double>& r, size_t n) {
    // Cholesky A = L L^T with L(i, i-d) stored at l[i*4+d].
    std::vector<double> l(n * 4, 0.0);
    for (size_t i = 0; i < n; ++i) {
        for (size_t d = 3; d >= 1; --d) {  // L(i, j) for j = i - d
            if (d > i) continue;
            const size_t j = i - d;
            double s = a[j * 4 + d];  // A(j, i)
            for (size_t k = 1; k + d <= 3 && k <= j; ++k) s -= l[i * 4 + d + k] * l[j * 4 + k];
            l[i * 4 + d] = s / l[j * 4];
        }
        double s = a[i * 4];
        for (size_t d = 1; d <= 3 && d <= i; ++d) s -= l[i * 4 + d] * l[i * 4 + d];
        if (!(s > 0)) return false;
        l[i * 4] = std::sqrt(s);
    }
    for (size_t i = 0; i < n; ++i) {
        double s = r[i];
        for (size_t d = 1; d <= 3 && d <= i; ++d) s -= l[i * 4 + d] * r[i - d];
        r[i] = s / l[i * 4];
    }
    for (size_t i = n; i-- > 0;) {
        double s = r[i];
        for (size_t d = 1; d <= 3 && i + d < n; ++d) s -= l[(i + d) * 4 + d] * r[i + d];
        r[i] = s / l[i * 4];
    }
    return true;
}

struct Fitter {
    std::span<const double> y;
    double rate;
    double duration;

    // Weighted least squares control points for `segments` segments.
    bool least_squares(uint32_t segments, const std::vector<double>& w, std::vector<double>& c) const {
        const size_t n = segments + 3;
        const double h = duration / segments;
        std::vector<double> a(n * 4, 0.0), r(n, 0.0);
        double wsum = 0;
        for (size_t k = 0; k < y.size(); ++k) {
            const Basis bs = basis_at(k / rate, h, segments);
            for (int p = 0; p < 4; ++p) {
                r[bs.seg + p] += w[k] * bs.b[p] * y[k];
                for (int q = p; q < 4; ++q) a[(bs.seg + p) * 4 + (q - p)] += w[k] * bs.b[p] * bs.b[q];
            }
            wsum += w[k];
        }
        // Second-difference penalty, tiny next to the data term: regular even without data.
        const double lambda = 1e-7 * wsum / (double)n + 1e-12;
        const double d2[3] = {1, -2, 1};
        for (size_t j = 0; j + 2 < n; ++j)
            for (int p = 0; p < 3; ++p)
                for (int q = p; q < 3; ++q) a[(j + p) * 4 + (q - p)] += lambda * d2[p] * d2[q];
        if (!solve_band(a, r, n)) return false;
        c = std::move(r);
        return true;
    }

    CurveFit quantize(uint32_t segments, const std::vector<double>& c) const {
        CurveFit fit;
        const auto [lo, hi] = std::minmax_element(c.begin(), c.end());
        const double offset = 0.5 * (*lo + *hi);
        const double scale = (*hi - *lo) / 65534.0;
        fit.header.encoding = PN_CURVE_BSPLINE3_I16;
        fit.header.control_count = segments + 3;
        fit.header.knot_spacing_s = (float)(duration / segments);
        fit.header.offset = (float)offset;
        fit.header.scale = (float)scale;
        fit.q.resize(c.size());
        double qmin = std::numeric_limits<double>::max(), qmax = -qmin;
        for (size_t i = 0; i < c.size(); ++i) {
            const double q = scale > 0 ? std::round((c[i] - offset) / scale) : 0.0;
            fit.q[i] = (int16_t)std::clamp(q, -32767.0, 32767.0);
            const double v = (double)fit.header.offset + (double)fit.header.scale * fit.q[i];
            qmin = std::min(qmin, v);
            qmax = std::max(qmax, v);
        }
        fit.header.min_value = (float)qmin;
        fit.header.max_value = (float)qmax;
        return fit;
    }

    double max_error(const CurveFit& fit, std::vector<double>* err = nullptr) const {
        double m = 0;
        for (size_t k = 0; k < y.size(); ++k) {
            const double e = std::fabs(evaluate_curve(fit, k / rate) - y[k]);
            if (err) (*err)[k] = e;
            m = std::max(m, e);
        }
        return m;
    }

    // Best quantized fit for `segments` after Lawson reweighting; its max error in out.max_error.
    bool fit(uint32_t segments, double tolerance, CurveFit& out) const {
        std::vector<double> w(y.size(), 1.0), err(y.size()), c;
        out.max_error = std::numeric_limits<double>::infinity();
        for (int it = 0; it < 10; ++it) {
            if (!least_squares(segments, w, c)) break;
            CurveFit q = quantize(segments, c);
            q.max_error = max_error(q, &err);
            if (q.max_error < out.max_error) out = q;
            if (out.max_error <= tolerance) return true;
            // Lawson: weight each sample by its error, so the largest errors pull hardest.
            double sum = 0;
            for (size_t k = 0; k < w.size(); ++k) {
                w[k] *= err[k] + 1e-3 * q.max_error;
                sum += w[k];
            }
            const double norm = (double)w.size() / sum;
            for (double& x : w) x *= norm;
        }
        return out.max_error <= tolerance;
    }
};

}  // namespace

double evaluate_curve(const CurveFit& c, double t) {
    const uint32_t segments = c.header.control_count - 3;
    const double h = c.header.knot_spacing_s;
    t = std::clamp(t, 0.0, segments * h);
    const Basis bs = basis_at(t, h, segments);
    double v = 0;
    for (int p = 0; p < 4; ++p) v += bs.b[p] * ((double)c.header.offset + (double)c.header.scale * c.q[bs.seg + p]);
    return v;
}

Status fit_curve(std::span<const double> samples, double rate_hz, double tolerance, CurveFit& out) {
    if (samples.size() < 2) return Status::error("curve fit: need at least 2 samples, got " + std::to_string(samples.size()));
    if (!(rate_hz > 0) || !std::isfinite(rate_hz)) return Status::error("curve fit: sample rate must be positive");
    if (!(tolerance > 0) || !std::isfinite(tolerance)) return Status::error("curve fit: tolerance must be positive");
    for (size_t k = 0; k < samples.size(); ++k)
        if (!std::isfinite(samples[k])) return Status::error("curve fit: sample " + std::to_string(k) + " is not finite");
    Fitter f{samples, rate_hz, (double)(samples.size() - 1) / rate_hz};
    // Leave room for the runtime's float arithmetic (~1e-7 relative) inside the tolerance.
    const double target = tolerance * 0.98;
    uint32_t hi = (uint32_t)std::min<size_t>(samples.size() - 1, (size_t)1 << 23);
    CurveFit best;
    if (!f.fit(hi, target, best))
        return Status::error("curve fit: cannot meet a tolerance of " + std::to_string(tolerance) +
                             " even with one knot per sample (best " + std::to_string(best.max_error) + ")");
    uint32_t lo = 1;
    while (lo < hi) {
        const uint32_t mid = lo + (hi - lo) / 2;
        CurveFit c;
        if (f.fit(mid, target, c)) {
            hi = mid;
            best = std::move(c);
        } else {
            lo = mid + 1;
        }
    }
    out = std::move(best);
    return {};
}

}  // namespace pneuma::baker
