// pneuma-bake compact MODEL.pnml --out OUT.pnml: a learned model with its components stored as
// packed integers (.pnml version 2, model_compact.hpp), and what the rounding cost.
#include <cstdio>
#include <string>

#include "commands.hpp"
#include "progress_bar.hpp"
#include "pneuma/baker/io.hpp"
#include "pneuma/baker/model_compact.hpp"
#include "pneuma/baker/model_file.hpp"

namespace pneuma::tool {

int cmd_compact(const Args& args) {
    const char* usage =
        "usage: pneuma-bake compact MODEL.pnml --out OUT.pnml [--bits B] [--quiet]\n"
        "  stores the breathing components G_m as integers of at most B bits (2..16, default 14) times a step\n"
        "  per component (.pnml version 2; docs/format.md), each triangle in as few bits as it needs; prints\n"
        "  the largest change of a stored entry. Everything else in the model is kept as it is.";
    std::string in, out;
    uint32_t bits = baker::kCompactBitsDefault;
    bool quiet = false;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string& a = args[i];
        double v = 0;
        if (a == "--out" && i + 1 < args.size()) out = args[++i];
        else if (a == "--bits" && i + 1 < args.size() && parse_number(args[i + 1], v) && v >= 2 && v <= 16 && v == (int)v) bits = (uint32_t)v, ++i;
        else if (a == "--quiet") quiet = true;
        else if (a.rfind("--", 0) != 0 && in.empty()) in = a;
        else return fail("compact: bad or incomplete argument '" + a + "'\n" + usage);
    }
    if (in.empty() || out.empty()) return fail(std::string("compact: MODEL.pnml and --out are required\n") + usage);
    baker::AlignedBytes bytes;
    if (baker::Status s = baker::read_file(in, bytes); !s) return fail(s.message());
    baker::LearnedModel model;
    if (baker::Status s = baker::read_model(bytes.span(), in, model); !s) return fail(s.message());
    baker::CompactReport r;
    if (baker::Status s = baker::compact_model(model, bits, &r); !s) return fail(s.message());
    std::vector<uint8_t> packed;
    if (baker::Status s = baker::write_model(model, packed); !s) return fail(s.message());
    if (baker::Status s = baker::write_file_atomic(out, std::span<const uint8_t>(packed.data(), packed.size())); !s) return fail(s.message());
    if (!quiet) {
        std::printf("components: %u x %zu triangles, %u-bit integers: %llu bytes (float32: %llu)\n", model.basis_count,
                    model.mesh.triangle_count(), bits, (unsigned long long)r.packed_bytes, (unsigned long long)r.float_bytes);
        std::printf("stored entries: largest change %.3g (%.3g of the component's largest entry); largest |change of G_m| %.3g (|G_m| = 1)\n",
                    r.max_abs_error, r.max_relative_error, r.max_norm_error);
        std::printf("wrote %s (%zu bytes, from %zu)\n", out.c_str(), packed.size(), bytes.size());
    }
    return 0;
}

}  // namespace pneuma::tool
