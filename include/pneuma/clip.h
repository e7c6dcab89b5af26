/* Pneuma runtime: breath clips (.pnc) and procedural breathing, the C API.
 *
 * A breath clip is a lung-volume curve v(t) in litres (optionally a chest-share curve s(t))
 * plus breath event markers, fitted offline by the baker (`pneuma-bake clip`, `pneuma-bake
 * breath`) and loaded here in place, without a copy or an allocation. The procedural
 * generator makes the same signals from a handful of physiological parameters. A per-NPC
 * state (pn_breath_npc, at most 128 bytes) plays either, crossfades between them, and yields
 * per frame (v, s, pose intensity) for pn_weights / pn_pose, plus the breath events crossed.
 *
 * Nothing here allocates, locks, throws or does I/O. A loaded pn_clip is an immutable view of
 * the caller's bytes and may be shared by any number of threads and NPCs; each NPC's state
 * and cursor are written only by the thread updating that NPC.
 *
 * File layout (docs/format.md, "Breath clip (.pnc)"): a Pneuma container with magic
 * PN_MAGIC_CLIP and the sections below. C-compatible, standard library only. */
#ifndef PNEUMA_CLIP_H
#define PNEUMA_CLIP_H

#include <stddef.h>
#include <stdint.h>

#include "pneuma/pneuma.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- File format --------------------------------------------------------------------- */

/* Newest clip format version the baker writes; the runtime reads 1..this. */
#define PN_CLIP_VERSION 1u

#define PN_SECTION_CLIP_INFO PN_FOURCC('C', 'I', 'N', 'F')   /* pn_clip_info */
#define PN_SECTION_CLIP_VOLUME PN_FOURCC('C', 'V', 'O', 'L') /* pn_curve_header + int16 controls: v(t), litres */
#define PN_SECTION_CLIP_SHARE PN_FOURCC('C', 'S', 'H', 'R')  /* optional, same layout: s(t), chest share */
#define PN_SECTION_CLIP_EVENTS PN_FOURCC('C', 'E', 'V', 'T') /* event_count x pn_clip_event, sorted by time */
/* PN_SECTION_META (format.h) holds the clip's metadata JSON: source, units, settings. */

/* pn_clip_info.flags */
#define PN_CLIP_FLAG_LOOPABLE 1u  /* the curve ends where it starts (value and breath phase): loops without a seam */
#define PN_CLIP_FLAG_HAS_SHARE 2u /* a PN_SECTION_CLIP_SHARE curve is present */
#define PN_CLIP_FLAG_PROCEDURAL 4u /* made by the procedural generator, not recorded */

/* pn_clip_info.v_zero: what v = 0 means in the stored volume curve. */
#define PN_CLIP_ZERO_END_EXPIRATORY 0u /* 0 = the (drift-corrected) end-expiratory level */
#define PN_CLIP_ZERO_REST_MEAN 1u      /* 0 = the body's rest (mean) shape */

typedef struct pn_clip_info {
    float duration_s;        /* curves are defined on [0, duration_s]; > 0 */
    uint32_t flags;          /* PN_CLIP_FLAG_* */
    uint32_t event_count;    /* entries in PN_SECTION_CLIP_EVENTS */
    uint32_t v_zero;         /* PN_CLIP_ZERO_* */
    float rest_level_l;      /* stored v of the body's rest (mean) shape: playback gives v - rest_level_l */
    float source_rate_hz;    /* sample rate of the recording (or of the generator run) the curves were fitted to */
    float breath_rate_bpm;   /* detected breathing rate, breaths per minute (0 when unknown) */
    float tidal_volume_l;    /* detected mean tidal volume, litres (0 when unknown) */
    float tolerance_l;       /* fit tolerance the baker was asked for, litres */
    float max_error_l;       /* largest |curve - source| over every source sample (quantization included) */
    float share_tolerance;   /* same for the share curve (0 when absent) */
    float share_max_error;   /* same for the share curve (0 when absent) */
    float default_share;     /* chest share to use when there is no share curve, in [0, 1] */
    uint32_t reserved[3];    /* 0 */
} pn_clip_info; /* 64 bytes */

