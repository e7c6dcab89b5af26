// The training report: statistics JSON (also stored in the model), summary text, figures 10-12.
#include "pneuma/baker/training_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "pneuma/baker/io.hpp"
#include "svg.hpp"

namespace pneuma::baker {
namespace {

const char* sex_name(Sex s) { return s == Sex::male ? "male" : "female"; }
const char* bin_state(uint32_t s) {
    static const char* names[] = {"data", "sparse", "interpolated", "outside"};
    return s <= PN_BIN_OUTSIDE ? names[s] : "?";
}
double round6(double x) { return std::round(x * 1e6) / 1e6; }

nlohmann::json stats_json(const LearnReport& r, const LearnOptions* opt) {
    nlohmann::json j;
    j["generator"] = "pneuma-bake learn";
    j["corpus"] = {{"subjects", r.subjects}, {"male_subjects", r.subjects_by_sex[0]}, {"female_subjects", r.subjects_by_sex[1]}, {"scans", r.scans},
                   {"vertices", r.vertices}, {"triangles", r.triangles}, {"parts", r.parts}};
    if (opt)
        j["settings"] = {{"components", opt->components}, {"beta", opt->beta}, {"pose_components", opt->pose_components},
                         {"pose_min_correlation", opt->pose_min_correlation}, {"type_bins", opt->type_bins},
                         {"min_trials_per_bin", opt->min_trials_per_bin}, {"min_scans_per_trial", opt->min_scans_per_trial},
                         {"chest_stomach_plane", opt->chest_stomach_plane}};
    nlohmann::json comps = nlohmann::json::array();
    double cum = 0;
    for (size_t m = 0; m < r.component_variance.size(); ++m) {
        const double share = r.total_variance > 0 ? r.component_variance[m] / r.total_variance : 0;
        const double pca = r.total_variance > 0 && m < r.eigenvalues.size() ? r.eigenvalues[m] / r.total_variance : 0;
        cum += share;
        comps.push_back({{"component", m + 1}, {"variance_explained", round6(share)}, {"cumulative", round6(cum)},
                         {"pca_variance_explained", round6(pca)}});
    }
    j["breathing_components"] = comps;
    j["variance_explained_total"] = round6(cum);
    const PlaneReport& pl = r.plane;
    j["components_1_2"] = {{"chest_stomach_plane", pl.applied},
                           {"note", pl.applied ? "components 1-2 span the chest and stomach directions fitted to the trials' types; 3.. are principal components off that plane"
                                               : (pl.note.empty() ? "plain principal components" : pl.note)},
                           {"trials", pl.trials},
                           {"type_range", {round6(pl.type_min), round6(pl.type_max)}},
                           {"chest_stomach_angle_deg", round6(pl.chest_stomach_angle_deg)},
                           {"angle_to_pca_1_2_deg", round6(pl.pca_angle_deg)},
                           {"variance_explained", round6(pl.variance_explained)},
                           {"pca_1_2_variance_explained", round6(pl.pca_variance_explained)}};
    nlohmann::json trials = nlohmann::json::array();
    for (const TrialReport& t : r.trials) {
        nlohmann::json e = {{"subject", t.subject}, {"sex", sex_name(t.sex)}, {"trial", t.trial}, {"scans", t.scans}, {"used", t.used},
                            {"v_range_l", {round6(t.v_min), round6(t.v_max)}}};
        if (t.used) {
            e["type"] = round6(t.type);
            e["type_unclamped"] = round6(t.type_raw);
            e["chest_dv_l"] = round6(t.chest_dv_l);
            e["stomach_dv_l"] = round6(t.stomach_dv_l);
            e["bin"] = t.bin;
            e["r2_b1"] = round6(t.r2_first);
        } else {
            e["note"] = t.note;
        }
        trials.push_back(e);
    }
    j["trials"] = trials;
    nlohmann::json bins = nlohmann::json::array();
    for (const pn_model_type_bin& b : r.bins)
        bins.push_back({{"s", {round6(b.s_lo), round6(b.s_hi)}}, {"trials", b.trial_count}, {"state", bin_state(b.state)}, {"s_mean", round6(b.s_mean)}});
    j["type_bins"] = bins;
    nlohmann::json pose = nlohmann::json::array();
    for (size_t n = 0; n < r.pose_correlation.size(); ++n)
        pose.push_back({{"component", n + 1}, {"variance_rad2", round6(r.pose_eigenvalues[n])}, {"volume_correlation", round6(r.pose_correlation[n])}, {"kept", (bool)r.pose_kept[n]}});
    j["pose_components"] = pose;
    nlohmann::json sexes;
    for (int g = 0; g < 2; ++g) {
        nlohmann::json reg = nlohmann::json::array();
        for (size_t n = 0; n < r.pose_correlation.size(); ++n)
            reg.push_back({{"intercept", round6(r.pose_regression[g].size() > n ? r.pose_regression[g][n] : 0)},
                           {"slope_per_l", round6(r.pose_regression[g].size() > r.pose_correlation.size() + n ? r.pose_regression[g][r.pose_correlation.size() + n] : 0)}});
        sexes[g ? "female" : "male"] = {{"subjects", r.subjects_by_sex[g]},
                                        {"mean_type", round6(r.mean_type_by_sex[g])},
                                        {"mean_trial_volume_range_l", round6(r.mean_volume_range_by_sex[g])},
                                        {"pose_regression", reg},
                                        {"largest_part_rotation_deg_per_l", round6(r.pose_degrees_per_litre[g])}};
    }
    j["gender"] = sexes;
    j["signal_components"] = r.signal_components;
    j["weaknesses"] = r.weaknesses;
    j["warnings"] = r.warnings;
    return j;
}

std::string fmt(const char* f, double a) {
    char b[64];
    std::snprintf(b, sizeof(b), f, a);
    return b;
}

}  // namespace

std::string training_metadata_json(const LearnReport& report, const LearnOptions& options) { return stats_json(report, &options).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace); }

