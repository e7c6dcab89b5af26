// pneuma-bake clip: import a spirometer or belt recording into a breath clip (.pnc), or
// (--sample) print a clip as CSV.
#include <cmath>
#include <cstdio>

#include "commands.hpp"
#include "pneuma/baker/clip.hpp"
#include "pneuma/baker/io.hpp"

namespace pneuma::tool {
namespace {

struct ClipArgs {
    std::string input, sample_in, out, btps;
    baker::ClipImportOptions opt;
    baker::ClipFitOptions fit;
    double rate = 0, humidity_pct = 50;
    bool quiet = false, source_time = false;
};

// --btps: auto, ambient, device or a factor > 0.
CLI::Validator btps_value() {
    return CLI::Validator(
        [](std::string& in) -> std::string {
            double f = 0;
            if (in == "auto" || in == "ambient" || in == "device" || (CLI::detail::lexical_cast(in, f) && f > 0 && std::isfinite(f)))
                return "";
            return in + " is neither a factor > 0 nor auto, ambient or device";
        },
        "");
}

int sample(const ClipArgs& a) {
    baker::AlignedBytes bytes;
    if (baker::Status s = baker::read_file(a.sample_in, bytes); !s) return fail(s.message());
    std::string csv;
    if (baker::Status s = baker::clip_to_csv(bytes.span(), a.sample_in, a.rate > 0 ? a.rate : 100.0, csv, a.source_time); !s)
        return fail(s.message());
    if (!a.out.empty()) {
        if (baker::Status s = baker::write_file_atomic(a.out, csv); !s) return fail(s.message());
        return 0;
    }
    std::fwrite(csv.data(), 1, csv.size(), stdout);
    return 0;
}

int run_import(ClipArgs& a) {
    if (a.input.empty()) usage_error("a RECORDING to import is required (or --sample BREATH.pnc)");
    if (a.out.empty()) usage_error("--out is required to import a recording");
    baker::ClipImportOptions& opt = a.opt;
    const baker::ClipFitOptions& fit = a.fit;
    opt.sample_rate_hz = (float)a.rate;
    opt.room_humidity = (float)(a.humidity_pct / 100.0);
    using Gas = baker::ClipImportOptions::Gas;
    if (a.btps == "ambient") opt.gas = Gas::ambient;
    else if (a.btps == "device") opt.gas = Gas::btps;
    else if (!a.btps.empty() && a.btps != "auto") opt.gas = Gas::factor, opt.inspired_gas_factor = std::stof(a.btps);  // checked by btps_value
    const std::string& input = a.input;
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
    if (baker::Status s = baker::write_file_atomic(a.out, std::span<const uint8_t>(bytes)); !s) return fail(s.message());
    if (!a.quiet) {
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
        std::printf("wrote %s: %zu bytes, %.3f s, %zu events\n", a.out.c_str(), bytes.size(), clip.info.duration_s,
                    clip.events.size());
    }
    return 0;
}

}  // namespace

Runner cmd_clip(CLI::App& app) {
    app.description(
        "import a spirometer/belt recording into a breath clip (--sample: clip to CSV)\n\n"
        "Reads a CSV recording of a breath actor: spirometer flow or volume, or one or two respiration belts (rib\n"
        "cage and abdomen), with commas, semicolons, TABs or blanks and decimal points or commas. Detects the columns,\n"
        "units, the kind of signal, the sign of inspiration (header words, else I:E, pauses and flow shape), the zero-flow\n"
        "offset (at the end-expiratory pauses) and the gas factors to BTPS (physics, the header, or the recording's\n"
        "balance), low-pass filters, corrects the residual drift, finds the breaths (inhale and exhale onsets, sighs),\n"
        "trims to whole breaths so the clip loops (keeping where it starts on the recording's clock), and fits the volume\n"
        "curve (and with two belts the chest-share curve) into a .pnc clip within --tolerance. Prints each estimate and\n"
        "the curve sizes. With --sample it prints a clip back as CSV (time_s,volume_l,chest_share; --source-time: on\n"
        "the recording's clock).\n"
        "Docs: docs/recording.md, docs/clips.md.\n");
    auto a = std::make_shared<ClipArgs>();
    baker::ClipImportOptions& o = a->opt;
    const std::string rec = "Recording (detected unless given)", proc = "Processing", fitg = "Curve fit";
    CLI::Option* input = app.add_option("RECORDING", a->input, "the recording to import (.csv)");
    app.add_option("--sample", a->sample_in, "instead of importing: print this clip as CSV lines time_s,volume_l,chest_share")
        ->type_name("BREATH.pnc")->excludes(input);
    app.add_option("--out", a->out, "the clip to write (with --sample: the CSV file; default stdout)")->type_name("OUT.pnc");
    app.add_option("--rate", a->rate, "sample rate in Hz, instead of a time column (with --sample: rows per second, default 100)")
        ->type_name("HZ")->check(above(0))->default_str("from the time column");
    app.add_flag("--quiet", a->quiet, "print nothing");
    app.add_flag("--source-time", a->source_time,
                 "with --sample: the first column is source_time_s, the recording's own clock (clip time + source_start_s)");
    add_choice(app, "--signal", o.kind, {{"flow", baker::SignalKind::flow}, {"volume", baker::SignalKind::volume}, {"belt", baker::SignalKind::belt}},
               "what the signal column holds")->default_str("from the header, else from the signal")->group(rec);
    add_choice(app, "--units", o.unit,
               {{"L/s", baker::SignalUnit::litres_per_second}, {"L/min", baker::SignalUnit::litres_per_minute},
                {"mL/s", baker::SignalUnit::millilitres_per_second}, {"L", baker::SignalUnit::litres}, {"mL", baker::SignalUnit::millilitres}},
               "units of the signal")->default_str("from the header, else detected")->group(rec);
    app.add_option("--time", o.time_column, "time column by name or 1-based index, or 'none' (then --rate)")->type_name("COL|none")
        ->default_str("detected")->group(rec);
    add_choice(app, "--time-unit", o.time_scale, {{"s", 1.f}, {"ms", 1e-3f}}, "unit of the time column")
        ->default_str("s; ms when the header says so")->group(rec);
    app.add_option("--column", o.signal_column, "signal column (flow, volume or rib-cage belt) by name or 1-based index")
        ->type_name("COL")->default_str("detected")->group(rec);
    app.add_option("--abdomen", o.abdomen_column, "second belt (abdomen) column: also gives the chest share s(t)")->type_name("COL")->group(rec);
    add_choice(app, "--inspiration", o.inspiration_sign, {{"auto", 0}, {"positive", 1}, {"negative", -1}},
               "sign of inspiration in the signal (auto: the header's words, else I:E, pauses and flow shape)")->group(rec);
    app.add_option("--lowpass", o.lowpass_hz, "zero-phase low-pass cutoff, Hz")->type_name("HZ")->check(above(0))
        ->default_str("12 Hz, belts 2 Hz")->group(proc);
    add_choice(app, "--drift", o.drift,
               {{"auto", baker::DriftMethod::automatic}, {"line", baker::DriftMethod::line}, {"slow", baker::DriftMethod::slow},
                {"baseline", baker::DriftMethod::baseline}, {"gas", baker::DriftMethod::gas_factor}, {"none", baker::DriftMethod::none}},
               "residual drift after the zero offset and gas factors (auto: line for spirometers, slow for belts; gas: the "
               "expired/inspired ratio fitted instead of physics)")->group(proc);
    app.add_option("--btps", a->btps,
                   "gas to BTPS (body 37 C, saturated): ambient = inspired room air warmed and humidified (--temperature, "
                   "--humidity, --pressure), device = the device reports BTPS already, FACTOR = inspired flow x FACTOR; auto = "
                   "the header's word, else the recording's expired/inspired balance picks ambient or device")
        ->type_name("auto|ambient|device|FACTOR")->check(btps_value())->default_str("auto")->group(proc);
    app.add_option("--temperature", o.room_temperature_c, "room air temperature, degrees C")->type_name("C")->check(in_range(-20, 50))->group(proc);
    app.add_option("--humidity", a->humidity_pct, "room air relative humidity, percent")->type_name("PCT")->check(in_range(0, 100))->group(proc);
    app.add_option("--pressure", o.pressure_mmhg, "barometric pressure, mmHg")->type_name("MMHG")->check(in_range(400, 1100))->group(proc);
    app.add_option("--expired-temperature", o.expired_temperature_c, "expired gas at the flow sensor (saturated), degrees C")
        ->type_name("C")->check(in_range(20, 42))->group(proc);
    app.add_option("--tidal-volume", o.belt_tidal_volume_l, "belts: the median tidal volume the signal is scaled to, litres")
        ->type_name("L")->check(above(0))->group(proc);
    app.add_option("--belt-ratio", o.belt_ratio, "two belts: rib cage : abdomen weight after normalising each")->type_name("R")->check(above(0))->group(proc);
    app.add_option("--hysteresis", o.hysteresis, "breath detection threshold, fraction of the robust peak flow")->type_name("F")
        ->check(in_range(0, 1))->group(proc);
    app.add_option("--min-phase", o.min_phase_s, "shortest inspiration or expiration counted, seconds")->type_name("S")->check(at_least(0))->group(proc);
    app.add_option("--sigh-factor", o.sigh_factor, "a breath deeper than this times the median tidal volume is a sigh")->type_name("X")
        ->check(above(0))->group(proc);
    app.add_flag_callback("--no-trim", [a]() { a->opt.trim_to_breaths = false; },
                          "keep partial breaths at both ends (the clip then does not loop seamlessly)")->group(proc);
    app.add_option("--tolerance", a->fit.tolerance_l, "volume curve fit tolerance, litres")->type_name("L")->check(above(0))->group(fitg);
    app.add_option("--share-tolerance", a->fit.share_tolerance, "chest-share curve fit tolerance")->type_name("X")->check(above(0))->group(fitg);
    return [a] { return a->sample_in.empty() ? run_import(*a) : sample(*a); };
}

}  // namespace pneuma::tool