/* Curve encodings. */
#define PN_CURVE_BSPLINE3_I16 0u /* uniform cubic B-spline, int16 control points */

/* A curve: value(t) for t in [0, segment_count * knot_spacing_s], segment_count =
 * control_count - 3. Segment i covers [i h, (i+1) h) with h = knot_spacing_s and uses control
 * points P_i..P_{i+3}, P = offset + scale * q. With f = t/h - i in [0, 1):
 *   value = ((1-f)^3 P_i + (3f^3 - 6f^2 + 4) P_{i+1} + (-3f^3 + 3f^2 + 3f + 1) P_{i+2} + f^3 P_{i+3}) / 6.
 * The basis is non-negative and sums to 1, so quantizing a control point by at most scale/2
 * moves the curve by at most scale/2. */
typedef struct pn_curve_header {
    uint32_t encoding;      /* PN_CURVE_* */
    uint32_t control_count; /* >= 4; then control_count int16 */
    float knot_spacing_s;   /* h > 0 */
    float offset;           /* dequantization: P = offset + scale * q */
    float scale;            /* >= 0 */
    float min_value;        /* smallest control point value (informative) */
    float max_value;        /* largest control point value (informative) */
    uint32_t reserved;      /* 0 */
} pn_curve_header; /* 32 bytes, then int16 q[control_count] */

/* Event kinds (pn_clip_event.kind); bit (1 << kind) in pn_breath_output.event_mask. */
#define PN_EVENT_INHALE 0u /* inspiration begins (end-expiratory minimum) */
#define PN_EVENT_EXHALE 1u /* expiration begins (end-inspiratory maximum) */
#define PN_EVENT_SIGH 2u   /* a sigh begins (together with its PN_EVENT_INHALE) */
#define PN_EVENT_KIND_COUNT 3u

typedef struct pn_clip_event {
    float time_s;  /* in [0, duration_s) */
    uint32_t kind; /* PN_EVENT_* */
} pn_clip_event; /* 8 bytes */

/* ---- Loading ------------------------------------------------------------------------- */

/* An immutable view of a loaded .pnc. Plain data; read-only for callers. */
typedef struct pn_clip {
    pn_container container;
    const pn_clip_info* info;
    const pn_curve_header* volume;
    const int16_t* volume_q;
    const pn_curve_header* share; /* null when the clip has no share curve */
    const int16_t* share_q;
    const pn_clip_event* events;  /* info->event_count entries (null when 0) */
    const char* meta;
    uint64_t meta_size;
} pn_clip;

/* Loads a .pnc from caller-owned bytes in place (no copy, no allocation). `data` must be
 * 16-byte aligned and stay alive and unchanged while `out` is used. Validates the container
 * (magic PN_MAGIC_CLIP, version 1..PN_CLIP_VERSION, checksum) and every field, count, float
 * and event before returning PN_OK; on error `out` is zeroed. Errors: PN_ERROR_NULL_ARGUMENT,
 * _MISALIGNED, _TRUNCATED, _BAD_MAGIC, _UNSUPPORTED_VERSION (file or section version),
 * _BAD_HEADER, _CHECKSUM, _BAD_SECTION, _MISSING_SECTION, _SIZE_MISMATCH, _BAD_VALUE. */
pn_result pn_clip_load(const void* data, size_t size, pn_clip* out);

/* Duration in seconds (0 for a null or unloaded clip). */
float pn_clip_duration(const pn_clip* c);
/* Number of events and the sorted event array (null when none). */
uint32_t pn_clip_event_count(const pn_clip* c);
const pn_clip_event* pn_clip_events(const pn_clip* c);
/* The metadata JSON (not zero-terminated); *size receives its length. */
const char* pn_clip_metadata(const pn_clip* c, uint64_t* size);

/* ---- Sampling ------------------------------------------------------------------------ */

/* A caller-held cursor: it caches the current volume segment's polynomial and the next event,
 * so sampling forward in time is O(1) and touches no clip memory within a segment. Any time may
 * be sampled with a cursor (random seeks and going backwards are exact: a different segment is
 * simply decoded again). A cursor belongs to one clip: reset it when switching clips. */
