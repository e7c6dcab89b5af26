// Software rasterizer, heat maps, legend, text and PNG output.
#include "pneuma/baker/render.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "pneuma/baker/io.hpp"

#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wsign-compare"
#include <stb_image_write.h>
#include <stb_easy_font.h>
#pragma GCC diagnostic pop

namespace pneuma::baker {

namespace {

uint8_t to_byte(float v) { return (uint8_t)std::clamp(std::lround(v * 255.0f), 0L, 255L); }

constexpr Rgb kSkin{0.80f, 0.66f, 0.58f};
constexpr Rgb kBackground{1.0f, 1.0f, 1.0f};

Image downsample(const Image& big, int f) {
    Image out(big.width / f, big.height / f, kBackground);
    for (int y = 0; y < out.height; ++y)
        for (int x = 0; x < out.width; ++x)
            for (int c = 0; c < 3; ++c) {
                int sum = 0;
                for (int j = 0; j < f; ++j)
                    for (int i = 0; i < f; ++i) sum += big.rgb[((size_t)(y * f + j) * big.width + (x * f + i)) * 3 + c];
                out.rgb[((size_t)y * out.width + x) * 3 + c] = (uint8_t)(sum / (f * f));
            }
    return out;
}

struct Bounds {
    Vec3 lo{1e30, 1e30, 1e30}, hi{-1e30, -1e30, -1e30};
};
Bounds bounds_of(std::span<const Vec3> p) {
    Bounds b;
    for (const Vec3& q : p)
        for (int i = 0; i < 3; ++i) {
            b.lo[i] = std::min(b.lo[i], q[i]);
            b.hi[i] = std::max(b.hi[i], q[i]);
        }
    return b;
}

// Width of the body in view (metres) after turning it by yaw.
double view_extent(std::span<const Vec3> p, double yaw_deg, double* center) {
    const double c = std::cos(yaw_deg * M_PI / 180), s = std::sin(yaw_deg * M_PI / 180);
    double lo = 1e30, hi = -1e30;
    for (const Vec3& q : p) {
        const double x = c * q.x - s * q.z;
        lo = std::min(lo, x);
        hi = std::max(hi, x);
    }
    if (center) *center = 0.5 * (lo + hi);
    return hi - lo;
}

}  // namespace

Image::Image(int w, int h, Rgb background) : width(w), height(h), rgb((size_t)w * h * 3) {
    for (size_t i = 0; i < (size_t)w * h; ++i) {
        rgb[i * 3 + 0] = to_byte(background.r);
        rgb[i * 3 + 1] = to_byte(background.g);
        rgb[i * 3 + 2] = to_byte(background.b);
    }
}

void Image::set(int x, int y, Rgb c) {
    if (x < 0 || y < 0 || x >= width || y >= height) return;
    uint8_t* p = &rgb[((size_t)y * width + x) * 3];
    p[0] = to_byte(c.r);
    p[1] = to_byte(c.g);
    p[2] = to_byte(c.b);
}

void draw_mesh(Image& image, std::span<const Vec3> positions, std::span<const Triangle> triangles,
               std::span<const Rgb> colors, const ViewPlacement& view) {
    const double c = std::cos(view.yaw_deg * M_PI / 180), s = std::sin(view.yaw_deg * M_PI / 180);
    // View space: x right, y up, z towards the viewer.
    std::vector<Vec3> v(positions.size());
    for (size_t i = 0; i < positions.size(); ++i) {
        const Vec3& p = positions[i];
        v[i] = {c * p.x - s * p.z, p.y, s * p.x + c * p.z};
    }
    const std::vector<Vec3> n = vertex_normals(v, triangles);
    std::vector<float> depth((size_t)image.width * image.height, -std::numeric_limits<float>::infinity());
    const Vec3 light = normalize(Vec3{-0.45, 0.55, 0.75});
    const Vec3 fill = normalize(Vec3{0.6, 0.1, 0.5});
    auto px = [&](const Vec3& q) { return Vec3{view.center_x + view.scale * q.x, view.baseline_y - view.scale * q.y, q.z}; };
    for (const Triangle& t : triangles) {
        const Vec3 a = px(v[t[0]]), b = px(v[t[1]]), d = px(v[t[2]]);
        const double area = (b.x - a.x) * (d.y - a.y) - (b.y - a.y) * (d.x - a.x);
        if (area >= 0) continue;  // facing away (screen y points down, so front faces have negative area)
        const int x0 = std::max(0, (int)std::floor(std::min({a.x, b.x, d.x})));
        const int x1 = std::min(image.width - 1, (int)std::ceil(std::max({a.x, b.x, d.x})));
        const int y0 = std::max(0, (int)std::floor(std::min({a.y, b.y, d.y})));
        const int y1 = std::min(image.height - 1, (int)std::ceil(std::max({a.y, b.y, d.y})));
        for (int y = y0; y <= y1; ++y)
            for (int x = x0; x <= x1; ++x) {
                const double qx = x + 0.5, qy = y + 0.5;
                const double w0 = ((b.x - qx) * (d.y - qy) - (b.y - qy) * (d.x - qx)) / area;
                const double w1 = ((d.x - qx) * (a.y - qy) - (d.y - qy) * (a.x - qx)) / area;
                const double w2 = 1.0 - w0 - w1;
                if (w0 < 0 || w1 < 0 || w2 < 0) continue;
                const float z = float(w0 * a.z + w1 * b.z + w2 * d.z);
                float& zb = depth[(size_t)y * image.width + x];
                if (z <= zb) continue;
                zb = z;
                const Vec3 nn = normalize(n[t[0]] * w0 + n[t[1]] * w1 + n[t[2]] * w2);
                const double diffuse = std::max(0.0, dot(nn, light));
                const double diffuse2 = std::max(0.0, dot(nn, fill));
                const double rim = std::pow(1.0 - std::max(0.0, nn.z), 3.0);
                const Vec3 h = normalize(light + Vec3{0, 0, 1});
                const double spec = std::pow(std::max(0.0, dot(nn, h)), 40.0);
                Rgb base = kSkin;
                if (!colors.empty()) {
                    const Rgb& c0 = colors[t[0]];
                    const Rgb& c1 = colors[t[1]];
                    const Rgb& c2 = colors[t[2]];
                    base = {float(w0 * c0.r + w1 * c1.r + w2 * c2.r), float(w0 * c0.g + w1 * c1.g + w2 * c2.g),
                            float(w0 * c0.b + w1 * c1.b + w2 * c2.b)};
                }
                const double k = 0.28 + 0.62 * diffuse + 0.18 * diffuse2 + 0.10 * rim;
                image.set(x, y, {float(base.r * k + 0.12 * spec), float(base.g * k + 0.12 * spec), float(base.b * k + 0.12 * spec)});
            }
    }
}

Rgb heat_color(double t) {
    static const Rgb stops[] = {{0.13f, 0.20f, 0.80f}, {0.10f, 0.65f, 0.95f}, {0.30f, 0.85f, 0.40f},
                                {0.98f, 0.85f, 0.15f}, {0.88f, 0.12f, 0.10f}};
    t = std::clamp(t, 0.0, 1.0) * 4.0;
    const int i = std::min(3, (int)t);
    const float f = float(t - i);
    const Rgb& a = stops[i];
    const Rgb& b = stops[i + 1];
    return {a.r + (b.r - a.r) * f, a.g + (b.g - a.g) * f, a.b + (b.b - a.b) * f};
}

std::vector<Rgb> heat_colors(std::span<const double> values_mm, double max_mm) {
    std::vector<Rgb> out(values_mm.size());
    for (size_t i = 0; i < values_mm.size(); ++i) out[i] = heat_color(max_mm > 0 ? values_mm[i] / max_mm : 0.0);
    return out;
}

std::vector<double> distances_mm(std::span<const Vec3> a, std::span<const Vec3> b) {
    std::vector<double> d(std::min(a.size(), b.size()));
    for (size_t i = 0; i < d.size(); ++i) d[i] = 1000.0 * length(a[i] - b[i]);
    return d;
}

void draw_text(Image& image, int x, int y, const std::string& text, Rgb color, int scale) {
    static char buffer[60000];
    const int quads = stb_easy_font_print(0, 0, const_cast<char*>(text.c_str()), nullptr, buffer, sizeof(buffer));
    for (int q = 0; q < quads; ++q) {
        const float* v0 = reinterpret_cast<const float*>(buffer + q * 64);
        const float* v2 = reinterpret_cast<const float*>(buffer + q * 64 + 32);
        const int qx0 = x + int(v0[0] * scale), qy0 = y + int(v0[1] * scale);
        const int qx1 = x + int(v2[0] * scale), qy1 = y + int(v2[1] * scale);
        for (int yy = std::min(qy0, qy1); yy < std::max(qy0, qy1); ++yy)
            for (int xx = std::min(qx0, qx1); xx < std::max(qx0, qx1); ++xx) image.set(xx, yy, color);
    }
}

std::vector<std::string> legend_labels(double max_mm) {
    const int ticks = 4;
    std::vector<std::string> out;
    for (int k = 0; k <= ticks; ++k) {
        char label[48];
        std::snprintf(label, sizeof label, max_mm < 10 ? "%.1f mm" : "%.0f mm", max_mm * k / ticks);
        out.push_back(label);
    }
    return out;
}

void draw_legend(Image& image, int x, int y, int width, int height, double max_mm) {
    const Rgb ink{0.15f, 0.15f, 0.15f};
    for (int j = 0; j < height; ++j) {
        const Rgb c = heat_color(1.0 - double(j) / std::max(1, height - 1));
        for (int i = 0; i < width; ++i) image.set(x + i, y + j, c);
    }
    for (int j = -1; j <= height; ++j) {
        image.set(x - 1, y + j, ink);
        image.set(x + width, y + j, ink);
    }
    for (int i = -1; i <= width; ++i) {
        image.set(x + i, y - 1, ink);
        image.set(x + i, y + height, ink);
    }
    const std::vector<std::string> labels = legend_labels(max_mm);
    const int ticks = (int)labels.size() - 1;
    for (int k = 0; k <= ticks; ++k) {
        const int ty = y + height - 1 - (int)std::lround(double(height - 1) * k / ticks);
        for (int i = 0; i < 6; ++i) image.set(x + width + i, ty, ink);
        draw_text(image, x + width + 10, ty - 6, labels[k], ink, 2);
    }
}

std::vector<uint8_t> encode_png(const Image& image) {
    std::vector<uint8_t> out;
    stbi_write_png_to_func(
        [](void* ctx, void* data, int size) {
            auto* o = static_cast<std::vector<uint8_t>*>(ctx);
            o->insert(o->end(), (const uint8_t*)data, (const uint8_t*)data + size);
        },
        &out, image.width, image.height, 3, image.rgb.data(), image.width * 3);
    return out;
}

Status write_png(const std::string& path, const Image& image) {
    if (image.width <= 0 || image.height <= 0) return Status::error(path + ": empty image");
    const std::vector<uint8_t> png = encode_png(image);
    if (png.empty()) return Status::error(path + ": PNG encoding failed");
    return write_file_atomic(path, png);
}

namespace {
// The layout and, for heat maps, the per-vertex distances behind it.
BodyViewsLayout layout_of(const BodyPicture& pic, std::vector<double>* distances) {
    BodyViewsLayout l;
    const int h = pic.height_px;
    const bool heat = !pic.reference.empty();
    const Bounds b = bounds_of(pic.positions);
    const double body_h = std::max(b.hi.y, 0.2);
    const double scale = (h - 90.0) / body_h;  // room for the title and captions
    const double wf = view_extent(pic.positions, 0, nullptr), ws = view_extent(pic.positions, 90, nullptr);
    const int margin = 30;
    l.front_w = int(wf * scale) + 2 * margin, l.side_w = int(ws * scale) + 2 * margin;
    l.width = l.front_w + l.side_w + (heat ? 170 : 0);
    l.height = h;
    if (heat) {
        l.legend_x = l.front_w + l.side_w + 20, l.legend_y = 70, l.legend_w = 28, l.legend_h = h - 180;
        std::vector<double> d = distances_mm(pic.positions, pic.reference);
        l.max_mm = pic.max_mm;
        if (l.max_mm <= 0)
            for (double x : d) l.max_mm = std::max(l.max_mm, x);
        if (distances) *distances = std::move(d);
    }
    return l;
}
}  // namespace

BodyViewsLayout body_views_layout(const BodyPicture& picture) { return layout_of(picture, nullptr); }

Image render_body_views(const BodyPicture& pic) {
    const int ss = 2;
    const int h = pic.height_px;
    const bool heat = !pic.reference.empty();
    std::vector<double> d;
    const BodyViewsLayout l = layout_of(pic, &d);
    const Bounds b = bounds_of(pic.positions);
    const double body_h = std::max(b.hi.y, 0.2);
    const double scale = (h - 90.0) / body_h;
    double cf = 0, cs = 0;
    const double wf = view_extent(pic.positions, 0, &cf), ws = view_extent(pic.positions, 90, &cs);
    const int margin = 30;
    const int front_w = l.front_w, side_w = l.side_w;
    Image big(l.width * ss, h * ss, kBackground);
    std::vector<Rgb> colors;
    if (heat) colors = heat_colors(d, l.max_mm);
    else if (!pic.colors.empty()) colors.assign(pic.colors.begin(), pic.colors.end());
    const double baseline = h - 40.0;
    const ViewPlacement front{0, (margin + wf * scale / 2 - cf * scale) * ss, baseline * ss, scale * ss};
    draw_mesh(big, pic.positions, pic.triangles, colors, front);
    const ViewPlacement side{90, (front_w + margin + ws * scale / 2 - cs * scale) * ss, baseline * ss, scale * ss};
    draw_mesh(big, pic.positions, pic.triangles, colors, side);
    Image img = downsample(big, ss);
    const Rgb ink{0.15f, 0.15f, 0.15f};
    draw_text(img, 12, 10, pic.title, ink, 2);
    draw_text(img, front_w / 2 - 30, h - 28, "front", ink, 2);
    draw_text(img, front_w + side_w / 2 - 40, h - 28, "left side", ink, 2);
    if (heat) {
        draw_legend(img, l.legend_x, l.legend_y, l.legend_w, l.legend_h, l.max_mm);
        draw_text(img, l.legend_x - 8, 45, pic.legend_title, ink, 2);
    }
    return img;
}

Image render_lineup(const std::vector<std::span<const Vec3>>& bodies, std::span<const Triangle> triangles,
                    const std::vector<std::string>& captions, const std::string& title, int height_px) {
    const int ss = 2, h = height_px, margin = 20;
    double tallest = 0.2;
    for (const auto& p : bodies) tallest = std::max(tallest, bounds_of(p).hi.y);
    const double scale = (h - 110.0) / tallest;
    std::vector<int> widths;
    std::vector<double> centers;
    int w = 0;
    for (const auto& p : bodies) {
        double c = 0;
        const double e = view_extent(p, 0, &c);
        widths.push_back(int(e * scale) + 2 * margin);
        centers.push_back(c);
        w += widths.back();
    }
    Image big(std::max(w, 200) * ss, h * ss, kBackground);
    int x = 0;
    for (size_t i = 0; i < bodies.size(); ++i) {
        ViewPlacement v{0, (x + widths[i] / 2.0 - centers[i] * scale) * ss, (h - 60.0) * ss, scale * ss};
        draw_mesh(big, bodies[i], triangles, {}, v);
        x += widths[i];
    }
    Image img = downsample(big, ss);
    const Rgb ink{0.15f, 0.15f, 0.15f};
    draw_text(img, 12, 10, title, ink, 2);
    x = 0;
    for (size_t i = 0; i < bodies.size(); ++i) {
        if (i < captions.size()) draw_text(img, x + 10, h - 45, captions[i], ink, 2);
        x += widths[i];
    }
    return img;
}

}  // namespace pneuma::baker
