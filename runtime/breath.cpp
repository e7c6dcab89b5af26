// Procedural breathing (the paper's sinusoid and a physiological breath-by-breath generator)
// and per-NPC playback: clips, crossfades, controls and events. Allocation-free.
//
// Breath shape (PHYSIOLOGY.md, Benchetrit 2000): inspiration is active with a rounded flow
// peak (half-cosine volume, zero flow at both ends); passive expiration has its flow peak
// early and decays roughly exponentially; a short end-expiratory pause follows. Each breath
// goes from its start level v0 up to `peak` and down to `v_end`, so changing targets (effort,
// speech, sighs) never makes the volume jump.
#include <math.h>
#include <string.h>

#include "clip_internal.h"

static_assert(sizeof(pn_clip_cursor) == 24, "pn_clip_cursor layout");
static_assert(sizeof(pn_breath_gen) == 48, "pn_breath_gen layout");
static_assert(sizeof(pn_breath_npc) <= 128, "pn_breath_npc must stay within 128 bytes");

namespace {

enum : uint16_t { kNormal = 0, kSigh = 1, kSpeech = 2, kHold = 3, kFresh = 0xFFFF };

constexpr float kPi = 3.14159265358979f;
// Passive expiration flow q(u) = (1 - e^{-beta u}) (e^{-alpha u} - e^{-alpha}) on u in [0, 1]:
// zero at both ends (no flow step), peak early, then an exponential decay (alpha = decay).
constexpr float kRise = 10.f;  // beta: the flow rises within the first tenth of the expiration

float clampf(float x, float lo, float hi) { return x < lo ? lo : (x > hi ? hi : x); }
float lerpf(float a, float b, float t) { return a + (b - a) * t; }
float smooth01(float x) {
    x = clampf(x, 0.f, 1.f);
    return x * x * (3.f - 2.f * x);
}

uint32_t xorshift(uint32_t& s) {
    s ^= s << 13;
    s ^= s >> 17;
    s ^= s << 5;
    return s;
}
float uniform01(uint32_t& s) { return (float)(xorshift(s) >> 8) * (1.f / 16777216.f); }
// Approximately standard normal: a sum of four uniforms, rescaled, clamped to +-2.5.
float normalish(uint32_t& s) {
    const float x = (uniform01(s) + uniform01(s) + uniform01(s) + uniform01(s) - 2.f) * 1.7320508f;
    return clampf(x, -2.5f, 2.5f);
}
uint32_t hash32(uint32_t x) {
    x ^= x >> 16;
    x *= 0x7feb352dU;
    x ^= x >> 15;
    x *= 0x846ca68bU;
    x ^= x >> 16;
    return x;
}
// A fixed per-NPC number in [-1, 1]: the NPC's stable breathing signature along axis `k`.
float signature(uint32_t seed, uint32_t k) { return (float)(hash32(seed * 0x9E3779B9u + k * 0x85EBCA6Bu) >> 8) / 8388608.f - 1.f; }

// Integral of the passive expiration flow over [0, u], see kRise.
float passive_integral(float u, float alpha) {
    const float ea = expf(-alpha);
    const float eau = expf(-alpha * u), ebu = expf(-kRise * u);
    return (1.f - eau) / alpha - (1.f - eau * ebu) / (alpha + kRise) - ea * u + ea * (1.f - ebu) / kRise;
}
// Controlled expiration: flow (1 - e^{-beta u})(1 - e^{-beta (1-u)}), a plateau with soft ends.
float linear_integral(float u) {
    const float eb = expf(-kRise);
    return u - (1.f - expf(-kRise * u)) / kRise - eb * (expf(kRise * u) - 1.f) / kRise + eb * u;
}
// Fraction of the expiration done at u in [0, 1], for each shape.
float expiration_progress(uint32_t shape, float u, float alpha) {
    u = clampf(u, 0.f, 1.f);
    switch (shape) {
        case PN_EXPIRATION_COSINE: return 0.5f - 0.5f * cosf(kPi * u);
        case PN_EXPIRATION_LINEAR: return linear_integral(u) / linear_integral(1.f);
        default: return passive_integral(u, alpha) / passive_integral(1.f, alpha);
    }
}

bool finite_in(float x, float lo, float hi) { return isfinite(x) && x >= lo && x <= hi; }

// Effective breathing parameters at the current effort.
struct Breath {
    float rate_bpm, vt, ti_frac, pause_frac, decay, eelv, share;
};

Breath at_effort(const pn_breath_params& p, float e) {
    Breath b;
    // VT rises first, then rate (PHYSIOLOGY.md, exertion).
    const float ev = smooth01(e / 0.6f), er = smooth01((e - 0.3f) / 0.7f);
    b.vt = lerpf(p.tidal_volume_l, p.max_tidal_volume_l, ev);
    b.rate_bpm = lerpf(p.rate_bpm, p.max_rate_bpm, er);
    b.ti_frac = lerpf(p.inspiration_fraction, p.max_inspiration_fraction, e);
    b.pause_frac = p.pause_fraction * (1.f - e);
    b.decay = lerpf(p.expiration_decay, 1.5f, e);  // expiration turns active: flatter flow
    b.eelv = p.exertion_eelv_l * e;
    b.share = lerpf(p.chest_share, p.exertion_chest_share, e);
    return b;
}

// Duration of breath g's full cycle.
float cycle(const pn_breath_gen& g) { return g.ti + g.te + g.tp; }

// Starts the breath that begins at g.clock (g.t already reset). Returns event bits emitted
// at its start.
uint32_t begin_breath(pn_breath_gen& g, const pn_breath_params& p) {
    g.v0 = g.v_end;
    if (p.state == PN_BREATH_SINUSOID) {
        const float half = 0.5f / p.frequency_hz;
        g.kind = kNormal;
        g.ti = g.te = half;
        g.tp = 0.f;
        g.peak = p.amplitude_l;
        g.v_end = -p.amplitude_l;
        return 1u << PN_EVENT_INHALE;
    }
    const Breath b = at_effort(p, g.effort);
    const float var = p.variability;
    // Per-NPC signature (scaled by the variability): rate +-8%, depth +-10%, Ti/Ttot +-0.03.
    const float sig = var > 0.f ? clampf(var / 0.1f, 0.f, 2.f) : 0.f;
    float period = 60.f / (b.rate_bpm * (1.f + 0.08f * sig * signature(g.seed, 1)));
    float vt = b.vt * (1.f + 0.10f * sig * signature(g.seed, 2));
    const float ti_frac = clampf(b.ti_frac + 0.03f * sig * signature(g.seed, 3), 0.1f, 0.9f);
    if (var > 0.f) {
        period *= clampf(1.f + var * normalish(g.rng), 0.5f, 1.5f);
        vt *= clampf(1.f + var * normalish(g.rng), 0.4f, 1.6f);
    }

    if (p.state == PN_BREATH_SPEECH && g.phrase < p.phrase_count) {
        // Skip phrases already over, then schedule around the next one.
        while (g.phrase < p.phrase_count && p.phrases[g.phrase].start_s + p.phrases[g.phrase].duration_s <= g.clock)
            ++g.phrase;
        if (g.phrase < p.phrase_count) {
            const pn_speech_phrase& ph = p.phrases[g.phrase];
            const float len = ph.duration_s;
            // Quick inspiration (0.3-0.8 s), deeper before longer phrases (Winkworth 1995).
            float tin = clampf(0.3f + 0.06f * len, 0.3f, 0.8f);
            const float lead = ph.start_s - g.clock;
            if (lead > tin + period) {
                // Room for a quiet breath first (falls through to a normal breath below).
            } else if (lead > tin) {
                g.kind = kHold;  // wait at the current level until the inhale must start
                g.ti = g.te = 0.f;
                g.tp = lead - tin;
                g.peak = g.v_end = g.v0;
                return 0u;
            } else {
                tin = clampf(lead, 0.1f, tin);
                g.kind = kSpeech;
                g.ti = tin;
                g.te = fmaxf(0.1f, ph.start_s + len - (g.clock + tin));
                g.tp = 0.f;
                g.peak = fmaxf(g.v0, p.speech_end_level_l) + clampf(0.4f + 0.1f * len, 0.5f, 1.6f);
                g.v_end = p.speech_end_level_l;
                ++g.phrase;
                return 1u << PN_EVENT_INHALE;
            }
        }
    }

    uint32_t bits = 1u << PN_EVENT_INHALE;
    g.kind = kNormal;
    g.ti = period * ti_frac;
    const float texp = period - g.ti;
    g.tp = texp * b.pause_frac;
    g.te = texp - g.tp;
    g.v_end = b.eelv;
    g.peak = fmaxf(g.v0, b.eelv) + vt;
    if (p.sigh_interval_s > 0.f && uniform01(g.rng) < period / p.sigh_interval_s) {
        // Sigh: a normal inspiration with a second one stacked on top, to 2-3 x VT, a long
        // expiration and a pause of a few seconds (Perez-Padilla 1983; Vlemincx 2010).
        g.kind = kSigh;
        g.peak = fmaxf(g.v0, b.eelv) + vt * p.sigh_factor;
        g.ti *= 1.8f;
        g.te *= 2.0f;
        g.tp = 2.f + 2.f * uniform01(g.rng);
        bits |= 1u << PN_EVENT_SIGH;
    }
    return bits;
}

// Level of the current breath at g.t (relative to FRC).
float breath_level(const pn_breath_gen& g, const pn_breath_params& p) {
    const float t = g.t;
    if (t < g.ti) {
        const float u = t / g.ti;
        if (g.kind == kSigh) {
            // Two stacked inspirations: the first 45% of the time reaches 40% of the depth.
            const float mid = g.v0 + 0.4f * (g.peak - g.v0);
            if (u < 0.45f) return g.v0 + (mid - g.v0) * (0.5f - 0.5f * cosf(kPi * u / 0.45f));
            return mid + (g.peak - mid) * (0.5f - 0.5f * cosf(kPi * (u - 0.45f) / 0.55f));
        }
        return g.v0 + (g.peak - g.v0) * (0.5f - 0.5f * cosf(kPi * u));
    }
    if (t < g.ti + g.te) {
        uint32_t shape = p.expiration;
        if (g.kind == kSpeech) shape = PN_EXPIRATION_LINEAR;
        if (p.state == PN_BREATH_SINUSOID) shape = PN_EXPIRATION_COSINE;
        const float alpha = p.state == PN_BREATH_SINUSOID ? 1.f : lerpf(p.expiration_decay, 1.5f, g.effort);
        return g.peak - (g.peak - g.v_end) * expiration_progress(shape, (t - g.ti) / g.te, alpha);
    }
    return g.v_end;
}

void emit(uint32_t bits, float age, uint32_t& count, uint32_t* events, float* ages, uint32_t max_events) {
    for (uint32_t k = 0; k < PN_EVENT_KIND_COUNT; ++k) {
        if (!(bits & (1u << k))) continue;
        if (count < max_events) {
            if (events) events[count] = k;
            if (ages) ages[count] = age;
        }
        ++count;
    }
}

float ease(float fade) { return smooth01(fade); }

// Clip events crossed going forward from clip time t0 by dt >= 0; returns the new clip time.
// `cur.next_event` is the first event not yet reported. A looping clip reports each event at
// most once per update, however long the step.
float advance_clip(const pn_clip& c, pn_clip_cursor& cur, float t0, float dt, bool loop, pn_breath_event* out,
                   uint32_t max_events, uint32_t& count, uint32_t& mask) {
    const float d = c.info->duration_s;
    const uint32_t n = c.info->event_count;
    const float t1 = t0 + dt;
    const float end = loop ? (dt >= d ? t0 + d : t1) : (t1 > d ? d : t1);
    float base = 0.f;  // start of the lap being walked, in unwrapped time
    uint32_t idx = cur.next_event, reported = 0;
    while (reported < n) {
        if (idx >= n) {
            if (!loop || base + d > end) break;  // the lap ends after this step does
            base += d;
            idx = 0;
        }
        const pn_clip_event& e = c.events[idx];
        const float te = base + e.time_s;
        if (te > end) break;
        if (count < max_events && out) out[count] = pn_breath_event{e.kind, (loop ? t1 : end) - te};
        mask |= 1u << e.kind;
        ++count;
        ++reported;
        ++idx;
    }
    const float w = loop ? pn_clip_wrap_time(&c, t1, 1) : end;
    if (loop && dt >= d) {
        // Laps were skipped: place the cursor after the events at or before the new time.
        idx = pneuma::detail::clip_first_event_at_or_after(c, w);
        while (idx < n && c.events[idx].time_s <= w) ++idx;
    }
    cur.next_event = idx;
    return w;
}

}  // namespace

