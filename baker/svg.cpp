// Minimal SVG plotting for the training report.
#include "svg.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace pneuma::baker::svg {

std::string esc(const std::string& s) {
    std::string o;
    for (char c : s) {
        if (c == '<') o += "&lt;";
        else if (c == '>') o += "&gt;";
        else if (c == '&') o += "&amp;";
        else o += c;
    }
    return o;
}

namespace {
std::string rgb(Color c) {
    char b[32];
    std::snprintf(b, sizeof(b), "rgb(%d,%d,%d)", c.r, c.g, c.b);
    return b;
}
std::string num(double x) {
    char b[32];
    std::snprintf(b, sizeof(b), "%.2f", x);
    return b;
}
std::string tick_label(double x) {
    char b[32];
    if (std::fabs(x) < 1e-12) x = 0;
    std::snprintf(b, sizeof(b), "%g", x);
    return b;
}
// "Nice" tick step for a range.
double nice_step(double range) {
    if (!(range > 0)) return 1;
    const double raw = range / 5, mag = std::pow(10.0, std::floor(std::log10(raw))), f = raw / mag;
    return (f < 1.5 ? 1 : f < 3 ? 2 : f < 7 ? 5 : 10) * mag;
}

}  // namespace

Color type_color(double s) {
    s = std::clamp(s, 0.0, 1.0);
    return Color{(int)std::lround(40 + 200 * s), (int)std::lround(60 + 60 * (1 - std::fabs(2 * s - 1))), (int)std::lround(240 - 200 * s)};
}

void Panel::line(const std::vector<double>& x, const std::vector<double>& y, Color c, double width, bool dashed) {
    series_.push_back({x, y, c, width, 0, dashed});
}
void Panel::points(const std::vector<double>& x, const std::vector<double>& y, Color c, double radius) {
    series_.push_back({x, y, c, radius, 1, false});
}
void Panel::bars(const std::vector<double>& x, const std::vector<double>& h, double bw, Color c) {
    series_.push_back({x, h, c, bw, 2, false});
}