typedef struct pn_clip_cursor {
    uint32_t segment;    /* cached volume segment, UINT32_MAX when cold */
    uint32_t next_event; /* index of the first event after the last sampled time */
    float coef[4];       /* volume power basis of the cached segment: c0 + f(c1 + f(c2 + f c3)) */
} pn_clip_cursor; /* 24 bytes */

/* Makes a cursor cold (use before the first sample or after switching clips). */
void pn_clip_cursor_reset(pn_clip_cursor* cursor);

/* Maps a time to clip time: with `loop`, t modulo duration into [0, duration); otherwise
 * clamped to [0, duration]. NaN maps to 0. */
float pn_clip_wrap_time(const pn_clip* c, float t, int loop);

/* Samples the clip at clip time t (wrapped or clamped as pn_clip_wrap_time says). Writes the
 * stored volume (litres, file convention: subtract info->rest_level_l for the rest-relative v
 * the weight table expects) to *v and the chest share in [0, 1] (the share curve, or
 * info->default_share) to *s; either pointer may be null. `cursor` may be null (slower). */
void pn_clip_sample(const pn_clip* c, float t, int loop, pn_clip_cursor* cursor, float* v, float* s);

/* ---- Procedural breathing ------------------------------------------------------------ */

typedef enum pn_breath_state {
    PN_BREATH_SINUSOID = 0, /* the paper's section 7.1: v = amplitude * sin(2 pi frequency t) */
    PN_BREATH_REST = 1,     /* quiet breathing, ~13 breaths/min, VT 0.5 L, sighs about every 5 min */
    PN_BREATH_DEEP = 2,     /* slow deep breaths, ~6/min, VT 1.6 L */
    PN_BREATH_EXERTION = 3, /* effort rises toward 1: VT first, then rate; EELV drops; recovers after */
    PN_BREATH_PANTING = 4,  /* ~2.5 Hz, VT 0.2 L, near sinusoidal, chest-led */
    PN_BREATH_SPEECH = 5,   /* quick inhales before each phrase, slow linear exhales while speaking */
    PN_BREATH_STATE_COUNT_
} pn_breath_state;

/* Expiration shapes. */
#define PN_EXPIRATION_PASSIVE 0u /* flow peaks early and decays roughly exponentially (quiet breathing) */
#define PN_EXPIRATION_COSINE 1u  /* mirror of the inspiration (panting: near sinusoidal) */
#define PN_EXPIRATION_LINEAR 2u  /* controlled, near-constant flow (speech phrases) */

/* A phrase for PN_BREATH_SPEECH, in seconds of the generator's own clock (from when the NPC
 * started the procedural source). */
typedef struct pn_speech_phrase {
    float start_s;
    float duration_s;
} pn_speech_phrase;

/* Generator parameters. Fill with pn_breath_params_preset, then adjust. Shared, read-only:
 * many NPCs may use one params struct; per-NPC variety comes from the NPC's seed. Levels are
 * litres relative to the resting end-expiratory level (FRC); the output subtracts
 * rest_level_l so that v = 0 is the rest (mean) shape, like clips. */