extern "C" {

pn_result pn_breath_params_preset(pn_breath_state state, pn_breath_params* out) {
    if (!out) return PN_ERROR_NULL_ARGUMENT;
    if ((unsigned)state >= (unsigned)PN_BREATH_STATE_COUNT_) return PN_ERROR_INVALID_ARGUMENT;
    pn_breath_params p;
    memset(&p, 0, sizeof(p));
    p.state = (uint32_t)state;
    p.expiration = PN_EXPIRATION_PASSIVE;
    // Sinusoid defaults: a quiet resting breath (VT 0.5 L at 15 /min).
    p.amplitude_l = 0.25f;
    p.frequency_hz = 0.25f;
    // Rest (PHYSIOLOGY.md: 12-20 /min, median ~13; VT 0.4-0.6 L; Ti/Ttot ~0.41; sighs ~every 5 min).
    p.rate_bpm = 13.f;
    p.tidal_volume_l = 0.5f;
    p.inspiration_fraction = 0.41f;
    p.pause_fraction = 0.2f;
    p.expiration_decay = 4.f;
    p.variability = 0.1f;
    p.sigh_interval_s = 300.f;
    p.sigh_factor = 2.5f;
    p.chest_share = 0.7f;  // upright: rib cage dominates, abdomen ~1/4..1/3
    // Exertion (Blackie 1991: peak VT ~2.7 L M / 1.9 L F, rate 36 +- 9; Ti/Ttot -> 0.5).
    p.effort = 0.f;
    p.effort_rise_s = 20.f;
    p.effort_recovery_s = 60.f;
    p.max_rate_bpm = 36.f;
    p.max_tidal_volume_l = 2.2f;
    p.max_inspiration_fraction = 0.5f;
    p.exertion_eelv_l = -0.4f;
    p.exertion_chest_share = 0.67f;  // abdomen ~1/3 in exercise
    p.speech_end_level_l = -0.1f;
    switch (state) {
        case PN_BREATH_SINUSOID: break;
        case PN_BREATH_REST: break;
        case PN_BREATH_DEEP:
            p.rate_bpm = 6.f;
            p.tidal_volume_l = 1.6f;
            p.inspiration_fraction = 0.45f;
            p.pause_fraction = 0.15f;
            p.chest_share = 0.75f;  // bigger breaths are more rib-cage led (Verschakelen 1995)
            p.sigh_interval_s = 0.f;
            break;
        case PN_BREATH_EXERTION: p.effort = 1.f; break;
        case PN_BREATH_PANTING:
            p.rate_bpm = 150.f;  // 2.5 Hz
            p.tidal_volume_l = 0.2f;
            p.inspiration_fraction = 0.5f;
            p.pause_fraction = 0.f;
            p.expiration = PN_EXPIRATION_COSINE;
            p.variability = 0.04f;
            p.sigh_interval_s = 0.f;
            p.chest_share = 0.85f;
            break;
        case PN_BREATH_SPEECH:
            p.sigh_interval_s = 0.f;
            break;
        default: break;
    }
    p.rest_level_l = state == PN_BREATH_SINUSOID ? 0.f : pn_breath_rest_mean(&p);
    *out = p;
    return PN_OK;
}

}  // extern "C"