void Panel::render(std::string& o, double X, double Y, double W, double H) const {
    double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
    for (const Series& s : series_)
        for (size_t i = 0; i < s.x.size(); ++i) {
            if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
            const double half = s.kind == 2 ? s.width / 2 : 0;
            xmin = std::min(xmin, s.x[i] - half), xmax = std::max(xmax, s.x[i] + half);
            ymin = std::min(ymin, s.y[i]), ymax = std::max(ymax, s.y[i]);
            if (s.kind == 2) ymin = std::min(ymin, 0.0);
        }
    if (xmin > xmax) xmin = 0, xmax = 1, ymin = 0, ymax = 1;
    if (xmax - xmin < 1e-12) xmin -= 0.5, xmax += 0.5;
    if (ymax - ymin < 1e-12) ymin -= 0.5, ymax += 0.5;
    const double pad = 0.05 * (ymax - ymin);
    ymin -= pad, ymax += pad;
    const double L = X + 58, R = X + W - 12, T = Y + 30, B = Y + H - 42;
    auto px = [&](double x) { return L + (x - xmin) / (xmax - xmin) * (R - L); };
    auto py = [&](double y) { return B - (y - ymin) / (ymax - ymin) * (B - T); };
    o += "<g font-family=\"sans-serif\" font-size=\"11\">\n";
    o += "<text x=\"" + num(X + W / 2) + "\" y=\"" + num(Y + 16) + "\" text-anchor=\"middle\" font-size=\"13\">" + esc(title_) + "</text>\n";
    o += "<rect x=\"" + num(L) + "\" y=\"" + num(T) + "\" width=\"" + num(R - L) + "\" height=\"" + num(B - T) + "\" fill=\"none\" stroke=\"#444\"/>\n";
    const double xs = nice_step(xmax - xmin), ys = nice_step(ymax - ymin);
    for (double t = std::ceil(xmin / xs) * xs; t <= xmax + 1e-9 * xs; t += xs) {
        o += "<line x1=\"" + num(px(t)) + "\" y1=\"" + num(B) + "\" x2=\"" + num(px(t)) + "\" y2=\"" + num(B + 4) + "\" stroke=\"#444\"/>";
        o += "<text x=\"" + num(px(t)) + "\" y=\"" + num(B + 16) + "\" text-anchor=\"middle\">" + tick_label(t) + "</text>\n";
    }
    for (double t = std::ceil(ymin / ys) * ys; t <= ymax + 1e-9 * ys; t += ys) {
        o += "<line x1=\"" + num(L - 4) + "\" y1=\"" + num(py(t)) + "\" x2=\"" + num(L) + "\" y2=\"" + num(py(t)) + "\" stroke=\"#444\"/>";
        o += "<line x1=\"" + num(L) + "\" y1=\"" + num(py(t)) + "\" x2=\"" + num(R) + "\" y2=\"" + num(py(t)) + "\" stroke=\"#eee\"/>";
        o += "<text x=\"" + num(L - 6) + "\" y=\"" + num(py(t) + 4) + "\" text-anchor=\"end\">" + tick_label(t) + "</text>\n";
    }
    o += "<text x=\"" + num((L + R) / 2) + "\" y=\"" + num(Y + H - 8) + "\" text-anchor=\"middle\">" + esc(xlabel_) + "</text>\n";
    o += "<text transform=\"translate(" + num(X + 14) + "," + num((T + B) / 2) + ") rotate(-90)\" text-anchor=\"middle\">" + esc(ylabel_) + "</text>\n";
    for (const Series& s : series_) {
        if (s.kind == 0) {
            o += "<polyline fill=\"none\" stroke=\"" + rgb(s.c) + "\" stroke-width=\"" + num(s.width) + "\"" + (s.dashed ? " stroke-dasharray=\"5,3\"" : "") + " points=\"";
            for (size_t i = 0; i < s.x.size(); ++i)
                if (std::isfinite(s.x[i]) && std::isfinite(s.y[i])) o += num(px(s.x[i])) + "," + num(py(s.y[i])) + " ";
            o += "\"/>\n";
        } else if (s.kind == 1) {
            for (size_t i = 0; i < s.x.size(); ++i)
                if (std::isfinite(s.x[i]) && std::isfinite(s.y[i]))
                    o += "<circle cx=\"" + num(px(s.x[i])) + "\" cy=\"" + num(py(s.y[i])) + "\" r=\"" + num(s.width) + "\" fill=\"" + rgb(s.c) + "\" fill-opacity=\"0.7\"/>\n";
        } else {
            for (size_t i = 0; i < s.x.size(); ++i) {
                const double x0 = px(s.x[i] - s.width / 2), x1 = px(s.x[i] + s.width / 2), y0 = py(std::max(0.0, s.y[i])), y1 = py(std::min(0.0, s.y[i]));
                o += "<rect x=\"" + num(x0) + "\" y=\"" + num(y0) + "\" width=\"" + num(std::max(0.5, x1 - x0)) + "\" height=\"" + num(std::max(0.0, y1 - y0)) + "\" fill=\"" + rgb(s.c) + "\"/>\n";
            }
        }
    }
    double ly = T + 12;
    for (const auto& [text, c] : legend_) {
        o += "<rect x=\"" + num(L + 8) + "\" y=\"" + num(ly - 8) + "\" width=\"10\" height=\"10\" fill=\"" + rgb(c) + "\"/>";
        o += "<text x=\"" + num(L + 22) + "\" y=\"" + num(ly + 1) + "\">" + esc(text) + "</text>\n";
        ly += 14;
    }
    o += "</g>\n";
}

std::string document(const std::string& title, const std::vector<Panel>& panels, int columns, double pw, double ph) {
    const int rows = (int)((panels.size() + columns - 1) / columns);
    const double W = pw * std::min<int>(columns, (int)std::max<size_t>(1, panels.size())), H = 36 + ph * std::max(1, rows);
    std::string o = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"" + num(W) +
                    "\" height=\"" + num(H) + "\" viewBox=\"0 0 " + num(W) + " " + num(H) + "\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
    o += "<text x=\"" + num(W / 2) + "\" y=\"22\" text-anchor=\"middle\" font-family=\"sans-serif\" font-size=\"15\" font-weight=\"bold\">" + esc(title) + "</text>\n";
    for (size_t i = 0; i < panels.size(); ++i) panels[i].render(o, (i % columns) * pw, 36 + (i / columns) * ph, pw, ph);
    o += "</svg>\n";
    return o;
}

}  // namespace pneuma::baker::svg
