// Internals of the spirometer / belt importer, shared by its stages (not installed):
// signal primitives (clip_signal.cpp), the clock (clip_clock.cpp), the evidence for signal
// kind and inspiration sign (clip_evidence.cpp), zero offset and gas factors (clip_gas.cpp).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "pneuma/baker/clip.hpp"

namespace pneuma::baker::clip_detail {

// ---- text and statistics
std::string lower(std::string s);
bool contains(const std::string& s, const char* k);
std::string fmt(const char* f, double x);
double percentile(std::vector<double> x, double p);
double median(std::vector<double> x);
double slope(const std::vector<double>& x, const std::vector<double>& y);  // least squares

// ---- signals (uniform samples at `rate`)
// Second-order Butterworth low-pass, forward and backward (zero phase), odd reflection padding
// about the end samples or, with pivot_s > 0, about the mean of the first / last pivot_s seconds.
std::vector<double> lowpass_zero_phase(const std::vector<double>& x, double fc, double rate, double pivot_s = 0);
std::vector<double> derivative(const std::vector<double>& x, double rate);  // central differences
std::vector<double> integrate(const std::vector<double>& q, double rate);   // trapezoid, from 0
// x minus its centred moving average over `window_s` (prefix sums).
std::vector<double> detrend_moving(const std::vector<double>& x, double rate, double window_s);

// Breath phases: flow zero crossings with hysteresis and a minimum phase, then a volume
// hysteresis (shallow rises and falls are merged). inhale[j] < exhale[j] < inhale[j+1]: the
// end-expiratory minima and end-inspiratory maxima of v.
struct Onsets {
    std::vector<size_t> inhale, exhale;
};
Onsets detect_breaths(const std::vector<double>& v, const std::vector<double>& q, double rate, double hysteresis,
                      double min_phase_s, double min_depth);

// ---- columns, units and kinds by name (clip_columns.cpp)
struct Columns {
    int time = -1, signal = -1, abdomen = -1;  // -1 = none
};
Status choose_columns(const Table& t, const ClipImportOptions& opt, const std::string& name, Columns& out);
SignalUnit unit_from_name(const std::string& header_cell);
SignalKind kind_from_name(const std::string& header_cell);
bool is_flow_unit(SignalUnit u);
bool is_volume_unit(SignalUnit u);
const char* unit_name(SignalUnit u);
double unit_to_si(SignalUnit u);  // to L/s or L

// ---- clock (clip_clock.cpp)
struct Clock {
    double rate_hz = 0;
    double start_s = 0;         // source time of the first sample of the uniform grid
    bool resample = false;      // the rows are unevenly timed: resample them at `time` onto the grid
    std::vector<double> time;   // the rows' times in seconds (resample only)
    std::string how;            // short: "given rate", "time column", ...
    std::vector<std::string> report;
};
// The uniform clock of the rows: a stated rate, the time column, or the uniform clock a time
// column quantised by its printing implies. Gaps, reversals and stalls fail naming the line.
Status resolve_clock(const Table& t, int tcol, const ClipImportOptions& opt, const std::string& name, Clock& out);
// Linear interpolation of x (at times `time`) onto time.front() + k / rate, k < n.
std::vector<double> resample_uniform(const std::vector<double>& time, const std::vector<double>& x, double rate, size_t n);

// ---- evidence (clip_evidence.cpp)
// What the signal's own shape says about its kind: a flow swings through its physical zero in
// every breath with balanced areas, and its pauses sit mid-range (at zero flow, between the two
// lobes); a volume or belt trace carries an arbitrary level and its pauses sit at an extreme.
struct KindEvidence {
    SignalKind kind = SignalKind::automatic;  // automatic = split, refuse
    double period_s = 0;         // dominant breathing period (autocorrelation)
    double crossing = 0;         // fraction of breath-long windows in which the signal changes sign
    double balance = 0;          // |mean| / mean |x|: 0 = balanced areas about zero, 1 = one-signed
    double pause_mid = 0;        // fraction of plateau time at mid-range (vs at the extremes)
    double plateau_fraction = 0; // fraction of time on plateaus
    bool volume_plausible_l = false, volume_plausible_ml = false, normalised = false;
    std::string how;             // the measurements, for the report or the refusal
};
KindEvidence detect_kind(const std::vector<double>& x, double rate);

// The inspiration sign from physiology, on a volume-like curve (rising = the hypothesis
// "inspiration positive"): inspiration shorter than expiration, pauses at the volume minimum,
// expiration front-loaded (passive recoil) where inspiration is not.
struct SignEvidence {
    int sign = 0;                // +1, -1, 0 = undecided
    double confidence = 0;       // 0..1
    double ie_vote = 0, pause_vote = 0, shape_vote = 0;  // each -1..1 (+ = inspiration positive)
    double rise_s = 0, fall_s = 0, bottom_dwell = 0, top_dwell = 0, rise_mid = 0, fall_mid = 0;
    size_t breaths = 0;
    std::string how;
};
SignEvidence detect_sign(const std::vector<double>& v, double rate, const ClipImportOptions& opt);

// Header words about the sign ("insp", "exp", "+in", "exp+", "inspiration negative", ...) in
// the signal column's name or the file's comment lines: +1, -1, or 0 when silent. `said`
// receives the words that decided.
int sign_from_words(const std::string& text, std::string& said);

// ---- zero offset and gas (clip_gas.cpp)
// The zero-flow offset read from the flow itself: the flattest stretch of each end-expiratory
// pause (the volume minimum), a robust line through them over time (a drifting zero).
struct ZeroOffset {
    double at_start = 0, at_end = 0;  // L/s at the first and last sample
    double start_s = 0, end_s = 0;    // the span the line is evaluated on (seconds of the grid)
    size_t pauses = 0, candidates = 0;
    bool measured = false;
    double at(double t) const { return end_s > start_s ? at_start + (at_end - at_start) * (t - start_s) / (end_s - start_s) : at_start; }
};
ZeroOffset estimate_zero_offset(const std::vector<double>& q, double rate, const Onsets& on);

// Inspired and expired gas factors (measured volume -> BTPS) and where they came from.
struct GasFactors {
    double inspired = 1, expired = 1;
    double balance = 0, balance_spread = 0;  // median expired / inspired volume per breath (after the offset), and its IQR
    size_t breaths = 0;
    std::string mode, how;
};
// Measured expired/inspired volume per breath (median and inter-quartile range).
void gas_balance(const std::vector<double>& q, double rate, const Onsets& on, double& median_ratio, double& iqr, size_t& breaths);
// Gas words in the header or comments: "BTPS" (already body conditions), "ATPS" (ambient), or
// "BTPS factor 1.10" (the inspired factor). Returns false when silent.
bool gas_from_words(const std::string& text, ClipImportOptions::Gas& mode, double& factor, std::string& said);

}  // namespace pneuma::baker::clip_detail
