// Breath clips, offline side: spirometer and respiration-belt import, curve fitting, the .pnc
// writer, procedural clip baking, CSV export and morph-weight animation for glTF.
// The runtime side (loading, sampling, playback) is include/pneuma/clip.h.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "pneuma/baker/status.hpp"
#include "pneuma/clip.h"

namespace pneuma::baker {

// ---- Delimited text ------------------------------------------------------------------

// A numeric table read from CSV / TSV / semicolon / whitespace separated text.
struct Table {
    std::vector<std::string> names;          // header cells (empty when the file has no header)
    std::vector<std::vector<double>> columns; // columns[c][row]
    std::vector<uint32_t> lines;             // 1-based source line of each row
    std::vector<std::string> comments;       // text of the '#' lines (device notes: units, sign, BTPS)
    char delimiter = ',';                    // ',', '\t', ';' or ' ' (runs of blanks)
    char decimal = '.';                      // '.' or ',' (decimal commas: with ';', TAB or blanks between cells)
    size_t rows() const { return lines.size(); }
};

// Parses `text`. Lines starting with '#' are kept as comments, blank lines skipped. The
// delimiter and the decimal mark are the first of TAB, ';', ',' and blanks (with '.' or ',')
// that reads every one of the first data lines as the same number of numeric cells; the first
// line is a header when any cell is not a number. Errors name `name`, the line and the column:
// an empty file, a ragged row, an empty or non-numeric cell, NaN or infinity.
Status parse_table(std::string_view text, const std::string& name, Table& out);

// ---- Import --------------------------------------------------------------------------

enum class SignalKind { automatic, flow, volume, belt };
enum class SignalUnit { automatic, litres_per_second, litres_per_minute, millilitres_per_second, litres, millilitres, arbitrary };
// Residual drift after the zero offset and the gas factors: automatic = line (flow, volume)
// or slow (belts); line = a straight line through the end-expiratory levels; slow = the
// end-expiratory levels low-passed at 1/120 Hz; baseline = piecewise linear through every
// end-expiratory level (erases real shifts of the level); gas_factor = the expired/inspired
// ratio fitted to the recording instead of taken from physics, then a line; none.
enum class DriftMethod { automatic, none, baseline, gas_factor, line, slow };

struct ClipImportOptions {
    // Columns by header name (case-insensitive) or 1-based index; empty = detect. time_column
    // "none" means there is no time column (then sample_rate_hz is required).
    std::string time_column;
    std::string signal_column;   // flow, volume or (rib cage) belt
    std::string abdomen_column;  // a second belt: the pair also gives the chest share s(t)
    float sample_rate_hz = 0.f;  // stated rate; replaces the time column
    float time_scale = 0.f;      // seconds per time-column unit; 0 = 1 (0.001 when the header says ms)
    SignalKind kind = SignalKind::automatic;
    SignalUnit unit = SignalUnit::automatic;
    int inspiration_sign = 0;    // +1 inspiration positive, -1 negative, 0 = header words, else physiology
    float lowpass_hz = 0.f;      // zero-phase low-pass cutoff; 0 = 12 Hz (spirometer) or 2 Hz (belts)
    DriftMethod drift = DriftMethod::automatic;
    // Spirometer gas: measured flow to BTPS (body: 37 C, saturated, ambient pressure).
    //   automatic: the header's word (BTPS / ATPS / "BTPS factor X"), else the recording's own
    //              expired/inspired balance picks between ambient and btps;
    //   ambient:   inspired gas at room conditions, x btps_factor(room); expired gas at
    //              expired_temperature_c, saturated (x btps_factor(that), 1 at 37 C);
    //   btps:      the device already reports BTPS (factor 1 both ways);
    //   factor:    inspired flow x inspired_gas_factor, expired x 1.
    enum class Gas { automatic, ambient, btps, factor };
    Gas gas = Gas::automatic;
    float inspired_gas_factor = 0.f;  // Gas::factor; 0.5..1.5
    float room_temperature_c = 22.f;  // ambient air the actor breathes in, deg C
    float room_humidity = 0.5f;       // its relative humidity, 0..1
    float pressure_mmhg = 760.f;      // barometric pressure
    float expired_temperature_c = 37.f;  // expired gas at the flow sensor, saturated
    float belt_tidal_volume_l = 0.5f;  // belts: the mean tidal volume the signal is scaled to
    float belt_ratio = 2.f;      // two belts: rib cage : abdomen weight after normalising each belt
    float hysteresis = 0.15f;    // breath detection thresholds, fraction of the robust peak flow
    float min_phase_s = 0.2f;    // shortest inspiration or expiration accepted
    float min_depth = 0.3f;      // volume hysteresis: a rise or fall below this x the median tidal volume
                                 // is merged (stacked inspirations, bumps), not counted as a breath
    float sigh_factor = 2.f;     // a breath deeper than this x the median tidal volume is a sigh
    bool trim_to_breaths = true; // cut to [first inhale onset, last inhale onset]: loops seamlessly
};

// One detected breath, in seconds of the imported (trimmed) clip.
struct DetectedBreath {
    double inhale_s = 0, exhale_s = 0, end_s = 0;  // end = next inhale onset
    double tidal_volume_l = 0;
    bool sigh = false;
};

// The processed recording, ready to fit: uniform samples of v (and s for two belts).
struct ImportedRecording {
    double rate_hz = 0;
    std::vector<double> volume_l;  // drift-corrected, end-expiratory level ~0, trimmed
    std::vector<double> share;     // chest share per sample (two belts only), else empty
    std::vector<DetectedBreath> breaths;
    std::vector<pn_clip_event> events;
    double breath_rate_bpm = 0, tidal_volume_l = 0, rest_level_l = 0;
    // What was detected or used, for the printed report and the metadata.
    // kind_how: "given", "from the header", "two belt columns" or "detected from the signal" (then
    // kind_evidence: sign changes per breath window, area balance about zero, plateaus mid-range);
    // clock: "given rate", "time column", "time column quantised by its printing", "time column, uneven".
    std::string kind, kind_how, unit, unit_how, columns, clock, drift;
    double kind_evidence[3] = {0, 0, 0};
    // inspiration: "positive" / "negative"; decided_by: "option", "header", "none" or the
    // physiological evidence that agreed ("I:E", "pause at the volume minimum", "flow shape");
    // votes: each one's -1..1 as recorded (+ = the rising side is inspiration); how: the report's words.
    std::string inspiration, inspiration_how, inspiration_decided_by;
    double inspiration_confidence = 0;  // 0..1 (1 when given or from the header)
    double inspiration_votes[3] = {0, 0, 0};
    double lowpass_hz = 0, residual_drift_l_per_min = 0, drift_before_l_per_min = 0;
    // Zero-flow offset, L/s, at the recording's first and last sample (a drifting zero), from
    // the end-expiratory pauses of `offset_pauses` breaths; how it was found.
    double zero_offset = 0, zero_offset_end = 0;
    size_t offset_pauses = 0;
    std::string offset_source, offset_how;  // source: "end-expiratory pauses" or "device zero"
    // Gas factors: measured inspired / expired flow x these = BTPS; the recording's own
    // expired/inspired balance per breath (median) after the offset; how the factors were chosen.
    double gas_inspired = 1, gas_expired = 1, gas_balance = 0;
    std::string gas_mode, gas_source, gas_how;  // mode: ambient, btps, factor, fitted; source: given, header, balance
    double loop_mismatch_l = 0, trim_start_s = 0, trim_end_s = 0;
    double source_start_s = 0;  // source time (the file's clock, seconds) of the clip's first sample
    bool trimmed = false;
    std::vector<std::string> report;  // human-readable lines: units, sign, rate, drift, ...
};

// Imports a spirometer (flow or volume) or belt recording from delimited text. `name` labels
// errors and the metadata. Bad input (empty, non-numeric, time going backwards, NaN, absurd
// rates outside 10 Hz..10 kHz, shorter than 10 s or two breaths) fails naming the line.
Status import_recording(std::string_view text, const std::string& name, const ClipImportOptions& options,
                        ImportedRecording& out);

// BTPS factor of gas at temperature T (deg C), relative humidity RH (0..1) and barometric
// pressure Pb (mmHg): the volume it takes in the lungs (37 C, saturated, PH2O 47 mmHg) per unit
// measured volume, from the ideal gas law for its dry part:
//   F = (310.15 / (273.15 + T)) * (Pb - RH * PH2O(T)) / (Pb - PH2O(37 C))
// with PH2O(T) the saturated vapour pressure (Magnus formula, Alduchov & Eskridge 1996:
// 6.1094 exp(17.625 T / (T + 243.04)) hPa; PH2O(37 C) = 47.0 mmHg). RH = 1 is ATPS; 22 C,
// 760 mmHg: 1.091 saturated, 1.105 at 50 %; 37 C saturated: exactly 1.
double btps_factor(double temperature_c, double pressure_mmhg, double relative_humidity = 1.0);

// ---- Curves --------------------------------------------------------------------------

// A fitted, quantized uniform cubic B-spline (the PN_CURVE_BSPLINE3_I16 encoding).
struct CurveFit {
    pn_curve_header header{};
    std::vector<int16_t> q;
    double max_error = 0;  // largest |curve - sample| over the samples it was fitted to
};

// Fits samples taken at `rate_hz` (t_k = k / rate) with the fewest control points whose
// quantized curve stays within `tolerance` of every sample (least squares, then Lawson
// reweighting toward the minimax fit). Fails when even one knot per sample cannot meet it.
Status fit_curve(std::span<const double> samples, double rate_hz, double tolerance, CurveFit& out);

// The curve at time t, in double precision (the runtime computes the same in float).
double evaluate_curve(const CurveFit& c, double t);

// ---- Clip assets ---------------------------------------------------------------------

struct RawClip {
    pn_clip_info info{};  // counts, flags and sizes are filled by write_clip
    CurveFit volume;
    bool has_share = false;
    CurveFit share;
    std::vector<pn_clip_event> events;
    std::string metadata_json = "{}";
};

struct ClipFitOptions {
    double tolerance_l = 0.01;     // volume curve tolerance, litres
    double share_tolerance = 0.01; // share curve tolerance
    float default_share = 0.6f;    // stored chest share when there is no share curve
};

// Fits the curves of an imported recording and fills the clip header and metadata.
Status build_clip(const ImportedRecording& rec, const std::string& source_name, const ClipFitOptions& options,
                  RawClip& out);

// Serialises a clip (format PN_CLIP_VERSION) after validating it; errors name the field.
Status write_clip(const RawClip& clip, std::vector<uint8_t>& out);

// Procedural clip: runs the runtime generator and fits the result.
struct BreathBakeOptions {
    pn_breath_params params{};   // from pn_breath_params_preset, then adjusted
    float seconds = 60.f;
    float recover_seconds = 0.f; // then this long in the rest state (exertion recovery)
    float start_effort = -1.f;   // effort at t = 0; < 0 = the state's target
    uint32_t seed = 1;
    double rate_hz = 100.0;      // generator sampling rate for the fit
    ClipFitOptions fit;
    std::string state_name;      // for the metadata
};
Status bake_breath(const BreathBakeOptions& options, RawClip& out);

// A trajectory sampled uniformly, t_k = k / rate_hz (an animator's keyed curves: the studio
// page's export): v in litres relative to the rest (mean) shape, optionally s(t), and events.
struct SampledTrajectory {
    double rate_hz = 100.0;
    std::vector<double> volume_l;       // at least 2 samples; duration = (count - 1) / rate_hz
    std::vector<double> share;          // chest share in [0, 1], one per volume sample, or empty (default_share)
    std::vector<pn_clip_event> events;  // sorted, inside [0, duration]
    bool loopable = false;              // the curves end where they start (PN_CLIP_FLAG_LOOPABLE)
    std::string source = "trajectory";  // labels errors and the metadata
    std::string generator = "pneuma::baker::build_clip_from_samples";
};
// Fits the samples' curves (v_zero rest mean, rest_level_l 0) within `options`' tolerances and
// fills the clip header (rate and tidal volume from the events) and metadata. Errors name the
// sample or event at fault.
Status build_clip_from_samples(const SampledTrajectory& trajectory, const ClipFitOptions& options, RawClip& out);

// Samples a .pnc at `rate_hz` from 0 to its duration and writes CSV lines
// "time_s,volume_l,chest_share" (volume in the file's convention, see pn_clip_info.v_zero).
// With `source_time` the first column is "source_time_s": the clip's time plus its metadata's
// source_start_s, the recording's own clock (fails for a clip without one).
Status clip_to_csv(std::span<const uint8_t> bytes, const std::string& name, double rate_hz, std::string& csv,
                   bool source_time = false);

// The metadata's source_start_s of an imported clip: where its t = 0 lies on the recording's
// clock, seconds. False for a clip without one (procedural, or written before it was stored).
bool clip_source_start(const pn_clip& clip, double& start_s);

// Describes a loaded clip as JSON (pneuma-bake info): curve sizes, compression against raw
// 100 Hz float samples, detected rate, tidal volume and events.
std::string describe_clip_json(const pn_clip& clip);

// ---- glTF animation ------------------------------------------------------------------

// A clip resampled into keyframes for a glTF morph-target weights channel of a baked character.
struct MorphWeightsOptions {
    double fps = 30.0;        // keyframes per second (plus a last key at the clip's end)
    uint32_t k = 0;           // bases (morph targets) used, 0 = all
    float share = -1.f;       // fixed chest share; < 0 = the clip's s(t)
    float volume_scale = 1.f;
    bool collapsed = false;   // two targets A(s), B(s) (pn_collapse) with weights (1, v); needs a fixed share
};
struct MorphWeightsAnimation {
    std::vector<float> times;    // keyframe times, seconds
    uint32_t target_count = 0;   // morph targets per frame
    std::vector<float> weights;  // times.size() x target_count, the layout of a glTF weights sampler output
    // collapsed only: targets A and B (affected_count float3 each) and their vertex indices
    std::vector<float> target_a, target_b;
    std::vector<uint32_t> affected;
};
// The weights animation of `clip` played on `baked`: the sampler input and output arrays.
// append_clip_animation (pneuma/baker/clip_gltf.hpp, in pneuma::baker) writes them into a
// tinygltf model as an animation with a weights channel.
Status clip_morph_weights(const pn_clip& clip, const pn_baked& baked, const MorphWeightsOptions& options,
                          MorphWeightsAnimation& out);

}  // namespace pneuma::baker
