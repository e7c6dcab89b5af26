// Breath clips (.pnc): in-place loading with full validation, and the cursor sampler.
#include <math.h>
#include <string.h>

#include "clip_internal.h"

namespace {

// Limits that keep every size computation and float time far from trouble. A day of breathing
// at 100 knots per second is 8.6 M control points, below kMaxControls.
constexpr uint32_t kMaxControls = 1u << 24;
constexpr uint32_t kMaxEvents = 1u << 22;
constexpr float kMaxDuration = 86400.f;  // float clip time keeps ~8 ms resolution at a day
constexpr float kMaxAbsValue = 1.0e6f;   // bound on any stored curve value

constexpr uint32_t kKnownFlags = PN_CLIP_FLAG_LOOPABLE | PN_CLIP_FLAG_HAS_SHARE | PN_CLIP_FLAG_PROCEDURAL;

bool finite_nonneg(float x) { return isfinite(x) && x >= 0.f; }

const pn_section_entry* find_entry(const pn_container& c, uint32_t kind) {
    for (uint32_t i = 0; i < c.header.section_count; ++i)
        if (c.sections[i].kind == kind) return &c.sections[i];
    return nullptr;
}

pn_result check_curve(const pn_container& c, uint32_t kind, float duration, const pn_curve_header** out_h,
                      const int16_t** out_q) {
    const pn_section_entry* e = find_entry(c, kind);
    if (!e) return PN_ERROR_MISSING_SECTION;
    if (e->version != 1) return PN_ERROR_UNSUPPORTED_VERSION;
    if (e->size < sizeof(pn_curve_header)) return PN_ERROR_SIZE_MISMATCH;
    const pn_curve_header& h = *(const pn_curve_header*)(c.data + e->offset);
    if (h.encoding != PN_CURVE_BSPLINE3_I16 || h.reserved != 0) return PN_ERROR_BAD_VALUE;
    if (h.control_count < 4 || h.control_count > kMaxControls) return PN_ERROR_BAD_VALUE;
    if (e->size != sizeof(pn_curve_header) + (uint64_t)h.control_count * sizeof(int16_t)) return PN_ERROR_SIZE_MISMATCH;
    if (!isfinite(h.knot_spacing_s) || !(h.knot_spacing_s > 0.f) || !isfinite(h.offset) || !finite_nonneg(h.scale) ||
        !isfinite(h.min_value) || !isfinite(h.max_value) || h.min_value > h.max_value)
        return PN_ERROR_BAD_VALUE;
    if (fabsf(h.offset) + h.scale * 32768.f > kMaxAbsValue) return PN_ERROR_BAD_VALUE;
    // The segments must cover [0, duration] and not run more than one segment past it.
    const double segs = (double)(h.control_count - 3), hs = h.knot_spacing_s, d = duration;
    if (segs * hs < d * (1.0 - 1e-6) || (segs - 1.0) * hs > d) return PN_ERROR_SIZE_MISMATCH;
    *out_h = &h;
    *out_q = (const int16_t*)(c.data + e->offset + sizeof(pn_curve_header));
    return PN_OK;
}

pn_result validate(pn_clip& clip) {
    const pn_container& c = clip.container;
    const pn_section_entry* e = find_entry(c, PN_SECTION_CLIP_INFO);
    if (!e) return PN_ERROR_MISSING_SECTION;
    if (e->version != 1) return PN_ERROR_UNSUPPORTED_VERSION;
    if (e->size != sizeof(pn_clip_info)) return PN_ERROR_SIZE_MISMATCH;
    const pn_clip_info& info = *(const pn_clip_info*)(c.data + e->offset);
    if (!isfinite(info.duration_s) || !(info.duration_s > 0.f) || info.duration_s > kMaxDuration) return PN_ERROR_BAD_VALUE;
    if ((info.flags & ~kKnownFlags) != 0 || info.v_zero > PN_CLIP_ZERO_REST_MEAN) return PN_ERROR_BAD_VALUE;
    if (!isfinite(info.rest_level_l) || fabsf(info.rest_level_l) > kMaxAbsValue) return PN_ERROR_BAD_VALUE;
    if (!finite_nonneg(info.source_rate_hz) || !finite_nonneg(info.breath_rate_bpm) ||
        !finite_nonneg(info.tidal_volume_l) || !finite_nonneg(info.tolerance_l) || !finite_nonneg(info.max_error_l) ||
        !finite_nonneg(info.share_tolerance) || !finite_nonneg(info.share_max_error))
        return PN_ERROR_BAD_VALUE;
    if (!(info.default_share >= 0.f && info.default_share <= 1.f)) return PN_ERROR_BAD_VALUE;
    for (uint32_t r : info.reserved)
        if (r != 0) return PN_ERROR_BAD_VALUE;
    if (info.event_count > kMaxEvents) return PN_ERROR_BAD_VALUE;
    clip.info = &info;

    pn_result r = check_curve(c, PN_SECTION_CLIP_VOLUME, info.duration_s, &clip.volume, &clip.volume_q);
    if (r != PN_OK) return r;
    const bool has_share = (info.flags & PN_CLIP_FLAG_HAS_SHARE) != 0;
    if (has_share) {
        r = check_curve(c, PN_SECTION_CLIP_SHARE, info.duration_s, &clip.share, &clip.share_q);
        if (r != PN_OK) return r;
    } else if (find_entry(c, PN_SECTION_CLIP_SHARE)) {
        return PN_ERROR_BAD_SECTION;  // a share curve the flags do not announce
    }

    e = find_entry(c, PN_SECTION_CLIP_EVENTS);
    if (info.event_count > 0 && !e) return PN_ERROR_MISSING_SECTION;
    if (e) {
        if (e->version != 1) return PN_ERROR_UNSUPPORTED_VERSION;
        if (e->size != (uint64_t)info.event_count * sizeof(pn_clip_event)) return PN_ERROR_SIZE_MISMATCH;
        const pn_clip_event* ev = (const pn_clip_event*)(c.data + e->offset);
        float prev = 0.f;
        for (uint32_t i = 0; i < info.event_count; ++i) {
            const pn_clip_event& x = ev[i];
            if (!isfinite(x.time_s) || x.time_s < prev || x.time_s >= info.duration_s) return PN_ERROR_BAD_VALUE;
            if (x.kind >= PN_EVENT_KIND_COUNT) return PN_ERROR_BAD_VALUE;
            prev = x.time_s;
        }
        clip.events = info.event_count ? ev : nullptr;
    }

    uint64_t meta_size = 0;
    clip.meta = (const char*)pn_container_section(&c, PN_SECTION_META, &meta_size);
    clip.meta_size = meta_size;
    return PN_OK;
}

// Uniform cubic B-spline segment -> power basis in f (see pn_curve_header).
inline void segment_coefficients(const pn_curve_header& h, const int16_t* q, uint32_t seg, float* c) {
    const float p0 = h.offset + h.scale * (float)q[seg], p1 = h.offset + h.scale * (float)q[seg + 1];
    const float p2 = h.offset + h.scale * (float)q[seg + 2], p3 = h.offset + h.scale * (float)q[seg + 3];
    c[0] = (p0 + 4.f * p1 + p2) * (1.f / 6.f);
    c[1] = (p2 - p0) * 0.5f;
    c[2] = (p0 - 2.f * p1 + p2) * 0.5f;
    c[3] = (p3 - p0 + 3.f * (p1 - p2)) * (1.f / 6.f);
}

// Segment index and fraction of time t (already inside [0, duration]).
inline uint32_t locate(const pn_curve_header& h, float t, float* f) {
    const float u = t / h.knot_spacing_s;
    const uint32_t last = h.control_count - 4;
    uint32_t seg = u > 0.f ? (uint32_t)u : 0u;
    if (seg > last) seg = last;
    float x = u - (float)seg;
    *f = x < 0.f ? 0.f : (x > 1.f ? 1.f : x);
    return seg;
}

inline float eval_curve(const pn_curve_header& h, const int16_t* q, float t) {
    float f, c[4];
    const uint32_t seg = locate(h, t, &f);
    segment_coefficients(h, q, seg, c);
    return c[0] + f * (c[1] + f * (c[2] + f * c[3]));
}

}  // namespace

