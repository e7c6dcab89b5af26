// The bake report (BakeReport::json, ::text): its headline is what was measured on the
// character's own mesh; the fitted proxy's figures appear, labelled, only where the proxy stood in.
#include <cstdio>
#include <nlohmann/json.hpp>

#include "pneuma/baker/bake.hpp"

namespace pneuma::baker {

std::string BakeReport::json() const {
    nlohmann::ordered_json j;
    j["model"] = model;
    j["character"] = character;
    j["path"] = path;
    j["alignment"] = alignment;
    j["joint_convention"] = joint_convention;
    j["measurement"] = measurement;
    j["table"] = table;
    j["vertex_count"] = vertex_count;
    j["affected_count"] = affected_count;
    j["basis_count"] = basis_count;
    j["pose_joints"] = pose_joints;
    j["storage"] = storage == PN_STORAGE_INT16 ? "int16" : "float32";
    j["max_quantization_error_m"] = max_quantization_error_m;
    j["lod_error_mm"] = lod_error_mm;
    j["compression"] = {{"compressed", compressed},
                        {"model_components", model_basis_count},
                        {"bases", basis_count},
                        {"tolerance_mm", compression_tolerance_mm},
                        {"max_error_mm", compression_error_mm},
                        {"samples", compression_samples},
                        {"error_by_k_mm", compression_error_by_k_mm}};
    j["rest_volume_l"] = rest_volume_l;
    j["character_rest_volume_l"] = character_rest_volume_l;
    j["torso_rest_volume_l"] = torso_rest_volume_l;
    j["fidelity"] = {{"measured_on", "character"},
                     {"max_volume_error", max_volume_error},
                     {"max_chest_share_error", max_chest_share_error},
                     {"max_extremity_motion_mm", max_extremity_motion_mm},
                     {"legs_p95_mm", legs_p95_mm},
                     {"torso_max_mm", torso_max_mm},
                     {"outside_torso_ratio", outside_torso_ratio},
                     {"chest_centroid_height", chest_centroid_height},
                     {"stomach_centroid_height", stomach_centroid_height},
                     {"max_roughness_mm", max_roughness_mm},
                     {"max_displacement_mm", max_displacement_mm},
                     {"collapse_error_mm", collapse_error_mm}};
    j["fit"] = {{"torso_rms_mm", fit_rms_mm},
                {"limb_rms_mm", limb_fit_rms_mm},
                {"reverse_rms_mm", fit_reverse_rms_mm},
                {"fitted_template_rest_volume_l", proxy_rest_volume_l}};
    if (measurement != "character")
        j["proxy"] = {{"measured_on", measurement},
                      {"rest_volume_l", rest_volume_l},
                      {"max_volume_error", proxy_volume_error},
                      {"max_chest_share_error", proxy_chest_share_error}};
    j["heatmaps"] = {{"v_l", heatmap_v_l}, {"max_mm", heatmap_max_mm}};
    j["calibration"] = {{"scale_min", calibration_scale_min}, {"scale_max", calibration_scale_max}, {"correction", calibration_correction}};
    j["notes"] = notes;
    return j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

std::string BakeReport::text() const {
    char b[2600];
    const bool proxy = measurement != "character";
    std::snprintf(b, sizeof b,
                  "bake of %s onto %s\n"
                  "  path %s, alignment %s (joints: %s), calibrated on the %s, table %s\n"
                  "  %u vertices, %u affected, %u bases, %u pose joints, storage %s (quantization <= %.3g mm)\n"
                  "  measured on the character (%.3f L at rest, torso %.3f L)%s:\n"
                  "    volume change: max error %.2f%% of max(|v|, 0.5 L)\n"
                  "    chest share:   max error %.4f (|v| >= 0.5 L)\n"
                  "    head, hands, feet: max motion %.4f mm\n"
                  "    legs below the crotch: p95 %.3f mm at maximum inhale, chest breathing\n"
                  "    beyond the torso, neck and shoulders (3%% of the height away): at most %.1f%% of the torso's maximum (%.2f mm)\n"
                  "    where it moves (|delta|-weighted height in the torso, 0 bottom .. 1 top): chest breathing %.3f, stomach breathing %.3f\n"
                  "    smoothness: max |delta - mean of neighbours| %.4f mm at v_max (max displacement %.2f mm)\n"
                  "  collapse (pn_collapse, A + v B): max error %.3f mm\n"
                  "  calibration: model weights scaled by %.3g..%.3g, chest correction up to %.0f%% of the weights\n",
                  model.c_str(), character.c_str(), path.c_str(), alignment.c_str(), joint_convention.c_str(), measurement.c_str(),
                  table.c_str(), vertex_count, affected_count, basis_count, pose_joints, storage == PN_STORAGE_INT16 ? "int16" : "float32",
                  max_quantization_error_m * 1e3, character_rest_volume_l, torso_rest_volume_l,
                  proxy ? " (best measurement: its surface could not be closed, see the notes)" : "", max_volume_error * 100,
                  max_chest_share_error, max_extremity_motion_mm, legs_p95_mm, outside_torso_ratio * 100, torso_max_mm,
                  chest_centroid_height, stomach_centroid_height, max_roughness_mm, max_displacement_mm, collapse_error_mm,
                  calibration_scale_min, calibration_scale_max, calibration_correction * 100);
    std::string s = b;
    if (path == "transfer") {
        std::snprintf(b, sizeof b, "  fitted template: rest volume %.3f L (%+.1f%% of the character's), surface rms %.2f mm torso, %.2f mm limbs, %.2f mm back\n",
                      proxy_rest_volume_l, character_rest_volume_l > 0 ? 100 * (proxy_rest_volume_l / character_rest_volume_l - 1) : 0.0,
                      fit_rms_mm, limb_fit_rms_mm, fit_reverse_rms_mm);
        s += b;
    }
    if (proxy) {
        std::snprintf(b, sizeof b, "  proxy (the %s, %.3f L, what the calibration held): volume error %.2f%%, chest share error %.4f\n",
                      measurement.c_str(), rest_volume_l, proxy_volume_error * 100, proxy_chest_share_error);
        s += b;
    }
    if (heatmap_max_mm > 0) {
        std::snprintf(b, sizeof b, "  heat maps: maximum inhale v = %.2f L, colour scale 0 .. %.2f mm\n", heatmap_v_l, heatmap_max_mm);
        s += b;
    }
    if (compressed) {
        std::snprintf(b, sizeof b, "  compression: %u model components -> %u bases, max error %.4f mm (tolerance %.3f mm, %u (s, v) samples)\n",
                      model_basis_count, basis_count, compression_error_mm, compression_tolerance_mm, compression_samples);
        s += b;
    }
    s += "  level of detail (error in mm when only the first k bases are used):";
    for (size_t k = 0; k < lod_error_mm.size(); ++k) {
        std::snprintf(b, sizeof b, " k=%zu: %.3f", k, lod_error_mm[k]);
        s += b;
    }
    s += "\n";
    for (const std::string& n : notes) s += "  note: " + n + "\n";
    return s;
}

}  // namespace pneuma::baker
