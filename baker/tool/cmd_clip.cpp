// pneuma-bake clip: import a spirometer or belt recording into a breath clip (.pnc), or
// (--sample) print a clip as CSV.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>

#include "commands.hpp"
#include "pneuma/baker/clip.hpp"
#include "pneuma/baker/io.hpp"

namespace pneuma::tool {
namespace {

const char* kUsage =
    "usage: pneuma-bake clip RECORDING.csv --out BREATH.pnc [options]\n"
    "       pneuma-bake clip --sample BREATH.pnc [--rate HZ] [--source-time] [--out FILE.csv]\n"
    "options:\n"
    "  --signal flow|volume|belt   what the signal column holds (default: from the header, else from the signal)\n"
    "  --units L/s|L/min|mL/s|L|mL signal units (default: from the header, else detected)\n"
    "  --time COL|none             time column by name or 1-based index (default: detected)\n"
    "  --time-unit s|ms            unit of the time column (default s; ms when the header says so)\n"
    "  --column COL                signal column (flow, volume or rib-cage belt)\n"
    "  --abdomen COL               second belt (abdomen): also gives the chest share s(t)\n"
    "  --rate HZ                   sample rate, instead of a time column\n"
    "  --inspiration auto|positive|negative  (auto: the header's words, else the breathing's I:E, pauses and shape)\n"
    "  --lowpass HZ                zero-phase low-pass cutoff (default 12 Hz, belts 2 Hz)\n"
    "  --drift auto|line|slow|baseline|gas|none  residual drift (auto: line for spirometers, slow for belts)\n"
    "  --btps auto|ambient|device|FACTOR  gas to BTPS (auto: the header, else the recording's balance picks ambient\n"
    "                              or device; ambient: inspired room air warmed to 37 C saturated; device: already\n"
    "                              BTPS; FACTOR: inspired flow x FACTOR)\n"
    "  --temperature C --humidity PCT --pressure MMHG  room air (defaults 22 C, 50 %, 760 mmHg)\n"
    "  --expired-temperature C     expired gas at the sensor, saturated (default 37)\n"
    "  --tidal-volume L            belts: median tidal volume to scale to (default 0.5)\n"
    "  --belt-ratio R              two belts: rib cage : abdomen weight (default 2)\n"
    "  --tolerance L               volume curve fit tolerance in litres (default 0.01)\n"
    "  --share-tolerance X         share curve fit tolerance (default 0.01)\n"
    "  --hysteresis F --min-phase S --sigh-factor X   breath detection\n"
    "  --no-trim                   keep partial breaths at both ends (the clip then does not loop seamlessly)\n"
    "  --source-time               with --sample: times on the recording's own clock (source_time_s)";

int sample(const std::map<std::string, std::string>& o, const std::string& in) {
    double rate = 100;
    if (auto it = o.find("rate"); it != o.end()) rate = std::atof(it->second.c_str());
    baker::AlignedBytes bytes;
    if (baker::Status s = baker::read_file(in, bytes); !s) return fail(s.message());
    std::string csv;
    if (baker::Status s = baker::clip_to_csv(bytes.span(), in, rate, csv, o.count("source-time") != 0); !s) return fail(s.message());
    if (auto it = o.find("out"); it != o.end()) {
        if (baker::Status s = baker::write_file_atomic(it->second, csv); !s) return fail(s.message());
        return 0;
    }
    std::fwrite(csv.data(), 1, csv.size(), stdout);
    return 0;
}

}  // namespace

int cmd_clip(const Args& args) {
    std::map<std::string, std::string> o;
    std::string input, sample_in;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string& a = args[i];
        if (a == "--no-trim" || a == "--quiet" || a == "--source-time") {
            o[a.substr(2)] = "1";
        } else if (a.rfind("--", 0) == 0) {
            if (i + 1 >= args.size()) return fail("clip: option " + a + " needs a value\n" + kUsage);
            if (a == "--sample")
                sample_in = args[++i];
            else
                o[a.substr(2)] = args[++i];
        } else if (input.empty()) {
            input = a;
        } else {
            return fail("clip: unexpected argument '" + a + "'\n" + kUsage);
        }
    }
    if (!sample_in.empty()) return sample(o, sample_in);
    if (input.empty() || !o.count("out")) return fail(std::string("clip: need an input file and --out\n") + kUsage);