namespace pneuma::detail {

uint32_t clip_first_event_at_or_after(const pn_clip& c, float t) {
    uint32_t lo = 0, hi = c.info ? c.info->event_count : 0;
    while (lo < hi) {
        const uint32_t mid = lo + (hi - lo) / 2;
        if (c.events[mid].time_s < t)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo;
}

}  // namespace pneuma::detail

extern "C" {

pn_result pn_clip_load(const void* data, size_t size, pn_clip* out) {
    if (!out) return PN_ERROR_NULL_ARGUMENT;
    memset(out, 0, sizeof(*out));
    pn_container c;
    pn_result r = pn_container_open(data, size, PN_MAGIC_CLIP, PN_CLIP_VERSION, &c);
    if (r != PN_OK) return r;
    pn_clip clip;
    memset(&clip, 0, sizeof(clip));
    clip.container = c;
    r = validate(clip);
    if (r != PN_OK) return r;
    *out = clip;
    return PN_OK;
}

float pn_clip_duration(const pn_clip* c) { return c && c->info ? c->info->duration_s : 0.f; }

uint32_t pn_clip_event_count(const pn_clip* c) { return c && c->info ? c->info->event_count : 0u; }

const pn_clip_event* pn_clip_events(const pn_clip* c) { return c ? c->events : nullptr; }

const char* pn_clip_metadata(const pn_clip* c, uint64_t* size) {
    if (size) *size = c ? c->meta_size : 0;
    return c ? c->meta : nullptr;
}

void pn_clip_cursor_reset(pn_clip_cursor* cursor) {
    if (!cursor) return;
    cursor->segment = UINT32_MAX;
    cursor->next_event = 0;
    cursor->coef[0] = cursor->coef[1] = cursor->coef[2] = cursor->coef[3] = 0.f;
}

float pn_clip_wrap_time(const pn_clip* c, float t, int loop) {
    if (!c || !c->info || isnan(t)) return 0.f;
    const float d = c->info->duration_s;
    if (!loop) return t < 0.f ? 0.f : (t > d ? d : t);
    if (t >= 0.f && t < d) return t;
    if (!isfinite(t)) return 0.f;
    float w = fmodf(t, d);
    if (w < 0.f) w += d;
    return w >= d ? 0.f : w;  // -tiny + d can round up to d
}

void pn_clip_sample(const pn_clip* c, float t, int loop, pn_clip_cursor* cursor, float* v, float* s) {
    if (!c || !c->info) {
        if (v) *v = 0.f;
        if (s) *s = 0.f;
        return;
    }
    t = pn_clip_wrap_time(c, t, loop);
    if (v) {
        const pn_curve_header& h = *c->volume;
        float f;
        const uint32_t seg = locate(h, t, &f);
        if (cursor) {
            if (cursor->segment != seg) {
                segment_coefficients(h, c->volume_q, seg, cursor->coef);
                cursor->segment = seg;
            }
            const float* k = cursor->coef;
            *v = k[0] + f * (k[1] + f * (k[2] + f * k[3]));
        } else {
            float k[4];
            segment_coefficients(h, c->volume_q, seg, k);
            *v = k[0] + f * (k[1] + f * (k[2] + f * k[3]));
        }
    }
    if (s) {
        float x = c->share ? eval_curve(*c->share, c->share_q, t) : c->info->default_share;
        *s = x < 0.f ? 0.f : (x > 1.f ? 1.f : x);
    }
}

}  // extern "C"
