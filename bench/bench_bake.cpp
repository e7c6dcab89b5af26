// Bake speed (issue 5: a 50,000-vertex character in under 60 s): a procedural humanoid with a
// topology different from the model's template, written as OBJ, then the whole bake_to_files
// (import, align, fit, transfer, calibrate, normals, write .pnb and .glb) timed. Prints the
// report and seconds. usage: pneuma_bench_bake [MIN_VERTICES] [OUT_DIR] [TEMPLATE_SEGMENTS]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "pneuma/baker/bake.hpp"
#include "pneuma/baker/io.hpp"

using namespace pneuma::baker;

int main(int argc, char** argv) {
    const uint32_t want = argc > 1 ? (uint32_t)std::atoi(argv[1]) : 50000;
    const std::filesystem::path dir = argc > 2 ? argv[2] : std::filesystem::temp_directory_path();
    SyntheticModelOptions mo;
    mo.segments = argc > 3 ? (uint32_t)std::atoi(argv[3]) : 24;
    const BreathingModelView model = make_synthetic_model(mo);
    std::printf("model template: %zu vertices, %u components\n", model.vertices.size() / 3, model.basis_count);
    SyntheticModelOptions so;
    so.torso_scale_x = 1.06f;
    so.arm_down_deg = 35.f;
    BreathingModelView body;
    for (so.segments = 24;; so.segments += 4) {
        body = make_synthetic_model(so);
        if (body.vertices.size() / 3 >= want) break;
    }
    std::string obj = "o body\n";
    char line[96];
    for (size_t v = 0; v < body.vertices.size() / 3; ++v) {
        std::snprintf(line, sizeof line, "v %.6f %.6f %.6f\n", body.vertices[v * 3], body.vertices[v * 3 + 1], body.vertices[v * 3 + 2]);
        obj += line;
    }
    for (size_t t = 0; t < body.triangles.size(); t += 3) {
        std::snprintf(line, sizeof line, "f %u %u %u\n", body.triangles[t] + 1, body.triangles[t + 1] + 1, body.triangles[t + 2] + 1);
        obj += line;
    }
    const std::string in = (dir / "pneuma_bench_bake.obj").string();
    if (Status s = write_file_atomic(in, obj); !s) return std::fprintf(stderr, "%s\n", s.message().c_str()), 1;
    BakeOutputs outs;
    outs.pnb = (dir / "pneuma_bench_bake.pnb").string();
    outs.gltf = (dir / "pneuma_bench_bake.glb").string();
    BakeResult r;
    const auto t0 = std::chrono::steady_clock::now();
    if (Status s = bake_to_files(model, in, {}, {}, outs, {}, r); !s) return std::fprintf(stderr, "%s\n", s.message().c_str()), 1;
    const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("%s", r.report.text().c_str());
    std::printf("bake_to_files: %zu vertices, %zu triangles: %.2f s (bake_character %.2f s; target < 60 s)\n", body.vertices.size() / 3,
                body.triangles.size() / 3, sec, r.report.seconds);
    std::filesystem::remove(in);
    return sec < 60 ? 0 : 2;
}
