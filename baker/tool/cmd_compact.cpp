// pneuma-bake compact MODEL.pnml --out OUT.pnml: a learned model with its components stored as
// packed integers (.pnml version 2, model_compact.hpp), and what the rounding cost.
#include <cstdio>
#include <memory>
#include <string>

#include "commands.hpp"
#include "pneuma/baker/io.hpp"
#include "pneuma/baker/model_compact.hpp"
#include "pneuma/baker/model_file.hpp"

namespace pneuma::tool {

namespace {

struct CompactArgs {
    std::string in, out;
    uint32_t bits = baker::kCompactBitsDefault;
    bool quiet = false;
};

int run_compact(const CompactArgs& a) {
    baker::AlignedBytes bytes;
    if (baker::Status s = baker::read_file(a.in, bytes); !s) return fail(s.message());
    baker::LearnedModel model;
    if (baker::Status s = baker::read_model(bytes.span(), a.in, model); !s) return fail(s.message());
    baker::CompactReport r;
    if (baker::Status s = baker::compact_model(model, a.bits, &r); !s) return fail(s.message());
    std::vector<uint8_t> packed;
    if (baker::Status s = baker::write_model(model, packed); !s) return fail(s.message());
    if (baker::Status s = baker::write_file_atomic(a.out, std::span<const uint8_t>(packed.data(), packed.size())); !s) return fail(s.message());
    if (!a.quiet) {
        std::printf("components: %u x %zu triangles, %u-bit integers: %llu bytes (float32: %llu)\n", model.basis_count,
                    model.mesh.triangle_count(), a.bits, (unsigned long long)r.packed_bytes, (unsigned long long)r.float_bytes);
        std::printf("stored entries: largest change %.3g (%.3g of the component's largest entry); largest |change of G_m| %.3g (|G_m| = 1)\n",
                    r.max_abs_error, r.max_relative_error, r.max_norm_error);
        std::printf("wrote %s (%zu bytes, from %zu)\n", a.out.c_str(), packed.size(), bytes.size());
    }
    return 0;
}

}  // namespace

Runner cmd_compact(CLI::App& app) {
    app.description(
        "store a model's components as packed integers (.pnml version 2, about 40% of the size)\n\n"
        "Rounds the breathing components G_m to integers of at most B bits times a step per component\n"
        "(max|G_m| / (2^(B-1) - 1)) and stores each triangle in as few bits as its nine integers need\n"
        "(docs/format.md, GBPK); everything else in the model is kept as it is. Prints the largest change of a\n"
        "stored entry. bake, reconstruct, info and demo read both versions.\n");
    auto a = std::make_shared<CompactArgs>();
    app.add_option("model", a->in, "the learned model (pneuma-bake learn)")->type_name("MODEL.pnml")->required();
    app.add_option("--out", a->out, "the compact model to write")->type_name("OUT.pnml")->required();
    app.add_option("--bits", a->bits, "bits of the largest integer (error per entry: max|G_m| / (2^B - 2))")
        ->type_name("B")
        ->check(CLI::Range(2, 16).description("in [2, 16]"))
        ->capture_default_str();
    app.add_flag("--quiet", a->quiet, "print nothing");
    return [a] { return run_compact(*a); };
}

}  // namespace pneuma::tool
