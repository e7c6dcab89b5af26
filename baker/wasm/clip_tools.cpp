// pneuma::baker_core's clip tools as C exports for WebAssembly (clip_tools.mjs wraps them): the
// importer, fit and writer of `pneuma-bake clip` (import_recording -> build_clip -> write_clip),
// and the keyed-trajectory export (build_clip_from_samples -> write_clip), each giving the .pnc
// bytes or a message. Offline tools, not per-frame code: these allocate freely.
#include <cstdlib>
#include <cstring>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "pneuma/baker/clip.hpp"

namespace {

struct Result {
    std::vector<uint8_t> bytes;
    std::string message;              // empty on success
    std::string report;               // what the importer detected, one line each
};

Result* finish(Result* r, const pneuma::baker::RawClip& clip) {
    if (pneuma::baker::Status s = pneuma::baker::write_clip(clip, r->bytes); !s) r->message = s.message();
    return r;
}

// The page's import options, named as `pneuma-bake clip`'s flags: rate, signal, time, column,
// abdomen, tolerance, share-tolerance (unknown keys are refused, so a typo is not ignored).
pneuma::baker::Status parse_options(const char* json, pneuma::baker::ClipImportOptions& io, pneuma::baker::ClipFitOptions& fit) {
    using pneuma::baker::Status;
    const nlohmann::json j = nlohmann::json::parse(json ? json : "{}", nullptr, false);
    if (j.is_discarded() || !j.is_object()) return Status::error("import options: not a JSON object");
    for (const auto& [key, value] : j.items()) {
        const bool number = value.is_number(), text = value.is_string();
        if (key == "rate" && number) io.sample_rate_hz = value.get<float>();
        else if (key == "tolerance" && number) fit.tolerance_l = value.get<double>();
        else if (key == "share-tolerance" && number) fit.share_tolerance = value.get<double>();
        else if (key == "time" && text) io.time_column = value.get<std::string>();
        else if (key == "column" && text) io.signal_column = value.get<std::string>();
        else if (key == "abdomen" && text) io.abdomen_column = value.get<std::string>();
        else if (key == "signal" && text) {
            const std::string k = value.get<std::string>();
            if (k == "flow") io.kind = pneuma::baker::SignalKind::flow;
            else if (k == "volume") io.kind = pneuma::baker::SignalKind::volume;
            else if (k == "belt") io.kind = pneuma::baker::SignalKind::belt;
            else if (k != "auto") return Status::error("import options: signal must be auto, flow, volume or belt, got '" + k + "'");
        } else {
            return Status::error("import options: unknown option or wrong type: '" + key + "'");
        }
    }
    return {};
}

}  // namespace

extern "C" {

// Imports a recording (CSV / TSV text of `size` bytes, `name` labels errors) exactly as
// `pneuma-bake clip` does. Never null; check pnt_message.
Result* pnt_import_csv(const char* text, size_t size, const char* name, const char* options_json) {
    Result* r = new Result;
    pneuma::baker::ClipImportOptions io;
    pneuma::baker::ClipFitOptions fit;
    if (pneuma::baker::Status s = parse_options(options_json, io, fit); !s) return r->message = s.message(), r;
    pneuma::baker::ImportedRecording rec;
    if (pneuma::baker::Status s = pneuma::baker::import_recording(std::string_view(text, size), name, io, rec); !s)
        return r->message = s.message(), r;
    for (const std::string& line : rec.report) r->report += line + "\n";
    pneuma::baker::RawClip clip;
    if (pneuma::baker::Status s = pneuma::baker::build_clip(rec, name, fit, clip); !s) return r->message = s.message(), r;
    return finish(r, clip);
}

// A keyed trajectory sampled at `rate_hz`: n volume samples (litres, rest-relative), n share
// samples or none (share null), event_count events (times, kinds). Never null.
Result* pnt_clip_from_samples(const double* volume, const double* share, size_t n, double rate_hz, const float* event_times,
                              const uint32_t* event_kinds, size_t event_count, int loopable, double tolerance_l,
                              double share_tolerance, const char* source) {
    Result* r = new Result;
    pneuma::baker::SampledTrajectory t;
    t.rate_hz = rate_hz;
    t.volume_l.assign(volume, volume + n);
    if (share) t.share.assign(share, share + n);
    for (size_t e = 0; e < event_count; ++e) t.events.push_back(pn_clip_event{event_times[e], event_kinds[e]});
    t.loopable = loopable != 0;
    t.source = source ? source : "studio";
    t.generator = "pneuma studio (keyed trajectory)";
    pneuma::baker::ClipFitOptions fit;
    fit.tolerance_l = tolerance_l;
    fit.share_tolerance = share_tolerance;
    pneuma::baker::RawClip clip;
    if (pneuma::baker::Status s = pneuma::baker::build_clip_from_samples(t, fit, clip); !s) return r->message = s.message(), r;
    return finish(r, clip);
}

const char* pnt_message(const Result* r) { return r->message.empty() ? nullptr : r->message.c_str(); }
const char* pnt_report(const Result* r) { return r->report.c_str(); }
const uint8_t* pnt_bytes(const Result* r) { return r->bytes.data(); }
size_t pnt_size(const Result* r) { return r->bytes.size(); }
void pnt_free(Result* r) { delete r; }

void* pnt_alloc(size_t size) { return std::malloc(size); }
void pnt_dealloc(void* p) { std::free(p); }

}  // extern "C"
