// A small software renderer (no GPU) for pictures of bodies: orthographic views with a
// z-buffer, per-vertex colours, Lambert + rim shading, 2x supersampling, text, the paper's
// blue-to-red heat maps with a legend in millimetres, and PNG output.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "pneuma/baker/mesh.hpp"
#include "pneuma/baker/status.hpp"

namespace pneuma::baker {

struct Rgb {
    float r = 0, g = 0, b = 0;  // 0..1
};

struct Image {
    int width = 0, height = 0;
    std::vector<uint8_t> rgb;  // width * height * 3, rows top to bottom
    Image() = default;
    Image(int w, int h, Rgb background);
    void set(int x, int y, Rgb c);
};

// Where a mesh goes on the image: the view turns the body by yaw_deg about +Y (0 = front,
// seen from +Z; 90 = its left side, seen from +X), then world point (x, y) lands at pixel
// (center_x + scale * x', baseline_y - scale * y).
struct ViewPlacement {
    double yaw_deg = 0;
    double center_x = 0, baseline_y = 0;  // pixels
    double scale = 400;                   // pixels per metre
};

// Draws a mesh with per-vertex colours (or a uniform skin tone when `colors` is empty) into
// `image`, shading with a light from the viewer's upper left. Colours are per vertex.
void draw_mesh(Image& image, std::span<const Vec3> positions, std::span<const Triangle> triangles,
               std::span<const Rgb> colors, const ViewPlacement& view);

// Heat-map colour for t in [0, 1]: blue (0) through cyan, green and yellow to red (1).
Rgb heat_color(double t);

// Per-vertex heat colours for distances in millimetres, scaled so that max_mm is red.
std::vector<Rgb> heat_colors(std::span<const double> values_mm, double max_mm);

// Per-vertex distances |a - b| in millimetres (same vertex count).
std::vector<double> distances_mm(std::span<const Vec3> a, std::span<const Vec3> b);

// Text in a simple vector font (stb_easy_font), `scale` pixels per font unit (~7 units tall).
void draw_text(Image& image, int x, int y, const std::string& text, Rgb color, int scale = 2);

// The legend's tick labels from 0 mm (first) to max_mm (last), evenly spaced, as drawn by
// draw_legend ("%.1f mm" below 10 mm, "%.0f mm" from there; e.g. "0.0 mm", ..., "8.4 mm").
std::vector<std::string> legend_labels(double max_mm);

// A vertical colour bar from 0 mm (bottom, blue) to max_mm (top, red) with labelled ticks
// (legend_labels), each label drawn at (x + width + 10, tick y - 6).
void draw_legend(Image& image, int x, int y, int width, int height, double max_mm);

// Encodes the image as PNG and writes it crash-safely (temporary file + rename).
Status write_png(const std::string& path, const Image& image);

// Encodes the image as PNG bytes.
std::vector<uint8_t> encode_png(const Image& image);

// One picture of a body: front and side views next to each other (side = +X, the body's
// left), uniformly shaded or heat-coloured against `reference` (same topology), with a
// title and, for heat maps, a legend in millimetres. height_px is the image height.
struct BodyPicture {
    std::string title;
    std::span<const Vec3> positions;
    std::span<const Triangle> triangles;
    std::span<const Vec3> reference;  // empty: no heat map
    double max_mm = 0;                // heat scale; 0 = the largest distance
    std::span<const Rgb> colors;      // per-vertex colours instead of skin (no heat map)
    int height_px = 720;
    std::string legend_title = "distance";  // above the legend (heat maps)
};
Image render_body_views(const BodyPicture& picture);

// Where render_body_views puts things: the image size, and for heat maps the legend bar
// (draw_legend's x, y, width, height) and the heat scale it is labelled with (max_mm, or the
// largest distance when that is 0).
struct BodyViewsLayout {
    int width = 0, height = 0;
    int front_w = 0, side_w = 0;
    int legend_x = 0, legend_y = 0, legend_w = 0, legend_h = 0;  // legend_w = 0: no legend
    double max_mm = 0;
};
BodyViewsLayout body_views_layout(const BodyPicture& picture);

// Several bodies side by side (front views), each with a caption, on one image.
Image render_lineup(const std::vector<std::span<const Vec3>>& bodies, std::span<const Triangle> triangles,
                    const std::vector<std::string>& captions, const std::string& title, int height_px = 720);

}  // namespace pneuma::baker