    static const char* const known[] = {"out", "signal", "units", "time", "time-unit", "column", "abdomen", "rate",
                                        "inspiration", "lowpass", "drift", "btps", "temperature", "pressure", "humidity",
                                        "expired-temperature",
                                        "tidal-volume", "belt-ratio", "tolerance", "share-tolerance", "hysteresis",
                                        "min-phase", "sigh-factor", "no-trim", "quiet"};
    for (const auto& [k, v] : o) {
        bool ok = false;
        for (const char* n : known) ok = ok || k == n;
        if (!ok) return fail("clip: unknown option --" + k + "\n" + kUsage);
    }
    auto num = [&](const char* key, double fallback, double& out) -> bool {
        auto it = o.find(key);
        if (it == o.end()) return out = fallback, true;
        char* end = nullptr;
        out = std::strtod(it->second.c_str(), &end);
        return end != it->second.c_str() && *end == '\0' && std::isfinite(out);
    };
    baker::ClipImportOptions opt;
    baker::ClipFitOptions fit;
    double x;
    struct NumOpt {
        const char* key;
        double fallback;
        double* dst;
    };
    double rate, lowpass, tidal, ratio, hyst, minphase, sighf, temp, press, humidity, expired;
    const NumOpt nums[] = {{"rate", 0, &rate},          {"lowpass", 0, &lowpass},       {"tidal-volume", 0.5, &tidal},
                           {"belt-ratio", 2, &ratio},   {"tolerance", 0.01, &fit.tolerance_l},
                           {"share-tolerance", 0.01, &fit.share_tolerance}, {"hysteresis", 0.15, &hyst},
                           {"min-phase", 0.2, &minphase}, {"sigh-factor", 2, &sighf}, {"temperature", 22, &temp},
                           {"pressure", 760, &press}, {"humidity", 50, &humidity}, {"expired-temperature", 37, &expired}};
    for (const NumOpt& n : nums)
        if (!num(n.key, n.fallback, *n.dst)) return fail(std::string("clip: --") + n.key + " needs a number");
    (void)x;
    opt.sample_rate_hz = (float)rate;
    opt.lowpass_hz = (float)lowpass;
    opt.belt_tidal_volume_l = (float)tidal;
    opt.belt_ratio = (float)ratio;
    opt.hysteresis = (float)hyst;
    opt.min_phase_s = (float)minphase;
    opt.sigh_factor = (float)sighf;
    opt.trim_to_breaths = !o.count("no-trim");
    opt.room_temperature_c = (float)temp;
    opt.room_humidity = (float)(humidity / 100.0);
    opt.pressure_mmhg = (float)press;
    opt.expired_temperature_c = (float)expired;
    if (auto it = o.find("time"); it != o.end()) opt.time_column = it->second;
    if (auto it = o.find("column"); it != o.end()) opt.signal_column = it->second;
    if (auto it = o.find("abdomen"); it != o.end()) opt.abdomen_column = it->second;
    if (auto it = o.find("time-unit"); it != o.end()) {
        if (it->second == "ms") opt.time_scale = 1e-3f;
        else if (it->second == "s") opt.time_scale = 1.f;
        else return fail("clip: --time-unit must be s or ms");
    }
    if (auto it = o.find("signal"); it != o.end()) {
        const std::map<std::string, baker::SignalKind> m = {
            {"flow", baker::SignalKind::flow}, {"volume", baker::SignalKind::volume}, {"belt", baker::SignalKind::belt}};
        if (!m.count(it->second)) return fail("clip: --signal must be flow, volume or belt");
        opt.kind = m.at(it->second);
    }
    if (auto it = o.find("units"); it != o.end()) {
        const std::map<std::string, baker::SignalUnit> m = {{"L/s", baker::SignalUnit::litres_per_second},
                                                            {"L/min", baker::SignalUnit::litres_per_minute},
                                                            {"mL/s", baker::SignalUnit::millilitres_per_second},
                                                            {"L", baker::SignalUnit::litres},
                                                            {"mL", baker::SignalUnit::millilitres}};
        if (!m.count(it->second)) return fail("clip: --units must be L/s, L/min, mL/s, L or mL");
        opt.unit = m.at(it->second);
    }
    if (auto it = o.find("inspiration"); it != o.end()) {
        if (it->second == "positive") opt.inspiration_sign = 1;
        else if (it->second == "negative") opt.inspiration_sign = -1;
        else if (it->second != "auto") return fail("clip: --inspiration must be auto, positive or negative");
    }
    if (auto it = o.find("drift"); it != o.end()) {
        const std::map<std::string, baker::DriftMethod> m = {{"auto", baker::DriftMethod::automatic},
                                                             {"line", baker::DriftMethod::line},
                                                             {"slow", baker::DriftMethod::slow},
                                                             {"baseline", baker::DriftMethod::baseline},
                                                             {"gas", baker::DriftMethod::gas_factor},
                                                             {"none", baker::DriftMethod::none}};
        if (!m.count(it->second)) return fail("clip: --drift must be auto, line, slow, baseline, gas or none");
        opt.drift = m.at(it->second);
    }
    if (auto it = o.find("btps"); it != o.end()) {
        using Gas = baker::ClipImportOptions::Gas;
        const std::map<std::string, Gas> m = {{"auto", Gas::automatic}, {"ambient", Gas::ambient}, {"device", Gas::btps}};
        if (m.count(it->second)) {
            opt.gas = m.at(it->second);
        } else {
            double f;
            if (!num("btps", 1, f)) return fail("clip: --btps needs auto, ambient, device or a factor");
            opt.gas = Gas::factor;
            opt.inspired_gas_factor = (float)f;
        }
    }