namespace {
// The numeric fields (O(1), checked on every update); phrases are checked by the public call.
pn_result validate_scalars(const pn_breath_params* p) {
    if (p->state >= (uint32_t)PN_BREATH_STATE_COUNT_ || p->expiration > PN_EXPIRATION_LINEAR) return PN_ERROR_BAD_VALUE;
    if (p->state == PN_BREATH_SINUSOID)
        return finite_in(p->amplitude_l, 0.f, 6.f) && finite_in(p->frequency_hz, 1.f / 60.f, 5.f) &&
                       finite_in(p->rest_level_l, -6.f, 6.f) && finite_in(p->chest_share, 0.f, 1.f)
                   ? PN_OK
                   : PN_ERROR_BAD_VALUE;
    const bool ok = finite_in(p->rate_bpm, 1.f, 300.f) && finite_in(p->max_rate_bpm, 1.f, 300.f) &&
                    finite_in(p->tidal_volume_l, 0.f, 6.f) && finite_in(p->max_tidal_volume_l, 0.f, 6.f) &&
                    finite_in(p->inspiration_fraction, 0.05f, 0.95f) &&
                    finite_in(p->max_inspiration_fraction, 0.05f, 0.95f) && finite_in(p->pause_fraction, 0.f, 0.9f) &&
                    finite_in(p->expiration_decay, 0.05f, 20.f) && finite_in(p->variability, 0.f, 0.5f) &&
                    finite_in(p->sigh_interval_s, 0.f, 1e6f) && finite_in(p->sigh_factor, 1.f, 4.f) &&
                    finite_in(p->chest_share, 0.f, 1.f) && finite_in(p->exertion_chest_share, 0.f, 1.f) &&
                    finite_in(p->effort, 0.f, 1.f) && finite_in(p->effort_rise_s, 0.01f, 1e5f) &&
                    finite_in(p->effort_recovery_s, 0.01f, 1e5f) && finite_in(p->exertion_eelv_l, -3.f, 3.f) &&
                    finite_in(p->speech_end_level_l, -3.f, 3.f) && finite_in(p->rest_level_l, -6.f, 6.f);
    if (!ok) return PN_ERROR_BAD_VALUE;
    if (p->phrase_count && !p->phrases) return PN_ERROR_NULL_ARGUMENT;
    return PN_OK;
}
}  // namespace