std::string training_summary(const LearnReport& r, const LearnedModel& m) {
    std::string o;
    o += "Pneuma breathing model: training summary\n\n";
    o += "corpus: " + std::to_string(r.subjects) + " subjects (" + std::to_string(r.subjects_by_sex[0]) + " male, " + std::to_string(r.subjects_by_sex[1]) +
         " female), " + std::to_string(r.scans) + " scans, template " + std::to_string(r.vertices) + " vertices / " + std::to_string(r.triangles) +
         " triangles / " + std::to_string(r.parts) + " parts\n";
    o += "breathing components: " + std::to_string(m.basis_count) + " explain " + fmt("%.1f", 100.0 * m.variance_explained) + "% of the variance\n  per component (%):";
    for (size_t k = 0; k < m.components.size() && k < 20; ++k) o += " " + fmt("%.1f", 100.0 * m.components[k].variance_explained);
    o += "\n  correlation with volume:";
    for (size_t k = 0; k < m.components.size() && k < 8; ++k) o += " " + fmt("%+.2f", m.components[k].volume_correlation);
    o += "\n  above the scan-noise floor: " + std::to_string(r.signal_components) + " of " + std::to_string(m.basis_count) + " components";
    if (r.plane.applied)
        o += "\n  components 1-2: the chest and stomach directions fitted to " + std::to_string(r.plane.trials) + " trials' types (" +
             fmt("%.2f", r.plane.type_min) + " .. " + fmt("%.2f", r.plane.type_max) + "), " + fmt("%.1f", r.plane.chest_stomach_angle_deg) +
             " deg apart; " + fmt("%.1f", 100.0 * r.plane.variance_explained) + "% of the variance (PCA components 1-2: " +
             fmt("%.1f", 100.0 * r.plane.pca_variance_explained) + "%, " + fmt("%.1f", r.plane.pca_angle_deg) + " deg from the plane)";
    else
        o += "\n  components 1-2: plain principal components" + (r.plane.note.empty() ? std::string() : " (" + r.plane.note + ")");
    if (!r.skipped_scans.empty()) {
        o += "\n\nSKIPPED " + std::to_string(r.skipped_scans.size()) + " unusable scans (--skip-bad; all in report.json):";
        for (size_t i = 0; i < r.skipped_scans.size() && i < 100; ++i) o += "\n  " + r.skipped_scans[i].file + ": " + r.skipped_scans[i].reason;
        if (r.skipped_scans.size() > 100) o += "\n  ... and " + std::to_string(r.skipped_scans.size() - 100) + " more";
    }
    if (!r.weaknesses.empty()) {
        o += "\n\nTHE MODEL IS WEAK:";
        for (const std::string& w : r.weaknesses) o += "\n  - " + w;
    }
    o += "\n\ntrials (breathing type s = chest share of the predicted volume change, maximum exhale to maximum inhale):\n";
    o += "  subject        sex     trial        scans  v range (L)      s      bin\n";
    for (const TrialReport& t : r.trials) {
        char line[256];
        if (t.used)
            std::snprintf(line, sizeof(line), "  %-14s %-7s %-12s %5u  %+5.2f .. %+5.2f  %5.2f  %3u\n", t.subject.c_str(), sex_name(t.sex), t.trial.c_str(), t.scans, t.v_min, t.v_max, t.type, t.bin);
        else
            std::snprintf(line, sizeof(line), "  %-14s %-7s %-12s %5u  not used: %s\n", t.subject.c_str(), sex_name(t.sex), t.trial.c_str(), t.scans, t.note.c_str());
        o += line;
    }
    o += "\ntype bins:\n";
    for (const pn_model_type_bin& b : r.bins) {
        char line[128];
        std::snprintf(line, sizeof(line), "  [%.2f, %.2f)  %3u trials  %s\n", b.s_lo, b.s_hi, b.trial_count, bin_state(b.state));
        o += line;
    }
    o += "weight table: " + std::to_string(m.table_header.s_knots) + " knots over s in [" + fmt("%.2f", m.table_header.s_min) + ", " + fmt("%.2f", m.table_header.s_max) +
         "], v in [" + fmt("%.2f", m.table_header.v_min) + ", " + fmt("%.2f", m.table_header.v_max) + "] L\n";
    o += "\npose components (correlation with volume):";
    for (size_t n = 0; n < r.pose_correlation.size(); ++n) o += " " + fmt("%+.2f", r.pose_correlation[n]) + (r.pose_kept[n] ? "*" : "");
    o += "   (* kept)\n";
    o += "gender: male mean type " + fmt("%.2f", r.mean_type_by_sex[0]) + ", female " + fmt("%.2f", r.mean_type_by_sex[1]) + "; breathing pose, largest part rotation per litre: male " +
         fmt("%.2f", r.pose_degrees_per_litre[0]) + " deg, female " + fmt("%.2f", r.pose_degrees_per_litre[1]) + " deg\n";
    o += "\ntime: scans " + fmt("%.1f", r.seconds_scans) + " s, PCA " + fmt("%.1f", r.seconds_pca) + " s, model " + fmt("%.1f", r.seconds_model) + " s, total " +
         fmt("%.1f", r.seconds_total) + " s; shape matrix " + std::to_string(r.s_matrix_bytes >> 20) + " MiB" +
         (r.s_matrix_spilled ? " (in a mapped temporary file)" : "") + "\n";
    if (!r.warnings.empty()) {
        o += "\nwarnings:\n";
        for (const std::string& w : r.warnings) o += "  - " + w + "\n";
    }
    return o;
}