    baker::AlignedBytes text;
    if (baker::Status s = baker::read_file(input, text, uint64_t(1) << 30); !s) return fail(s.message());
    baker::ImportedRecording rec;
    if (baker::Status s = baker::import_recording(
            std::string_view((const char*)text.data(), text.size()), input, opt, rec);
        !s)
        return fail(s.message());
    baker::RawClip clip;
    if (baker::Status s = baker::build_clip(rec, input, fit, clip); !s) return fail(s.message());
    std::vector<uint8_t> bytes;
    if (baker::Status s = baker::write_clip(clip, bytes); !s) return fail(s.message());
    if (baker::Status s = baker::write_file_atomic(o["out"], std::span<const uint8_t>(bytes)); !s) return fail(s.message());
    if (!o.count("quiet")) {
        for (const std::string& line : rec.report) std::printf("%s\n", line.c_str());
        const double raw = (std::floor(clip.info.duration_s * 100.0 + 1e-9) + 1.0) * 4.0;
        const double curve = sizeof(pn_curve_header) + 2.0 * clip.volume.q.size();
        std::printf("volume curve: %zu control points every %.4f s, max error %.5f L (tolerance %g L), "
                    "%.1fx smaller than raw 100 Hz float\n",
                    clip.volume.q.size(), clip.volume.header.knot_spacing_s, clip.volume.max_error, fit.tolerance_l,
                    raw / curve);
        if (clip.has_share)
            std::printf("share curve: %zu control points, max error %.5f (tolerance %g)\n", clip.share.q.size(),
                        clip.share.max_error, fit.share_tolerance);
        std::printf("wrote %s: %zu bytes, %.3f s, %zu events\n", o["out"].c_str(), bytes.size(), clip.info.duration_s,
                    clip.events.size());
    }
    return 0;
}

}  // namespace pneuma::tool
