// pneuma-bake breath: bake procedural breathing (the runtime generator) into a breath clip.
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
    "usage: pneuma-bake breath --state rest|deep|exertion|panting|speech|sinusoid --out OUT.pnc [options]\n"
    "options:\n"
    "  --seconds S          length (default 60)\n"
    "  --recover S          then S seconds recovering toward rest (exertion)\n"
    "  --start-effort E     effort at t = 0 in [0, 1] (default: the state's)\n"
    "  --seed N             per-NPC seed for breath-to-breath variability (default 1)\n"
    "  --bpm X  --tidal-volume L  --inspiration-fraction F  --pause-fraction F\n"
    "  --variability X  --sigh-interval S  --sigh-factor X  --chest-share S\n"
    "  --amplitude L  --frequency HZ   (sinusoid)\n"
    "  --phrases START:DUR,START:DUR,...   (speech; seconds)\n"
    "  --tolerance L        fit tolerance (default 0.01)\n"
    "  --sample-rate HZ     generator sampling for the fit (default 100)";

}  // namespace

int cmd_breath(const Args& args) {
    std::map<std::string, std::string> o;
    for (size_t i = 0; i < args.size(); ++i) {
        if (args[i].rfind("--", 0) != 0 || i + 1 >= args.size())
            return fail("breath: bad argument '" + args[i] + "'\n" + kUsage);
        o[args[i].substr(2)] = args[i + 1];
        ++i;
    }
    if (!o.count("state") || !o.count("out")) return fail(std::string("breath: need --state and --out\n") + kUsage);
    const std::map<std::string, pn_breath_state> states = {{"sinusoid", PN_BREATH_SINUSOID}, {"rest", PN_BREATH_REST},
                                                           {"deep", PN_BREATH_DEEP},         {"exertion", PN_BREATH_EXERTION},
                                                           {"panting", PN_BREATH_PANTING},   {"speech", PN_BREATH_SPEECH}};
    if (!states.count(o["state"])) return fail("breath: unknown state '" + o["state"] + "'\n" + kUsage);
    baker::BreathBakeOptions b;
    b.state_name = o["state"];
    pn_breath_params_preset(states.at(o["state"]), &b.params);
    std::vector<pn_speech_phrase> phrases;
    for (const auto& [k, v] : o) {
        if (k == "state" || k == "out") continue;
        if (k == "phrases") {
            size_t at = 0;
            while (at < v.size()) {
                size_t comma = v.find(',', at);
                if (comma == std::string::npos) comma = v.size();
                const std::string item = v.substr(at, comma - at);
                pn_speech_phrase p{};
                if (std::sscanf(item.c_str(), "%f:%f", &p.start_s, &p.duration_s) != 2)
                    return fail("breath: --phrases item '" + item + "' is not START:DURATION");
                phrases.push_back(p);
                at = comma + 1;
            }
            continue;
        }
        char* end = nullptr;
        const double x = std::strtod(v.c_str(), &end);
        if (end == v.c_str() || *end != '\0' || !std::isfinite(x)) return fail("breath: --" + k + " needs a number");
        const float f = (float)x;
        if (k == "seconds") b.seconds = f;
        else if (k == "recover") b.recover_seconds = f;
        else if (k == "start-effort") b.start_effort = f;
        else if (k == "seed") b.seed = (uint32_t)x;
        else if (k == "bpm") b.params.rate_bpm = f;
        else if (k == "tidal-volume") b.params.tidal_volume_l = f;
        else if (k == "inspiration-fraction") b.params.inspiration_fraction = f;
        else if (k == "pause-fraction") b.params.pause_fraction = f;
        else if (k == "variability") b.params.variability = f;
        else if (k == "sigh-interval") b.params.sigh_interval_s = f;
        else if (k == "sigh-factor") b.params.sigh_factor = f;
        else if (k == "chest-share") b.params.chest_share = b.params.exertion_chest_share = f;
        else if (k == "amplitude") b.params.amplitude_l = f;
        else if (k == "frequency") b.params.frequency_hz = f;
        else if (k == "tolerance") b.fit.tolerance_l = x;
        else if (k == "sample-rate") b.rate_hz = x;
        else return fail("breath: unknown option --" + k + "\n" + kUsage);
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
    if (baker::Status s = baker::write_file_atomic(o["out"], std::span<const uint8_t>(bytes)); !s) return fail(s.message());
    std::printf("state %s, %.2f s: rate %.2f /min, tidal volume %.3f L, %zu events; volume curve %zu control points, "
                "max error %.5f L\nwrote %s: %zu bytes\n",
                o["state"].c_str(), clip.info.duration_s, clip.info.breath_rate_bpm, clip.info.tidal_volume_l,
                clip.events.size(), clip.volume.q.size(), clip.volume.max_error, o["out"].c_str(), bytes.size());
    return 0;
}

}  // namespace pneuma::tool
