// The .pnb: metadata (character, units, the normalised frame the deltas are in, provenance,
// bake settings), then write_baked (sparsify, order by importance, quantize, checksum); int16
// storage unless its error bound exceeds the quantization tolerance.
#include <nlohmann/json.hpp>

#include "context.hpp"

namespace pneuma::baker::bake {

namespace {

std::string metadata(const Context& cx) {
    const BakeReport& rep = cx.out.report;
    const CharacterFrame& f = cx.ch.frame;
    nlohmann::ordered_json meta;
    meta["character"] = cx.ch.source;
    meta["units"] = {{"length", "m"}, {"volume", "L"}};
    // Deltas are in the normalised frame (metres, +Y up, +Z forward): normalised = scale * R * file.
    meta["frame"] = {{"file_units_per_metre", f.scale > 0 ? 1.0 / f.scale : 1.0},
                     {"file_up", axis_name(f.file_up)},
                     {"file_forward", axis_name(f.file_forward)},
                     {"rotation_column_major", f.rotation}};
    meta["provenance"] = cx.model.provenance;
    meta["model"] = cx.model.name;
    meta["bake"] = {{"path", rep.path}, {"alignment", rep.alignment}, {"measurement", rep.measurement}, {"table", rep.table},
                    {"calibrated", cx.o.calibrate}, {"sparsity_tolerance_m", cx.o.sparsity_tolerance_m},
                    {"quantization_tolerance_m", cx.o.quantization_tolerance_m},
                    {"compressed", rep.compressed}, {"model_components", rep.model_basis_count},
                    {"compression_tolerance_m", rep.compressed ? cx.o.compress_tolerance_m : 0.f},
                    {"compression_error_m", rep.compression_error_mm * 1e-3}};
    meta["vertex_order"] = "flattened character order (docs/characters.md)";
    return meta.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace

Status write_asset(Context& cx) {
    if (cx.cancelled(0.9f, "write")) return cx.cancel();
    RawBaked& raw = cx.out.raw;
    BakeReport& rep = cx.out.report;
    raw.rest_volume_l = (float)cx.surface.v0;
    raw.metadata_json = metadata(cx);
    BakeWriteOptions wo;
    wo.storage = PN_STORAGE_INT16;
    wo.sparsity_tolerance_m = cx.o.sparsity_tolerance_m;
    wo.order_by_importance = !rep.compressed;  // principal bases are already in energy order
    BakeWriteStats st;
    if (Status s = write_baked(raw, wo, cx.out.pnb, &st); !s) return Status::error(cx.at + s.message());
    if (st.max_quantization_error_m > cx.o.quantization_tolerance_m) {
        wo.storage = PN_STORAGE_FLOAT32;
        rep.notes.push_back("int16 storage would exceed the quantization tolerance; float32 used");
        if (Status s = write_baked(raw, wo, cx.out.pnb, &st); !s) return Status::error(cx.at + s.message());
    }
    rep.storage = wo.storage;
    rep.affected_count = st.affected_count;
    rep.basis_count = (uint32_t)raw.bases.size();
    rep.max_quantization_error_m = st.max_quantization_error_m;
    rep.lod_error_mm = st.drop_error_mm;
    cx.out.basis_order = st.basis_order;
    // The maps to the model's components follow the written order.
    auto reorder = [&](std::vector<std::vector<double>>& rows) {
        std::vector<std::vector<double>> r(st.basis_order.size());
        for (size_t i = 0; i < r.size(); ++i) r[i] = rows[st.basis_order[i]];
        rows = std::move(r);
    };
    reorder(cx.out.basis_from_model);
    reorder(cx.out.weights_from_model);
    return {};
}

}  // namespace pneuma::baker::bake
