// libFuzzer harness: the spirometer / respiration-belt CSV importer (parse_table, import_recording
// with detected and with stated columns, rate, kind, gas and sign), then curve fitting and the
// .pnc writer on whatever it accepts, the runtime loader on what the writer produced, and the
// curve on the source's clock (clip_to_csv with source_time).
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "pneuma/baker/clip.hpp"
#include "pneuma/clip.h"

using namespace pneuma::baker;

namespace {

void import_and_bake(std::string_view text, const ClipImportOptions& o) {
    ImportedRecording rec;
    if (!import_recording(text, "fuzz.csv", o, rec)) return;
    RawClip clip;
    if (!build_clip(rec, "fuzz.csv", ClipFitOptions{}, clip)) return;
    std::vector<uint8_t> bytes;
    if (!write_clip(clip, bytes)) return;
    // What the writer produced must load (the importer's output is the runtime's input).
    void* aligned = std::aligned_alloc(16, (bytes.size() + 15) & ~size_t(15));
    std::copy(bytes.begin(), bytes.end(), (uint8_t*)aligned);
    pn_clip c;
    if (pn_clip_load(aligned, bytes.size(), &c) != PN_OK) std::abort();
    std::free(aligned);
    // The curve on the recording's own clock (every imported clip stores one).
    std::string csv;
    if (!clip_to_csv(bytes, "fuzz.pnc", 1.0, csv, true)) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string_view text((const char*)data, size);
    Table t;
    (void)parse_table(text, "fuzz.csv", t);
    import_and_bake(text, ClipImportOptions{});
    ClipImportOptions belt;  // stated: no time column, 25 Hz, two belts
    belt.time_column = "none";
    belt.sample_rate_hz = 25.f;
    belt.kind = SignalKind::belt;
    belt.signal_column = "1";
    belt.abdomen_column = "2";
    import_and_bake(text, belt);
    ClipImportOptions flow;  // stated: flow in L/min, time in ms
    flow.kind = SignalKind::flow;
    flow.unit = SignalUnit::litres_per_minute;
    flow.time_scale = 0.001f;
    flow.trim_to_breaths = false;
    import_and_bake(text, flow);
    ClipImportOptions ambient;  // stated: gas at room conditions, inspiration negative, fitted drift
    ambient.gas = ClipImportOptions::Gas::ambient;
    ambient.room_temperature_c = 30.f;
    ambient.inspiration_sign = -1;
    ambient.drift = DriftMethod::gas_factor;
    import_and_bake(text, ambient);
    return 0;
}
