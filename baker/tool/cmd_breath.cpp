// pneuma-bake breath: bake procedural breathing (the runtime generator) into a breath clip.
#include <cstdio>
#include <vector>

#include "commands.hpp"
#include "pneuma/baker/clip.hpp"
#include "pneuma/baker/io.hpp"

namespace pneuma::tool {

namespace {

const std::vector<std::pair<std::string, pn_breath_state>> kStates = {
    {"rest", PN_BREATH_REST},       {"deep", PN_BREATH_DEEP},     {"exertion", PN_BREATH_EXERTION},
    {"panting", PN_BREATH_PANTING}, {"speech", PN_BREATH_SPEECH}, {"sinusoid", PN_BREATH_SINUSOID}};

// The generator settings an option overrides; the rest keep the state's preset.
struct Tweak {
    const char* name;
    const char* type;
    const char* description;
    CLI::Validator check;
    void (*apply)(pn_breath_params& p, float x);
};

const Tweak kTweaks[] = {
    {"--bpm", "X", "breaths per minute (at rest; exertion rises from it)", in_range(1, 300), [](pn_breath_params& p, float x) { p.rate_bpm = x; }},
    {"--tidal-volume", "L", "tidal volume, litres", in_range(0, 6), [](pn_breath_params& p, float x) { p.tidal_volume_l = x; }},
    {"--inspiration-fraction", "F", "inspiration time / breath period", in_range(0, 1), [](pn_breath_params& p, float x) { p.inspiration_fraction = x; }},
    {"--pause-fraction", "F", "end-expiratory pause / expiration time", in_range(0, 1), [](pn_breath_params& p, float x) { p.pause_fraction = x; }},
    {"--variability", "X", "breath-to-breath variation of period and depth (coefficient of variation, 0: none)", at_least(0),
     [](pn_breath_params& p, float x) { p.variability = x; }},
    {"--sigh-interval", "S", "mean time between sighs, seconds (0: never)", at_least(0), [](pn_breath_params& p, float x) { p.sigh_interval_s = x; }},
    {"--sigh-factor", "X", "sigh depth, times the tidal volume", at_least(0), [](pn_breath_params& p, float x) { p.sigh_factor = x; }},
    {"--chest-share", "S", "breathing type s of the clip: 0 stomach .. 1 chest (also at full exertion)", in_range(0, 1),
     [](pn_breath_params& p, float x) { p.chest_share = p.exertion_chest_share = x; }},
    {"--amplitude", "L", "sinusoid: amplitude, litres (tidal volume = 2 x amplitude)", at_least(0), [](pn_breath_params& p, float x) { p.amplitude_l = x; }},
    {"--frequency", "HZ", "sinusoid: frequency, Hz", above(0), [](pn_breath_params& p, float x) { p.frequency_hz = x; }},
};

// The presets' main settings, so that help shows what each state starts from.
std::string preset_table() {
    std::string t = "State presets (--state; the generator options above override them):\n";
    for (const auto& [name, st] : kStates) {
        pn_breath_params p;
        pn_breath_params_preset(st, &p);
        char line[240];
        if (st == PN_BREATH_SINUSOID)
            std::snprintf(line, sizeof line, "  %-10s amplitude %.2f L, frequency %.2f Hz, chest share %.2f\n", name.c_str(), p.amplitude_l,
                          p.frequency_hz, p.chest_share);
        else if (st == PN_BREATH_EXERTION)
            std::snprintf(line, sizeof line, "  %-10s from %.1f breaths/min and %.2f L at rest to %.1f breaths/min and %.2f L at full effort, "
                          "chest share %.2f to %.2f\n", name.c_str(), p.rate_bpm, p.tidal_volume_l, p.max_rate_bpm, p.max_tidal_volume_l,
                          p.chest_share, p.exertion_chest_share);
        else
            std::snprintf(line, sizeof line, "  %-10s %.1f breaths/min, tidal volume %.2f L, inspiration fraction %.2f, chest share %.2f\n",
                          name.c_str(), p.rate_bpm, p.tidal_volume_l, p.inspiration_fraction, p.chest_share);
        t += line;
    }
    return t;
}

struct BreathArgs {
    baker::BreathBakeOptions b;
    pn_breath_state state = PN_BREATH_REST;
    std::string out, phrases;
    std::vector<std::pair<const Tweak*, float>> tweaks;  // in the order given
};

int run_breath(BreathArgs& a) {
    baker::BreathBakeOptions& b = a.b;
    for (const auto& [name, st] : kStates)
        if (st == a.state) b.state_name = name;
    pn_breath_params_preset(a.state, &b.params);
    for (const auto& [t, x] : a.tweaks) t->apply(b.params, x);
    std::vector<pn_speech_phrase> phrases;
    for (size_t at = 0; at < a.phrases.size();) {
        size_t comma = a.phrases.find(',', at);
        if (comma == std::string::npos) comma = a.phrases.size();
        const std::string item = a.phrases.substr(at, comma - at);
        pn_speech_phrase p{};
        if (std::sscanf(item.c_str(), "%f:%f", &p.start_s, &p.duration_s) != 2)
            usage_error("--phrases: item '" + item + "' is not START:DURATION (seconds)");
        phrases.push_back(p);
        at = comma + 1;
    }
    if (!phrases.empty()) {
        b.params.phrases = phrases.data();
        b.params.phrase_count = (uint32_t)phrases.size();
    }
    if (b.params.state != PN_BREATH_SINUSOID) b.params.rest_level_l = pn_breath_rest_mean(&b.params);
    baker::RawClip clip;
    if (baker::Status s = baker::bake_breath(b, clip); !s) return fail(s.message());
    std::vector<uint8_t> bytes;
    if (baker::Status s = baker::write_clip(clip, bytes); !s) return fail(s.message());
    if (baker::Status s = baker::write_file_atomic(a.out, std::span<const uint8_t>(bytes)); !s) return fail(s.message());
    std::printf("state %s, %.2f s: rate %.2f /min, tidal volume %.3f L, %zu events; volume curve %zu control points, "
                "max error %.5f L\nwrote %s: %zu bytes\n",
                b.state_name.c_str(), clip.info.duration_s, clip.info.breath_rate_bpm, clip.info.tidal_volume_l,
                clip.events.size(), clip.volume.q.size(), clip.volume.max_error, a.out.c_str(), bytes.size());
    return 0;
}

}  // namespace

Runner cmd_breath(CLI::App& app) {
    app.description(
        "bake procedural breathing into a breath clip\n\n"
        "Runs the runtime's breathing generator (the same one pn_breath_npc_update plays live) in a state (rest,\n"
        "deep, exertion, panting, speech, or the paper's sinusoid) and fits its volume curve into a .pnc clip, with\n"
        "the breath events (inhale and exhale onsets, sighs), ready to play per NPC or to animate a baked glTF\n"
        "(bake --clip). Prints the clip's rate, tidal volume and size. Docs: docs/clips.md.\n");
    app.footer(preset_table());
    auto a = std::make_shared<BreathArgs>();
    add_choice(app, "--state", a->state, kStates, "breathing state, its preset below")->required();
    app.add_option("--out", a->out, "the clip to write")->type_name("OUT.pnc")->required();
    app.add_option("--seconds", a->b.seconds, "clip length, seconds")->type_name("S")->check(above(0));
    app.add_option("--recover", a->b.recover_seconds, "then this long recovering toward rest (exertion), seconds")->type_name("S")->check(at_least(0));
    app.add_option("--start-effort", a->b.start_effort, "effort at t = 0, 0 rest .. 1 full exertion")
        ->type_name("E")->check(in_range(0, 1))->default_str("the state's");
    app.add_option("--seed", a->b.seed, "per-NPC seed of the breath-to-breath variability")->type_name("N")->check(at_least(0));
    for (const Tweak& t : kTweaks) {
        const Tweak* tp = &t;
        app.add_option_function<float>(t.name, [a, tp](const float& x) { a->tweaks.emplace_back(tp, x); }, t.description)
            ->type_name(t.type)->check(t.check)->default_str("the state's");
    }
    app.add_option("--phrases", a->phrases, "speech: the phrases, START:DURATION in seconds, comma-separated (e.g. 1:3,5.5:2)")
        ->type_name("LIST");
    app.add_option("--tolerance", a->b.fit.tolerance_l, "volume curve fit tolerance, litres")->type_name("L")->check(above(0));
    app.add_option("--sample-rate", a->b.rate_hz, "generator sampling for the fit, Hz")->type_name("HZ")->check(above(0));
    return [a] { return run_breath(*a); };
}

}  // namespace pneuma::tool