Status write_bad_scans(const std::vector<BadScan>& bad, const std::string& path) {
    const std::filesystem::path dir = std::filesystem::path(path).parent_path();
    std::error_code ec;
    if (!dir.empty()) std::filesystem::create_directories(dir, ec);
    if (ec) return Status::error(dir.string() + ": cannot create the report directory: " + ec.message());
    // Written entry by entry (no JSON tree): the list may have as many entries as the manifest.
    auto str = [](const std::string& x) { return nlohmann::json(x).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace); };
    std::string o = "{\"generator\": \"pneuma-bake learn\",\n \"bad_scans\": [";
    size_t estimate = 64;
    for (const BadScan& b : bad) estimate += b.file.size() + b.reason.size() + 64;
    o.reserve(estimate);
    for (size_t i = 0; i < bad.size(); ++i)
        o += std::string(i ? "," : "") + "\n  {\"index\": " + std::to_string(bad[i].index) + ", \"file\": " + str(bad[i].file) +
             ", \"reason\": " + str(bad[i].reason) + "}";
    o += "\n ]\n}\n";
    return write_file_atomic(path, o);
}

Status write_training_report(const LearnReport& r, const LearnedModel& m, const std::string& dir) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) return Status::error(dir + ": cannot create the report directory: " + ec.message());
    nlohmann::json j = stats_json(r, nullptr);
    j["timing_s"] = {{"scans", r.seconds_scans}, {"pca", r.seconds_pca}, {"model", r.seconds_model}, {"total", r.seconds_total}};
    j["memory"] = {{"shape_matrix_bytes", r.s_matrix_bytes}, {"shape_matrix_in_temporary_file", r.s_matrix_spilled}, {"eq5_factor_nonzeros", r.factor_nonzeros}};
    nlohmann::json rows = nlohmann::json::array();
    for (const ScanRow& s : r.scan_rows) rows.push_back({{"trial", s.trial}, {"v", s.v}, {"b", s.b}, {"p", s.p}});
    j["scans"] = rows;
    nlohmann::json skipped = nlohmann::json::array();
    for (const BadScan& b : r.skipped_scans) skipped.push_back({{"index", b.index}, {"file", b.file}, {"reason", b.reason}});
    j["skipped_scans"] = skipped;  // left out by --skip-bad (docs/reliability.md)
    j["timing_s"]["check"] = r.seconds_check;
    if (Status s = write_file_atomic(dir + "/report.json", j.dump(1, ' ', false, nlohmann::json::error_handler_t::replace)); !s) return s;
    if (Status s = write_file_atomic(dir + "/summary.txt", training_summary(r, m)); !s) return s;

    // Figure 10: b_1 against v for single trials, with their eq. 7 lines.
    {
        std::vector<size_t> chosen;
        std::vector<size_t> order;
        for (size_t t = 0; t < r.trials.size(); ++t)
            if (r.trials[t].used) order.push_back(t);
        // spread over types: sort by type, take up to six evenly
        std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return r.trials[a].type < r.trials[b].type; });
        const size_t k = std::min<size_t>(6, order.size());
        for (size_t i = 0; i < k; ++i) chosen.push_back(order[k > 1 ? i * (order.size() - 1) / (k - 1) : 0]);
        std::vector<svg::Panel> panels;
        for (size_t t : chosen) {
            const TrialReport& tr = r.trials[t];
            svg::Panel p(tr.subject + " / " + tr.trial + fmt(" (s = %.2f)", tr.type), "volume change v (L)", "b1");
            std::vector<double> x, y;
            for (const ScanRow& s : r.scan_rows)
                if (s.trial == t) x.push_back(s.v), y.push_back(s.b[0]);
            const svg::Color c = svg::type_color(tr.type);
            p.points(x, y, c, 3);
            const size_t M = tr.w.size() / 2;
            p.line({tr.v_min, tr.v_max}, {tr.w[0] + tr.w[M] * tr.v_min, tr.w[0] + tr.w[M] * tr.v_max}, c, 2);
            panels.push_back(std::move(p));
        }
        if (Status s = write_file_atomic(dir + "/fig10_coefficient_vs_volume.svg", svg::document("Figure 10: first breathing coefficient against volume, per trial", panels, 3)); !s)
            return s;
    }
    // Figure 11: the aggregate linear model of b_1 per type bin.
    {
        svg::Panel p("Aggregate linear models of b1 per type bin", "volume change v (L)", "b1");
        const pn_weight_table_header& h = m.table_header;
        const uint32_t M = m.basis_count;
        for (uint32_t k = 0; k < h.s_knots; ++k) {
            const double s = h.s_min + (h.s_max - h.s_min) * k / double(h.s_knots - 1);
            const double a = m.table[(size_t(k) * M) * 2], b = m.table[(size_t(k) * M) * 2 + 1];
            bool weak = false;
            for (const pn_model_type_bin& bin : m.bins)
                if (s >= bin.s_lo && s < bin.s_hi) weak = bin.state != PN_BIN_DATA;
            p.line({h.v_min, h.v_max}, {a + b * h.v_min, a + b * h.v_max}, svg::type_color(s), 2, weak);
            p.legend(fmt("s = %.2f", s) + (weak ? " (sparse/interpolated)" : ""), svg::type_color(s));
        }
        if (Status s = write_file_atomic(dir + "/fig11_slopes_per_type.svg", svg::document("Figure 11: shape against volume and breathing type (first component)", {p}, 1, 560, 420)); !s)
            return s;
    }
    // Figure 12: w_m(s, v) for the first four components.
    {
        std::vector<svg::Panel> panels;
        const pn_weight_table_header& h = m.table_header;
        std::vector<double> w(m.basis_count);
        for (uint32_t comp = 0; comp < std::min<uint32_t>(4, m.basis_count); ++comp) {
            svg::Panel p("w" + std::to_string(comp + 1) + "(s, v)", "volume change v (L)", "w" + std::to_string(comp + 1));
            for (int q = 0; q <= 10; ++q) {
                const double s = h.s_min + (h.s_max - h.s_min) * q / 10.0;
                std::vector<double> x, y;
                for (int i = 0; i <= 20; ++i) {
                    const double v = h.v_min + (h.v_max - h.v_min) * i / 20.0;
                    model_weights(m, s, v, w.data());
                    x.push_back(v);
                    y.push_back(w[comp]);
                }
                p.line(x, y, svg::type_color(s), 1.5);
            }
            panels.push_back(std::move(p));
        }
        if (Status s = write_file_atomic(dir + "/fig12_weight_functions.svg", svg::document("Figure 12: w_m(s, v); colour = breathing type (blue stomach, red chest)", panels, 2)); !s)
            return s;
    }
    {
        svg::Panel p("Breathing PCA", "component", "variance explained (%)");
        std::vector<double> x, y, cum;
        double c = 0;
        for (size_t k = 0; k < m.components.size(); ++k) {
            x.push_back(double(k + 1));
            y.push_back(100.0 * m.components[k].variance_explained);
            c += 100.0 * m.components[k].variance_explained;
            cum.push_back(c);
        }
        p.bars(x, y, 0.7, svg::Color{90, 110, 170});
        p.line(x, cum, svg::Color{200, 60, 40}, 2);
        p.legend("per component", svg::Color{90, 110, 170});
        p.legend("cumulative", svg::Color{200, 60, 40});
        if (Status s = write_file_atomic(dir + "/variance_explained.svg", svg::document("Variance explained per breathing component", {p}, 1, 560, 360)); !s) return s;
    }
    return {};
}

}  // namespace pneuma::baker