typedef struct pn_breath_params {
    uint32_t state;            /* pn_breath_state */
    uint32_t expiration;       /* PN_EXPIRATION_* */
    /* sinusoid */
    float amplitude_l;         /* v = amplitude * sin(2 pi f t): tidal volume = 2 * amplitude */
    float frequency_hz;
    /* physiological, at rest (effort 0) */
    float rate_bpm;            /* breaths per minute */
    float tidal_volume_l;      /* VT */
    float inspiration_fraction;/* Ti / Ttot */
    float pause_fraction;      /* end-expiratory pause as a share of the expiratory time */
    float expiration_decay;    /* passive expiration: (expiration time) / (flow time constant) */
    float variability;         /* coefficient of variation of breath period and depth (0 = none) */
    float sigh_interval_s;     /* mean time between sighs (0 = never) */
    float sigh_factor;         /* sigh depth as a multiple of VT (2..3) */
    float chest_share;         /* output s */
    /* exertion (effort 1) and recovery */
    float effort;              /* target effort in [0, 1]: 1 in PN_BREATH_EXERTION, 0 otherwise */
    float effort_rise_s;       /* time constant of the effort rising toward its target */
    float effort_recovery_s;   /* time constant of the effort falling back (recovery) */
    float max_rate_bpm;        /* rate at effort 1 */
    float max_tidal_volume_l;  /* VT at effort 1 */
    float max_inspiration_fraction;
    float exertion_eelv_l;     /* end-expiratory level at effort 1 (negative: below rest) */
    float exertion_chest_share;/* output s at effort 1 */
    /* speech */
    const pn_speech_phrase* phrases; /* sorted by start, non-overlapping; caller-owned */
    uint32_t phrase_count;
    float speech_end_level_l;  /* level each phrase ends at (relative to FRC) */
    /* output mapping */
    float rest_level_l;        /* subtracted from every level: the rest mean (set by the preset) */
} pn_breath_params;

/* Fills `out` with the defaults of a named state (PHYSIOLOGY.md numbers). Returns
 * PN_ERROR_INVALID_ARGUMENT for an unknown state. */
pn_result pn_breath_params_preset(pn_breath_state state, pn_breath_params* out);

/* Checks ranges (rates 1..300 /min, VT 0..6 L, fractions in (0, 1), finite numbers) and that
 * the speech phrases are sorted and do not overlap. Every update checks the numeric fields too
 * (O(1)) and fails with PN_ERROR_BAD_VALUE; call this once after setting phrases. */
pn_result pn_breath_params_validate(const pn_breath_params* p);

/* Mean of the resting waveform above FRC for these parameters (what presets store in
 * rest_level_l), computed from the breath shape; litres. */
float pn_breath_rest_mean(const pn_breath_params* p);

/* The generator's per-NPC state (part of pn_breath_npc; usable alone). */
typedef struct pn_breath_gen {
    uint32_t rng;     /* PRNG state (xorshift32), seeded per NPC */
    uint32_t seed;    /* per-NPC seed: also the stable "signature" of the NPC's breathing */
    float clock;      /* seconds since the generator started (speech phrases, sinusoid phase) */
    float t;          /* seconds into the current breath */
    float ti;         /* inspiration time of this breath */
    float te;         /* expiration time (pause excluded) */
    float tp;         /* end-expiratory pause */
    float v0;         /* level at the start of the breath */
    float peak;       /* level at the end of inspiration */
    float v_end;      /* level at the end of expiration */
    float effort;     /* current effort in [0, 1] */
    uint16_t kind;    /* 0 normal, 1 sigh, 2 speech, 3 hold (speech gap) */
    uint16_t phrase;  /* next speech phrase */
} pn_breath_gen; /* 48 bytes */

/* Starts a generator with a per-NPC seed (any value; equal seeds give equal breathing). */
void pn_breath_gen_init(pn_breath_gen* g, uint32_t seed);

/* Advances the generator by dt >= 0 seconds and writes the level (litres relative to the rest
 * mean, i.e. minus p->rest_level_l) and chest share. Up to `max_events` events crossed during
 * the step go to `events` (kind) and `ages` (seconds before the end of the step), either may be
 * null; returns the number of events crossed (may exceed max_events; the rest are dropped).
 * Allocation-free; O(1) per call plus the breaths started during the step. */
uint32_t pn_breath_gen_step(pn_breath_gen* g, const pn_breath_params* p, float dt, float* v, float* s,
                            uint32_t* events, float* ages, uint32_t max_events);

/* ---- Per-NPC playback ---------------------------------------------------------------- */

/* Source flags in pn_breath_npc.flags. */
#define PN_NPC_LOOP 1u        /* the current clip loops */
#define PN_NPC_FROM_LOOP 2u   /* the fading-out clip loops */
#define PN_NPC_FADING 4u      /* a crossfade is in progress */

