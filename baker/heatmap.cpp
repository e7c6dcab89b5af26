// Heat-map PNGs for the bake report (bake.hpp): the character in orthographic front and side
// views, coloured by the displacement magnitude, software-rasterised with a depth buffer.
#include <algorithm>
#include <cmath>
#include <vector>

#include "pneuma/baker/bake.hpp"
#include "pneuma/baker/io.hpp"

#define STB_IMAGE_WRITE_IMPLEMENTATION
#define STBI_WRITE_NO_STDIO
#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wunused-function"
#endif
#include <stb/stb_image_write.h>
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

namespace pneuma::baker {

namespace {

// Blue -> cyan -> green -> yellow -> red.
void colormap(float t, float rgb[3]) {
    t = std::clamp(t, 0.f, 1.f);
    static const float k[5][3] = {{0.15f, 0.25f, 0.9f}, {0.1f, 0.8f, 0.9f}, {0.2f, 0.85f, 0.3f}, {0.95f, 0.85f, 0.15f}, {0.9f, 0.15f, 0.1f}};
    const float u = t * 4.f;
    const int i = std::min(3, (int)u);
    const float f = u - i;
    for (int c = 0; c < 3; ++c) rgb[c] = k[i][c] + f * (k[i + 1][c] - k[i][c]);
}

void append(void* ctx, void* data, int size) {
    auto* v = (std::vector<uint8_t>*)ctx;
    v->insert(v->end(), (uint8_t*)data, (uint8_t*)data + size);
}

}  // namespace

Status write_heatmap_png(const std::string& path, const Character& c, const std::vector<float>& delta, float max_mm, int height) {
    const uint32_t N = c.vertex_count();
    if (delta.size() != size_t(N) * 3) return Status::error(path + ": heat map: one delta per vertex expected");
    if (height < 32 || height > 4096) return Status::error(path + ": heat map: height must be 32 .. 4096 pixels");
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (uint32_t v = 0; v < N; ++v)
        for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], c.positions[v * 3 + k]), hi[k] = std::max(hi[k], c.positions[v * 3 + k]);
    const float ext_y = std::max(hi[1] - lo[1], 1e-6f);
    const int pad = height / 32;
    const float scale = (float)(height - 2 * pad) / ext_y;
    // Views: front (u = x, depth +z) and side (u = -z, depth +x), next to each other.
    const int w_front = (int)std::ceil((hi[0] - lo[0]) * scale) + 2 * pad, w_side = (int)std::ceil((hi[2] - lo[2]) * scale) + 2 * pad;
    const int W = w_front + w_side, H = height;
    std::vector<uint8_t> img(size_t(W) * H * 3, 255);
    std::vector<float> depth(size_t(W) * H, -INFINITY);
    std::vector<float> mag(N);
    for (uint32_t v = 0; v < N; ++v)
        mag[v] = std::sqrt(delta[v * 3] * delta[v * 3] + delta[v * 3 + 1] * delta[v * 3 + 1] + delta[v * 3 + 2] * delta[v * 3 + 2]) * 1e3f;
    const float mx = max_mm > 0 ? max_mm : std::max(1e-6f, *std::max_element(mag.begin(), mag.end()));
    for (int view = 0; view < 2; ++view) {
        const int x0 = view == 0 ? 0 : w_front;
        auto project = [&](uint32_t v, float& px, float& py, float& pz) {
            const float* p = &c.positions[size_t(v) * 3];
            if (view == 0) px = x0 + pad + (p[0] - lo[0]) * scale, pz = p[2];
            else px = x0 + pad + (hi[2] - p[2]) * scale, pz = p[0];
            py = pad + (hi[1] - p[1]) * scale;
        };
        for (size_t t = 0; t + 2 < c.indices.size(); t += 3) {
            float X[3], Y[3], Z[3];
            for (int k = 0; k < 3; ++k) project(c.indices[t + k], X[k], Y[k], Z[k]);
            const float area = (X[1] - X[0]) * (Y[2] - Y[0]) - (X[2] - X[0]) * (Y[1] - Y[0]);
            if (std::fabs(area) < 1e-12f) continue;
            // Shading from the face normal against the view direction.
            const float* a = &c.positions[size_t(c.indices[t]) * 3];
            const float* b = &c.positions[size_t(c.indices[t + 1]) * 3];
            const float* d = &c.positions[size_t(c.indices[t + 2]) * 3];
            const float e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, e2[3] = {d[0] - a[0], d[1] - a[1], d[2] - a[2]};
            float n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
            const float nl = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
            const float facing = nl > 0 ? std::fabs(view == 0 ? n[2] : n[0]) / nl : 1.f;
            const float shade = 0.45f + 0.55f * facing;
            const int bx0 = std::max(x0, (int)std::floor(std::min({X[0], X[1], X[2]}))), bx1 = std::min(x0 + (view == 0 ? w_front : w_side) - 1, (int)std::ceil(std::max({X[0], X[1], X[2]})));
            const int by0 = std::max(0, (int)std::floor(std::min({Y[0], Y[1], Y[2]}))), by1 = std::min(H - 1, (int)std::ceil(std::max({Y[0], Y[1], Y[2]})));
            for (int py = by0; py <= by1; ++py)
                for (int px = bx0; px <= bx1; ++px) {
                    const float sx = px + 0.5f, sy = py + 0.5f;
                    const float w0 = ((X[1] - sx) * (Y[2] - sy) - (X[2] - sx) * (Y[1] - sy)) / area;
                    const float w1 = ((X[2] - sx) * (Y[0] - sy) - (X[0] - sx) * (Y[2] - sy)) / area;
                    const float w2 = 1.f - w0 - w1;
                    if (w0 < 0 || w1 < 0 || w2 < 0) continue;
                    const float z = w0 * Z[0] + w1 * Z[1] + w2 * Z[2];
                    float& dz = depth[size_t(py) * W + px];
                    if (z <= dz) continue;
                    dz = z;
                    const float m = w0 * mag[c.indices[t]] + w1 * mag[c.indices[t + 1]] + w2 * mag[c.indices[t + 2]];
                    float rgb[3];
                    colormap(m / mx, rgb);
                    uint8_t* o = &img[(size_t(py) * W + px) * 3];
                    for (int k = 0; k < 3; ++k) o[k] = (uint8_t)std::lround(255.f * std::clamp(rgb[k] * shade, 0.f, 1.f));
                }
        }
    }
    // Colour bar on the left edge: 0 at the bottom, max at the top.
    for (int py = pad; py < H - pad; ++py) {
        float rgb[3];
        colormap(1.f - (float)(py - pad) / std::max(1, H - 2 * pad - 1), rgb);
        for (int px = 0; px < std::max(2, pad / 2); ++px)
            for (int k = 0; k < 3; ++k) img[(size_t(py) * W + px) * 3 + k] = (uint8_t)std::lround(255.f * rgb[k]);
    }
    std::vector<uint8_t> png;
    if (!stbi_write_png_to_func(&append, &png, W, H, 3, img.data(), W * 3)) return Status::error(path + ": PNG encoding failed");
    return write_file_atomic(path, png);
}

}  // namespace pneuma::baker
