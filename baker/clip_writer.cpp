// Breath clip assets (.pnc): fitting an imported recording, the writer, procedural baking,
// CSV export and the description printed by `pneuma-bake info`.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>

#include "pneuma/baker/clip.hpp"
#include "pneuma/baker/container_writer.hpp"
#include "pneuma/baker/io.hpp"

namespace pneuma::baker {
namespace {

const char* event_name(uint32_t k) {
    switch (k) {
        case PN_EVENT_INHALE: return "inhale";
        case PN_EVENT_EXHALE: return "exhale";
        case PN_EVENT_SIGH: return "sigh";
        default: return "?";
    }
}

const char* state_name(uint32_t s) {
    static const char* const names[] = {"sinusoid", "rest", "deep", "exertion", "panting", "speech"};
    return s < PN_BREATH_STATE_COUNT_ ? names[s] : "?";
}

double median(std::vector<double> x) {
    if (x.empty()) return 0;
    std::nth_element(x.begin(), x.begin() + (ptrdiff_t)(x.size() / 2), x.end());
    return x[x.size() / 2];
}

// The curves and header of a clip whose v is relative to the rest (mean) shape (procedural and
// keyed clips): the volume curve, the share curve when s varies by more than half its tolerance
// (else the constant default_share), and the rate and tidal volume measured from the events, as
// an importer would measure them. `what` prefixes errors.
Status fit_rest_mean_curves(std::span<const double> v, std::span<const double> s, double rate_hz, const ClipFitOptions& fit,
                            const std::vector<pn_clip_event>& events, const std::string& what, RawClip& out) {
    if (Status st = fit_curve(v, rate_hz, fit.tolerance_l, out.volume); !st) return Status::error(what + "volume " + st.message());
    const auto [smin, smax] = std::minmax_element(s.begin(), s.end());
    if (!s.empty() && *smax - *smin > 0.5 * fit.share_tolerance) {
        if (Status st = fit_curve(s, rate_hz, fit.share_tolerance, out.share); !st)
            return Status::error(what + "chest share " + st.message());
        out.has_share = true;
    }
    const size_t n = v.size();
    auto level_at = [&](float t) { return v[std::min(n - 1, (size_t)std::llround(t * rate_hz))]; };
    std::vector<double> inh, vts;
    double last_inhale_v = NAN;
    for (const pn_clip_event& e : events) {
        if (e.kind == PN_EVENT_INHALE) inh.push_back(e.time_s), last_inhale_v = level_at(e.time_s);
        if (e.kind == PN_EVENT_EXHALE && std::isfinite(last_inhale_v)) vts.push_back(level_at(e.time_s) - last_inhale_v);
    }
    pn_clip_info& i = out.info;
    i.duration_s = (float)((double)(n - 1) / rate_hz);
    i.v_zero = PN_CLIP_ZERO_REST_MEAN;
    i.rest_level_l = 0.f;
    i.source_rate_hz = (float)rate_hz;
    i.breath_rate_bpm = inh.size() >= 2 ? (float)(60.0 * (inh.size() - 1) / (inh.back() - inh.front())) : 0.f;
    i.tidal_volume_l = (float)median(vts);
    i.tolerance_l = (float)fit.tolerance_l;
    i.max_error_l = (float)out.volume.max_error;
    i.share_tolerance = out.has_share ? (float)fit.share_tolerance : 0.f;
    i.share_max_error = out.has_share ? (float)out.share.max_error : 0.f;
    i.default_share = (float)std::clamp(s.empty() ? (double)fit.default_share : s.front(), 0.0, 1.0);
    for (const pn_clip_event& e : events)
        if (e.time_s < i.duration_s) out.events.push_back(e);
    return {};
}

Status check_curve(const CurveFit& c, const char* what, float duration) {
    const std::string w = std::string("clip ") + what + " curve: ";
    if (c.header.control_count < 4 || c.q.size() != c.header.control_count)
        return Status::error(w + "control_count " + std::to_string(c.header.control_count) + " disagrees with " +
                             std::to_string(c.q.size()) + " control points (need >= 4)");
    const double segs = c.header.control_count - 3.0, h = c.header.knot_spacing_s;
    if (!(h > 0) || segs * h < duration * (1 - 1e-6) || (segs - 1) * h > duration)
        return Status::error(w + "knot_spacing_s " + std::to_string(h) + " x " + std::to_string((int)segs) +
                             " segments does not cover the duration " + std::to_string(duration) + " s");
    return {};
}

// The metadata of an imported clip: what was detected and estimated (docs/format.md, "META
// (clips)"). Numbers to 6 significant digits, clock times to 10, so the JSON stays small.
std::string imported_metadata(const ImportedRecording& rec, const std::string& source_name, const ClipFitOptions& options,
                              bool has_share) {
    auto g = [](double x, int digits = 6) {
        char b[32];
        std::snprintf(b, sizeof(b), "%.*g", digits, x);
        return std::strtod(b, nullptr);
    };
    nlohmann::json m;
    m["generator"] = "pneuma-bake clip";
    m["source"] = source_name;
    m["signal"] = rec.kind;
    m["signal_how"] = rec.kind_how;
    if (rec.kind_how == "detected from the signal")
        m["signal_evidence"] = {{"sign_change_per_breath", g(rec.kind_evidence[0])},
                                {"area_balance", g(rec.kind_evidence[1])},
                                {"plateaus_mid_range", g(rec.kind_evidence[2])}};
    m["columns"] = rec.columns;
    m["units"] = {{"input", rec.unit}, {"how", rec.unit_how}, {"volume", "L"}, {"time", "s"}};
    m["inspiration"] = {{"sign", rec.inspiration}, {"decided_by", rec.inspiration_decided_by}, {"confidence", g(rec.inspiration_confidence, 3)}};
    if (rec.inspiration_decided_by != "per belt")
        m["inspiration"]["votes"] = {{"ie", g(rec.inspiration_votes[0], 3)},
                                     {"pause", g(rec.inspiration_votes[1], 3)},
                                     {"shape", g(rec.inspiration_votes[2], 3)}};
    m["sample_rate_hz"] = g(rec.rate_hz, 10);
    m["clock"] = rec.clock;
    m["source_start_s"] = g(rec.source_start_s, 12);
    m["lowpass_hz"] = g(rec.lowpass_hz);
    if (!rec.gas_mode.empty()) {  // spirometers
        m["zero_offset_l_per_s"] = g(rec.zero_offset);
        m["zero_offset"] = {{"start_l_per_s", g(rec.zero_offset)},
                            {"end_l_per_s", g(rec.zero_offset_end)},
                            {"pauses", rec.offset_pauses},
                            {"source", rec.offset_source}};
        m["gas"] = {{"mode", rec.gas_mode},
                    {"source", rec.gas_source},
                    {"inspired_factor", g(rec.gas_inspired)},
                    {"expired_factor", g(rec.gas_expired)},
                    {"balance_expired_per_inspired", g(rec.gas_balance)}};
        m["btps_factor"] = g(rec.gas_inspired);
    }
    m["drift"] = {{"method", rec.drift},
                  {"gas_factor", g(rec.gas_expired / rec.gas_inspired)},
                  {"before_per_min", g(rec.drift_before_l_per_min)},
                  {"residual_l_per_min", g(rec.residual_drift_l_per_min)}};
    m["breaths"] = rec.breaths.size();
    m["breath_rate_bpm"] = g(rec.breath_rate_bpm);
    m["tidal_volume_l"] = g(rec.tidal_volume_l);
    m["rest_level_l"] = g(rec.rest_level_l);
    m["v_zero"] = "end_expiratory";
    m["trim_s"] = {g(rec.trim_start_s, 10), g(rec.trim_end_s, 10)};
    m["loop_mismatch_l"] = g(rec.loop_mismatch_l);
    m["tolerance_l"] = options.tolerance_l;
    if (has_share) m["share_tolerance"] = options.share_tolerance;
    return m.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace

Status write_clip(const RawClip& clip, std::vector<uint8_t>& out) {
    pn_clip_info info = clip.info;
    if (!(info.duration_s > 0) || !std::isfinite(info.duration_s) || info.duration_s > 86400.f)
        return Status::error("clip info.duration_s must be in (0, 86400] s, got " + std::to_string(info.duration_s));
    if (Status s = check_curve(clip.volume, "volume", info.duration_s); !s) return s;
    if (clip.has_share)
        if (Status s = check_curve(clip.share, "share", info.duration_s); !s) return s;
    float prev = 0.f;
    for (size_t i = 0; i < clip.events.size(); ++i) {
        const pn_clip_event& e = clip.events[i];
        if (!(e.time_s >= prev) || !(e.time_s < info.duration_s) || e.kind >= PN_EVENT_KIND_COUNT)
            return Status::error("clip events[" + std::to_string(i) + "]: time " + std::to_string(e.time_s) +
                                 " kind " + std::to_string(e.kind) +
                                 ": events must be sorted, inside [0, duration) and of a known kind");
        prev = e.time_s;
    }
    info.flags = (info.flags & ~PN_CLIP_FLAG_HAS_SHARE) | (clip.has_share ? PN_CLIP_FLAG_HAS_SHARE : 0u);
    info.event_count = (uint32_t)clip.events.size();
    for (uint32_t& r : info.reserved) r = 0;

    ContainerWriter w;
    std::vector<uint8_t> bytes;
    append_pod(bytes, info);
    w.add(PN_SECTION_CLIP_INFO, bytes);
    auto curve_bytes = [](const CurveFit& c) {
        std::vector<uint8_t> b;
        pn_curve_header h = c.header;
        h.reserved = 0;
        append_pod(b, h);
        append_pod(b, c.q.data(), c.q.size());
        return b;
    };
    w.add(PN_SECTION_CLIP_VOLUME, curve_bytes(clip.volume));
    if (clip.has_share) w.add(PN_SECTION_CLIP_SHARE, curve_bytes(clip.share));
    if (!clip.events.empty()) w.add_pod(PN_SECTION_CLIP_EVENTS, clip.events);
    w.add(PN_SECTION_META, std::span<const uint8_t>((const uint8_t*)clip.metadata_json.data(), clip.metadata_json.size()));
    out = w.finish(PN_MAGIC_CLIP, PN_CLIP_VERSION);

    // The runtime must accept what we write.
    AlignedBytes check(out.data(), out.size());
    pn_clip loaded;
    if (const pn_result r = pn_clip_load(check.data(), check.size(), &loaded); r != PN_OK)
        return Status::error(std::string("clip writer produced an asset the runtime rejects: ") + pn_result_message(r));
    return {};
}

Status build_clip(const ImportedRecording& rec, const std::string& source_name, const ClipFitOptions& options,
                  RawClip& out) {
    out = RawClip{};
    if (rec.volume_l.size() < 2 || !(rec.rate_hz > 0)) return Status::error(source_name + ": nothing to fit");
    if (Status s = fit_curve(rec.volume_l, rec.rate_hz, options.tolerance_l, out.volume); !s)
        return Status::error(source_name + ": volume " + s.message());
    double share_mean = options.default_share;
    if (!rec.share.empty()) {
        if (Status s = fit_curve(rec.share, rec.rate_hz, options.share_tolerance, out.share); !s)
            return Status::error(source_name + ": chest share " + s.message());
        out.has_share = true;
        share_mean = 0;
        for (double x : rec.share) share_mean += x;
        share_mean /= (double)rec.share.size();
    }
    pn_clip_info& i = out.info;
    i.duration_s = (float)((double)(rec.volume_l.size() - 1) / rec.rate_hz);
    i.flags = rec.trimmed ? PN_CLIP_FLAG_LOOPABLE : 0u;
    i.v_zero = PN_CLIP_ZERO_END_EXPIRATORY;
    i.rest_level_l = (float)rec.rest_level_l;
    i.source_rate_hz = (float)rec.rate_hz;
    i.breath_rate_bpm = (float)rec.breath_rate_bpm;
    i.tidal_volume_l = (float)rec.tidal_volume_l;
    i.tolerance_l = (float)options.tolerance_l;
    i.max_error_l = (float)out.volume.max_error;
    i.share_tolerance = out.has_share ? (float)options.share_tolerance : 0.f;
    i.share_max_error = out.has_share ? (float)out.share.max_error : 0.f;
    i.default_share = (float)std::clamp(share_mean, 0.0, 1.0);
    for (const pn_clip_event& e : rec.events)
        if (e.time_s < i.duration_s) out.events.push_back(e);

    out.metadata_json = imported_metadata(rec, source_name, options, out.has_share);
    return {};
}

Status bake_breath(const BreathBakeOptions& o, RawClip& out) {
    out = RawClip{};
    if (const pn_result r = pn_breath_params_validate(&o.params); r != PN_OK)
        return Status::error(std::string("breath parameters: ") + pn_result_message(r));
    if (!(o.seconds > 0) || !(o.recover_seconds >= 0) || o.seconds + o.recover_seconds > 86400.f)
        return Status::error("breath: --seconds must be > 0 and the whole clip at most a day");
    if (!(o.rate_hz >= 10 && o.rate_hz <= 1000)) return Status::error("breath: sampling rate must be 10..1000 Hz");
    pn_breath_params rest = o.params;
    rest.state = PN_BREATH_REST;
    rest.effort = 0.f;
    pn_breath_gen g;
    pn_breath_gen_init(&g, o.seed);
    const size_t n = (size_t)std::llround((double)(o.seconds + o.recover_seconds) * o.rate_hz) + 1;
    const size_t n_active = (size_t)std::llround((double)o.seconds * o.rate_hz);
    std::vector<double> v(n), s(n);
    std::vector<pn_clip_event> events;
    const float dt = (float)(1.0 / o.rate_hz);
    uint32_t kinds[16];
    float ages[16];
    for (size_t k = 0; k < n; ++k) {
        const pn_breath_params& p = k <= n_active || o.params.state == PN_BREATH_SINUSOID ? o.params : rest;
        float fv, fs;
        const uint32_t c = pn_breath_gen_step(&g, &p, k == 0 ? 0.f : dt, &fv, &fs, kinds, ages, 16);
        if (k == 0 && o.start_effort >= 0.f) g.effort = std::clamp(o.start_effort, 0.f, 1.f);
        const double t = (double)k / o.rate_hz;
        for (uint32_t e = 0; e < c && e < 16; ++e) {
            const double te = std::max(0.0, t - ages[e]);
            events.push_back(pn_clip_event{(float)te, kinds[e]});
        }
        v[k] = fv;
        s[k] = fs;
    }
    std::stable_sort(events.begin(), events.end(), [](const pn_clip_event& a, const pn_clip_event& b) { return a.time_s < b.time_s; });
    if (Status st = fit_rest_mean_curves(v, s, o.rate_hz, o.fit, events, "breath: ", out); !st) return st;
    out.info.flags = PN_CLIP_FLAG_PROCEDURAL;

    const pn_breath_params& p = o.params;
    nlohmann::json m;
    m["generator"] = "pneuma-bake breath";
    m["state"] = o.state_name.empty() ? state_name(p.state) : o.state_name;
    m["seed"] = o.seed;
    m["seconds"] = o.seconds;
    m["recover_seconds"] = o.recover_seconds;
    m["sample_rate_hz"] = o.rate_hz;
    m["v_zero"] = "rest_mean";
    m["units"] = {{"volume", "L"}, {"time", "s"}};
    m["params"] = {{"amplitude_l", p.amplitude_l},
                   {"frequency_hz", p.frequency_hz},
                   {"rate_bpm", p.rate_bpm},
                   {"tidal_volume_l", p.tidal_volume_l},
                   {"inspiration_fraction", p.inspiration_fraction},
                   {"pause_fraction", p.pause_fraction},
                   {"expiration_decay", p.expiration_decay},
                   {"variability", p.variability},
                   {"sigh_interval_s", p.sigh_interval_s},
                   {"sigh_factor", p.sigh_factor},
                   {"chest_share", p.chest_share},
                   {"effort", p.effort},
                   {"max_rate_bpm", p.max_rate_bpm},
                   {"max_tidal_volume_l", p.max_tidal_volume_l},
                   {"exertion_eelv_l", p.exertion_eelv_l},
                   {"phrases", p.phrase_count},
                   {"rest_level_l", p.rest_level_l}};
    m["tolerance_l"] = o.fit.tolerance_l;
    out.metadata_json = m.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    return {};
}

Status build_clip_from_samples(const SampledTrajectory& t, const ClipFitOptions& options, RawClip& out) {
    out = RawClip{};
    const std::string what = t.source + ": ";
    const size_t n = t.volume_l.size();
    if (n < 2) return Status::error(what + "need at least 2 volume samples, got " + std::to_string(n));
    if (!(t.rate_hz >= 1 && t.rate_hz <= 10000)) return Status::error(what + "sample rate must be 1..10000 Hz, got " + std::to_string(t.rate_hz));
    if (!t.share.empty() && t.share.size() != n)
        return Status::error(what + std::to_string(t.share.size()) + " chest share samples for " + std::to_string(n) +
                             " volume samples (give one per volume sample, or none)");
    for (size_t k = 0; k < t.share.size(); ++k)
        if (!(t.share[k] >= 0 && t.share[k] <= 1))
            return Status::error(what + "chest share sample " + std::to_string(k) + " is " + std::to_string(t.share[k]) + ", outside [0, 1]");
    const double duration = (double)(n - 1) / t.rate_hz;
    if (duration > 86400) return Status::error(what + "longer than a day");
    for (size_t e = 0; e < t.events.size(); ++e)
        if (!(t.events[e].time_s >= 0 && t.events[e].time_s <= duration) || (e && t.events[e].time_s < t.events[e - 1].time_s) ||
            t.events[e].kind >= PN_EVENT_KIND_COUNT)
            return Status::error(what + "event " + std::to_string(e) + " is out of order, outside [0, duration] or of an unknown kind");
    if (Status st = fit_rest_mean_curves(t.volume_l, t.share, t.rate_hz, options, t.events, what, out); !st) return st;
    out.info.flags = t.loopable ? PN_CLIP_FLAG_LOOPABLE : 0u;
    nlohmann::json m;
    m["generator"] = t.generator;
    m["source"] = t.source;
    m["sample_rate_hz"] = t.rate_hz;
    m["v_zero"] = "rest_mean";
    m["units"] = {{"volume", "L"}, {"time", "s"}};
    m["tolerance_l"] = options.tolerance_l;
    if (out.has_share) m["share_tolerance"] = options.share_tolerance;
    out.metadata_json = m.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    return {};
}

bool clip_source_start(const pn_clip& clip, double& start_s) {
    if (!clip.meta) return false;
    const nlohmann::json m = nlohmann::json::parse(clip.meta, clip.meta + clip.meta_size, nullptr, false);
    if (m.is_discarded() || !m.is_object() || !m.contains("source_start_s") || !m["source_start_s"].is_number()) return false;
    start_s = m["source_start_s"].get<double>();
    return std::isfinite(start_s);
}

Status clip_to_csv(std::span<const uint8_t> bytes, const std::string& name, double rate_hz, std::string& csv, bool source_time) {
    if (!(rate_hz > 0 && rate_hz <= 100000)) return Status::error("--rate must be in (0, 100000] Hz");
    AlignedBytes b(bytes.data(), bytes.size());
    pn_clip clip;
    if (const pn_result r = pn_clip_load(b.data(), b.size(), &clip); r != PN_OK)
        return Status::error(name + ": invalid breath clip (.pnc): " + pn_result_message(r));
    double start = 0;
    if (source_time && !clip_source_start(clip, start))
        return Status::error(name + ": the clip stores no source clock (source_start_s): it is procedural or was imported "
                                    "before the source clock was kept; import the recording again");
    const double d = clip.info->duration_s;
    const size_t n = (size_t)std::floor(d * rate_hz + 1e-9) + 1;
    csv.clear();
    csv.reserve(n * 40 + 64);
    csv += source_time ? "source_time_s,volume_l,chest_share\n" : "time_s,volume_l,chest_share\n";
    pn_clip_cursor cur;
    pn_clip_cursor_reset(&cur);
    char line[96];
    for (size_t k = 0; k < n; ++k) {
        const double t = std::min(d, (double)k / rate_hz);
        float v, s;
        pn_clip_sample(&clip, (float)t, 0, &cur, &v, &s);
        std::snprintf(line, sizeof(line), "%.5f,%.6f,%.5f\n", t + start, v, s);
        csv += line;
    }
    return {};
}

std::string describe_clip_json(const pn_clip& c) {
    const pn_clip_info& i = *c.info;
    nlohmann::json j;
    j["duration_s"] = i.duration_s;
    j["loopable"] = (i.flags & PN_CLIP_FLAG_LOOPABLE) != 0;
    j["procedural"] = (i.flags & PN_CLIP_FLAG_PROCEDURAL) != 0;
    j["v_zero"] = i.v_zero == PN_CLIP_ZERO_REST_MEAN ? "rest_mean" : "end_expiratory";
    j["rest_level_l"] = i.rest_level_l;
    j["source_rate_hz"] = i.source_rate_hz;
    j["breath_rate_bpm"] = i.breath_rate_bpm;
    j["tidal_volume_l"] = i.tidal_volume_l;
    j["default_share"] = i.default_share;
    double start = 0;
    if (clip_source_start(c, start)) j["source_start_s"] = start;  // the clip's t = 0 on the recording's clock
    // Raw reference: float samples at 100 Hz over the clip, per curve.
    const double raw = (std::floor((double)i.duration_s * 100.0 + 1e-9) + 1.0) * 4.0;
    auto curve = [&](const pn_curve_header& h, float tol, float err) {
        const double bytes = sizeof(pn_curve_header) + 2.0 * h.control_count;
        return nlohmann::json{{"encoding", "uniform cubic B-spline, int16 control points"},
                              {"control_count", h.control_count},
                              {"knot_spacing_s", h.knot_spacing_s},
                              {"bytes", (uint64_t)bytes},
                              {"raw_100hz_float_bytes", (uint64_t)raw},
                              {"compression_ratio", raw / bytes},
                              {"tolerance", tol},
                              {"max_error", err},
                              {"range", {h.min_value, h.max_value}}};
    };
    j["volume_curve"] = curve(*c.volume, i.tolerance_l, i.max_error_l);
    double curve_bytes = sizeof(pn_curve_header) + 2.0 * c.volume->control_count, raw_all = raw;
    if (c.share) {
        j["share_curve"] = curve(*c.share, i.share_tolerance, i.share_max_error);
        curve_bytes += sizeof(pn_curve_header) + 2.0 * c.share->control_count;
        raw_all += raw;
    }
    j["compression"] = {{"curves_bytes", (uint64_t)curve_bytes},
                        {"raw_100hz_float_bytes", (uint64_t)raw_all},
                        {"curves_ratio", raw_all / curve_bytes},
                        {"file_bytes", c.container.header.total_size},
                        {"file_ratio", raw_all / (double)c.container.header.total_size}};
    uint32_t counts[PN_EVENT_KIND_COUNT] = {};
    nlohmann::json list = nlohmann::json::array();
    for (uint32_t e = 0; e < i.event_count; ++e) {
        ++counts[c.events[e].kind];
        if (e < 200) list.push_back({{"t", c.events[e].time_s}, {"kind", event_name(c.events[e].kind)}});
    }
    j["events"] = {{"count", i.event_count},
                   {"inhale", counts[PN_EVENT_INHALE]},
                   {"exhale", counts[PN_EVENT_EXHALE]},
                   {"sigh", counts[PN_EVENT_SIGH]},
                   {"list", list}};
    if (i.event_count > 200) j["events"]["list_truncated_after"] = 200;
    return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace pneuma::baker