/* Per-NPC playback state: current source (a clip, or the procedural generator when clip is
 * null), the source fading out, controls, cursor and generator: 128 bytes on 64-bit targets
 * (static_assert: at most 128).
 * Plain data: initialise with pn_breath_npc_init, then change sources with the functions
 * below; the control fields may be written directly. */
typedef struct pn_breath_npc {
    const pn_clip* clip;       /* current source; null = procedural */
    const pn_clip* from_clip;  /* fading-out source; null = procedural */
    float time;                /* clip time of the current clip */
    float from_time;           /* clip time of the fading-out clip */
    float fade;                /* crossfade progress in [0, 1] (1 = current source only) */
    float fade_rate;           /* 1 / crossfade duration */
    /* controls */
    float chest_share;         /* chest share control in [0, 1] ... */
    float chest_share_weight;  /* ... blended over the source's s by this weight (0 = source only, 1 = control only) */
    float pose_intensity;      /* pose intensity, independent of the shape (paper 7.1); passed through */
    float volume_scale;        /* scales v (1 = as recorded / generated) */
    uint32_t flags;            /* PN_NPC_* */
    pn_clip_cursor cursor;     /* for the current clip */
    pn_breath_gen gen;         /* the procedural source */
} pn_breath_npc;

/* One NPC update's result: feed v and s to pn_weights and (v, pose_intensity) to pn_pose. */
typedef struct pn_breath_output {
    float v;                /* litres relative to the rest (mean) shape */
    float s;                /* chest share in [0, 1] */
    float pose_intensity;   /* the NPC's pose intensity control */
    uint32_t event_mask;    /* bit (1 << PN_EVENT_*) for each kind crossed since the last update */
    uint32_t event_count;   /* events crossed (may exceed the caller's buffer) */
} pn_breath_output;

/* An event crossed during an update, from the current source. */
typedef struct pn_breath_event {
    uint32_t kind; /* PN_EVENT_* */
    float age_s;   /* seconds before the end of the update at which it happened */
} pn_breath_event;

/* Resets the NPC to the procedural source with neutral controls (share weight 0, pose
 * intensity 1, volume scale 1) and the generator seeded with `seed`. */
void pn_breath_npc_init(pn_breath_npc* npc, uint32_t seed);

/* Switches to `clip` starting at clip time `offset_s` (the per-NPC time offset), crossfading
 * from the current source over `fade_s` seconds (0 = cut). `loop` nonzero loops the clip,
 * otherwise it holds its last value. Returns PN_ERROR_NULL_ARGUMENT / PN_ERROR_BAD_VALUE.
 * Called mid-fade, the older source with the larger blend weight becomes the one fading out
 * and the other is dropped (the state holds two sources): v and s step by at most half the
 * difference between those two. */
pn_result pn_breath_npc_play_clip(pn_breath_npc* npc, const pn_clip* clip, float offset_s, float fade_s, int loop);

/* Switches to the procedural generator (its breathing continues from its current state),
 * crossfading over `fade_s` seconds. Called while the generator is the source fading out, the
 * fade reverses from the current blend, without a step. No effect when already procedural. */
pn_result pn_breath_npc_play_procedural(pn_breath_npc* npc, float fade_s);

/* Jumps the current clip to clip time t (forwards or backwards); no events are reported for
 * the jump. No effect when the source is procedural. */
void pn_breath_npc_seek(pn_breath_npc* npc, float t);

/* Advances the NPC by dt seconds (dt >= 0, finite) and writes its output. `params` drives the
 * procedural source and may be null while neither source is procedural. Events crossed by the
 * current source go to `events` (up to max_events; may be null). Allocation-free, O(1) per
 * call with a warm cursor. Errors: PN_ERROR_NULL_ARGUMENT, PN_ERROR_BAD_VALUE (dt or params). */
pn_result pn_breath_npc_update(pn_breath_npc* npc, const pn_breath_params* params, float dt, pn_breath_output* out,
                               pn_breath_event* events, uint32_t max_events);

#ifdef __cplusplus
}
#endif

#endif /* PNEUMA_CLIP_H */
