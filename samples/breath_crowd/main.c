/* Breath clips for a crowd, from C: one character asset (.pnb) and one breath clip (.pnc)
 * shared by every NPC. Half the crowd plays the clip, each at its own time offset; the other
 * half breathes procedurally (rest, with per-NPC variation), and at 5 s everyone crossfades to
 * procedural exertion. Each frame an NPC's (v, s, pose intensity) drives pn_weights, the
 * sparse evaluation and pn_pose; breath events are counted (hook sounds or mist there).
 * Usage: pneuma_sample_breath_crowd FILE.pnb FILE.pnc */
#include <stdio.h>
#include <stdlib.h>

#include "pneuma/clip.h"
#include "pneuma/pneuma.h"

static void* read_aligned(const char* path, size_t* size) {
    FILE* f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    const long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    /* Both loaders read in place: 16-byte aligned bytes that outlive the views. */
    void* bytes = n > 0 ? aligned_alloc(16, ((size_t)n + 15) / 16 * 16) : NULL;
    if (!bytes || fread(bytes, 1, (size_t)n, f) != (size_t)n) {
        free(bytes);
        fclose(f);
        return NULL;
    }
    fclose(f);
    *size = (size_t)n;
    return bytes;
}

enum { NPCS = 16, FRAMES = 600 };

int main(int argc, char** argv) {
    if (argc != 3) {
        fprintf(stderr, "usage: %s FILE.pnb FILE.pnc\n", argv[0]);
        return 2;
    }
    size_t bsize = 0, csize = 0;
    void* bbytes = read_aligned(argv[1], &bsize);
    void* cbytes = read_aligned(argv[2], &csize);
    if (!bbytes || !cbytes) {
        fprintf(stderr, "cannot read %s\n", !bbytes ? argv[1] : argv[2]);
        return 1;
    }
    pn_baked baked;
    pn_clip clip;
    pn_result r = pn_baked_load(bbytes, bsize, &baked);
    if (r != PN_OK) {
        fprintf(stderr, "%s: %s\n", argv[1], pn_result_message(r));
        return 1;
    }
    r = pn_clip_load(cbytes, csize, &clip);
    if (r != PN_OK) {
        fprintf(stderr, "%s: %s\n", argv[2], pn_result_message(r));
        return 1;
    }
    printf("%s: %.1f s, %.1f breaths/min, tidal volume %.2f L, %u events\n", argv[2], pn_clip_duration(&clip),
           clip.info->breath_rate_bpm, clip.info->tidal_volume_l, pn_clip_event_count(&clip));

    /* Generator parameters are shared, read-only; per-NPC variety comes from each seed. */
    pn_breath_params rest, run;
    pn_breath_params_preset(PN_BREATH_REST, &rest);
    pn_breath_params_preset(PN_BREATH_EXERTION, &run);

    /* Everything is allocated once, up front; the frame loop below never allocates. */
    const uint32_t m = pn_baked_basis_count(&baked), a = pn_baked_affected_count(&baked), j = pn_baked_joint_count(&baked);
    float* weights = malloc(sizeof(float) * m);
    float* deltas = malloc(sizeof(float) * 3 * (a ? a : 1));
    float* quats = malloc(sizeof(float) * 4 * (j ? j : 1));
    pn_breath_npc npc[NPCS]; /* sizeof(pn_breath_npc) bytes each */
    for (uint32_t i = 0; i < NPCS; ++i) {
        pn_breath_npc_init(&npc[i], 1000u + i);
        if (i % 2 == 0) pn_breath_npc_play_clip(&npc[i], &clip, 0.61f * (float)i, 0.f, 1); /* own phase */
        npc[i].pose_intensity = 0.5f + 0.5f * (float)(i % 3) / 2.f;                      /* 0.5 .. 1 */
    }
    npc[1].chest_share = 0.2f; /* one belly breather, whatever its source says */
    npc[1].chest_share_weight = 1.f;

    unsigned inhales = 0, sighs = 0;
    float vmin = 1e9f, vmax = -1e9f;
    const float dt = 1.f / 60.f;
    for (int frame = 0; frame < FRAMES; ++frame) {
        const pn_breath_params* p = frame < 300 ? &rest : &run;
        for (uint32_t i = 0; i < NPCS; ++i) {
            if (frame == 300) pn_breath_npc_play_procedural(&npc[i], 2.f); /* everyone starts running */
            pn_breath_output out;
            pn_breath_event ev[4];
            r = pn_breath_npc_update(&npc[i], p, dt, &out, ev, 4);
            if (r != PN_OK) {
                fprintf(stderr, "update: %s\n", pn_result_message(r));
                return 1;
            }
            for (uint32_t e = 0; e < out.event_count && e < 4; ++e) {
                inhales += ev[e].kind == PN_EVENT_INHALE;
                sighs += ev[e].kind == PN_EVENT_SIGH;
            }
            if (out.v < vmin) vmin = out.v;
            if (out.v > vmax) vmax = out.v;
            pn_weights(&baked, out.s, out.v, weights, m);
            pn_evaluate_sparse(&baked, weights, m, PN_EVAL_DEFAULT, deltas, 12, a);
            pn_pose(&baked, out.s, out.v, 0.5f, out.pose_intensity, quats, j);
        }
    }
    printf("%d NPCs x %d frames (%u bytes of state each): %u inhales, %u sighs, v from %.2f to %.2f L\n", NPCS, FRAMES,
           (unsigned)sizeof(pn_breath_npc), inhales, sighs, vmin, vmax);
    free(weights);
    free(deltas);
    free(quats);
    free(bbytes);
    free(cbytes);
    return inhales > 0 ? 0 : 1;
}