extern "C" {

pn_result pn_breath_params_validate(const pn_breath_params* p) {
    if (!p) return PN_ERROR_NULL_ARGUMENT;
    const pn_result r = validate_scalars(p);
    if (r != PN_OK) return r;
    float prev_end = -1e30f;
    for (uint32_t i = 0; i < p->phrase_count; ++i) {
        const pn_speech_phrase& ph = p->phrases[i];
        if (!isfinite(ph.start_s) || !finite_in(ph.duration_s, 0.05f, 120.f) || ph.start_s < prev_end)
            return PN_ERROR_BAD_VALUE;
        prev_end = ph.start_s + ph.duration_s;
    }
    return PN_OK;
}

float pn_breath_rest_mean(const pn_breath_params* p) {
    if (!p || p->state == PN_BREATH_SINUSOID) return 0.f;
    // Mean level of one nominal breath at effort 0 from FRC (v0 = v_end = 0), by the midpoint rule.
    const Breath b = at_effort(*p, 0.f);
    const float period = 60.f / b.rate_bpm, ti = period * b.ti_frac, texp = period - ti;
    const float tp = texp * b.pause_frac, te = texp - tp;
    const int n = 256;
    double insp = 0, expi = 0;
    for (int i = 0; i < n; ++i) {
        const float u = (i + 0.5f) / n;
        insp += 0.5 - 0.5 * cos(kPi * u);
        expi += 1.0 - expiration_progress(p->expiration, u, b.decay);
    }
    return (float)(b.vt * (insp / n * ti + expi / n * te) / period);
}

void pn_breath_gen_init(pn_breath_gen* g, uint32_t seed) {
    if (!g) return;
    memset(g, 0, sizeof(*g));
    g->seed = seed;
    g->rng = hash32(seed ^ 0xA5A5A5A5u) | 1u;  // xorshift needs a nonzero state
    g->kind = kFresh;
}

uint32_t pn_breath_gen_step(pn_breath_gen* g, const pn_breath_params* p, float dt, float* v, float* s,
                            uint32_t* events, float* ages, uint32_t max_events) {
    uint32_t count = 0;
    if (!g || !p) return 0;
    if (!(dt >= 0.f) || !isfinite(dt)) dt = 0.f;
    if (g->kind == kFresh) {
        g->t = 0.f;
        g->v_end = p->state == PN_BREATH_SINUSOID ? -p->amplitude_l : 0.f;
        g->effort = p->effort;  // a fresh NPC starts already in its state
        const uint32_t bits = begin_breath(*g, *p);
        if (p->state == PN_BREATH_SINUSOID)
            g->t = 0.25f / p->frequency_hz;  // start mid-inspiration: v = A sin(2 pi f clock)
        else
            emit(bits, dt, count, events, ages, max_events);
    }
    // Effort: first-order approach to the target (rise) or back from it (recovery).
    if (p->state != PN_BREATH_SINUSOID) {
        const float tau = p->effort > g->effort ? p->effort_rise_s : p->effort_recovery_s;
        g->effort += (p->effort - g->effort) * (1.f - expf(-dt / tau));
    }
    // Advance, starting new breaths as the current one ends (at most 64 per step).
    float done = 0.f;  // seconds of this step consumed; an event at `done` has age dt - done
    for (int guard = 0;; ++guard) {
        const bool can_exhale = g->t < g->ti && g->te > 0.f && g->kind != kHold;
        const float left = cycle(*g) - g->t;
        if (dt - done < left || guard == 64) {
            const float nt = g->t + (dt - done);
            if (can_exhale && nt >= g->ti) emit(1u << PN_EVENT_EXHALE, dt - (done + g->ti - g->t), count, events, ages, max_events);
            g->clock += dt - done;
            g->t = nt;
            break;
        }
        if (can_exhale) emit(1u << PN_EVENT_EXHALE, dt - (done + g->ti - g->t), count, events, ages, max_events);
        done += left;
        g->clock += left;
        g->t = 0.f;
        emit(begin_breath(*g, *p), dt - done, count, events, ages, max_events);
    }
    if (v) *v = breath_level(*g, *p) - p->rest_level_l;
    if (s) *s = p->state == PN_BREATH_SINUSOID ? p->chest_share : at_effort(*p, g->effort).share;
    return count;
}

void pn_breath_npc_init(pn_breath_npc* npc, uint32_t seed) {
    if (!npc) return;
    memset(npc, 0, sizeof(*npc));
    npc->fade = 1.f;
    npc->chest_share = 0.5f;
    npc->chest_share_weight = 0.f;
    npc->pose_intensity = 1.f;
    npc->volume_scale = 1.f;
    pn_clip_cursor_reset(&npc->cursor);
    pn_breath_gen_init(&npc->gen, seed);
}

static void start_fade(pn_breath_npc* npc, float fade_s) {
    // The state holds two sources. Mid-fade, the one with the larger blend weight stays as the
    // source fading out and the other is dropped, so the output steps by at most half the
    // difference between the two older sources (none outside a fade).
    const bool keep_from = (npc->flags & PN_NPC_FADING) != 0 && ease(npc->fade) < 0.5f;
    if (keep_from) {
        npc->flags &= PN_NPC_FROM_LOOP;
    } else {
        npc->from_clip = npc->clip;
        npc->from_time = npc->time;
        npc->flags = (npc->flags & PN_NPC_LOOP) ? PN_NPC_FROM_LOOP : 0u;
    }
    if (fade_s > 0.f) {
        npc->fade = 0.f;
        npc->fade_rate = 1.f / fade_s;
        npc->flags |= PN_NPC_FADING;
    } else {
        npc->fade = 1.f;
        npc->fade_rate = 0.f;
        npc->from_clip = nullptr;
        npc->flags &= ~(uint32_t)PN_NPC_FROM_LOOP;
    }
}

pn_result pn_breath_npc_play_clip(pn_breath_npc* npc, const pn_clip* clip, float offset_s, float fade_s, int loop) {
    if (!npc || !clip || !clip->info) return PN_ERROR_NULL_ARGUMENT;
    if (!isfinite(offset_s) || !isfinite(fade_s) || fade_s < 0.f) return PN_ERROR_BAD_VALUE;
    start_fade(npc, fade_s);
    npc->clip = clip;
    if (loop) npc->flags |= PN_NPC_LOOP;
    npc->time = pn_clip_wrap_time(clip, offset_s, loop);
    pn_clip_cursor_reset(&npc->cursor);
    npc->cursor.next_event = pneuma::detail::clip_first_event_at_or_after(*clip, npc->time);
    return PN_OK;
}

pn_result pn_breath_npc_play_procedural(pn_breath_npc* npc, float fade_s) {
    if (!npc) return PN_ERROR_NULL_ARGUMENT;
    if (!isfinite(fade_s) || fade_s < 0.f) return PN_ERROR_BAD_VALUE;
    if (!npc->clip) return PN_OK;  // already procedural
    if ((npc->flags & PN_NPC_FADING) != 0 && !npc->from_clip) {
        // Back to the generator that is fading out: reverse the fade from the current blend
        // (smoothstep is symmetric, so the output does not step).
        npc->from_clip = npc->clip;
        npc->from_time = npc->time;
        npc->flags = ((npc->flags & PN_NPC_LOOP) ? PN_NPC_FROM_LOOP : 0u) | PN_NPC_FADING;
        npc->clip = nullptr;
        npc->fade = 1.f - npc->fade;
        npc->fade_rate = fade_s > 0.f ? 1.f / fade_s : 0.f;
        if (!(fade_s > 0.f)) {
            npc->fade = 1.f;
            npc->from_clip = nullptr;
            npc->flags = 0u;
        }
        return PN_OK;
    }
    start_fade(npc, fade_s);
    npc->clip = nullptr;
    return PN_OK;
}

void pn_breath_npc_seek(pn_breath_npc* npc, float t) {
    if (!npc || !npc->clip) return;
    npc->time = pn_clip_wrap_time(npc->clip, t, (npc->flags & PN_NPC_LOOP) != 0);
    npc->cursor.next_event = pneuma::detail::clip_first_event_at_or_after(*npc->clip, npc->time);
    // The cached segment stays valid: the sampler re-decodes when the segment differs.
}

pn_result pn_breath_npc_update(pn_breath_npc* npc, const pn_breath_params* params, float dt, pn_breath_output* out,
                               pn_breath_event* events, uint32_t max_events) {
    if (!npc || !out) return PN_ERROR_NULL_ARGUMENT;
    if (!isfinite(dt) || dt < 0.f) return PN_ERROR_BAD_VALUE;
    const bool fading = (npc->flags & PN_NPC_FADING) != 0;
    const bool needs_gen = !npc->clip || (fading && !npc->from_clip);
    if (needs_gen) {
        if (!params) return PN_ERROR_NULL_ARGUMENT;
        const pn_result r = validate_scalars(params);
        if (r != PN_OK) return r;
    }
    uint32_t count = 0, mask = 0;
    float v, s;
    if (npc->clip) {
        npc->time = advance_clip(*npc->clip, npc->cursor, npc->time, dt, (npc->flags & PN_NPC_LOOP) != 0, events,
                                 max_events, count, mask);
        pn_clip_sample(npc->clip, npc->time, (npc->flags & PN_NPC_LOOP) != 0, &npc->cursor, &v, &s);
        v -= npc->clip->info->rest_level_l;
    } else {
        uint32_t kinds[8];
        float ages[8];
        const uint32_t n = pn_breath_gen_step(&npc->gen, params, dt, &v, &s, kinds, ages, 8);
        for (uint32_t i = 0; i < n && i < 8; ++i) {
            if (events && count < max_events) events[count] = pn_breath_event{kinds[i], ages[i]};
            mask |= 1u << kinds[i];
            ++count;
        }
        count += n > 8 ? n - 8 : 0;
    }
    if (fading) {
        float fv, fs;
        if (npc->from_clip) {
            const bool loop = (npc->flags & PN_NPC_FROM_LOOP) != 0;
            npc->from_time = pn_clip_wrap_time(npc->from_clip, npc->from_time + dt, loop);
            pn_clip_sample(npc->from_clip, npc->from_time, loop, nullptr, &fv, &fs);
            fv -= npc->from_clip->info->rest_level_l;
        } else {
            pn_breath_gen_step(&npc->gen, params, dt, &fv, &fs, nullptr, nullptr, 0);
        }
        npc->fade += dt * npc->fade_rate;
        if (npc->fade >= 1.f) {
            npc->fade = 1.f;
            npc->flags &= ~(uint32_t)(PN_NPC_FADING | PN_NPC_FROM_LOOP);
            npc->from_clip = nullptr;
        }
        const float w = ease(npc->fade);
        v = fv + (v - fv) * w;
        s = fs + (s - fs) * w;
    }
    const float sw = clampf(npc->chest_share_weight, 0.f, 1.f);
    s = clampf(s + (clampf(npc->chest_share, 0.f, 1.f) - s) * sw, 0.f, 1.f);
    out->v = v * npc->volume_scale;
    out->s = s;
    out->pose_intensity = npc->pose_intensity;
    out->event_mask = mask;
    out->event_count = count;
    return PN_OK;
}

}  // extern "C"
