/* The C API from C: load a .pnb from memory and evaluate a few frames of breathing.
 * Usage: pneuma_sample_c_api FILE.pnb */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "pneuma/pneuma.h"

int main(int argc, char** argv) {
    if (argc != 2) {
        fprintf(stderr, "usage: %s FILE.pnb\n", argv[0]);
        return 2;
    }
    FILE* f = fopen(argv[1], "rb");
    if (!f) {
        fprintf(stderr, "%s: cannot open\n", argv[1]);
        return 1;
    }
    fseek(f, 0, SEEK_END);
    const long size = ftell(f);
    fseek(f, 0, SEEK_SET);
    /* The runtime reads the bytes in place: they must be 16-byte aligned and outlive the view. */
    void* bytes = aligned_alloc(16, ((size_t)size + 15) / 16 * 16);
    if (!bytes || fread(bytes, 1, (size_t)size, f) != (size_t)size) {
        fprintf(stderr, "%s: read failed\n", argv[1]);
        return 1;
    }
    fclose(f);

    pn_baked baked;
    pn_result r = pn_baked_load(bytes, (size_t)size, &baked);
    if (r != PN_OK) {
        fprintf(stderr, "%s: %s\n", argv[1], pn_result_message(r));
        return 1;
    }
    const uint32_t n = pn_baked_vertex_count(&baked), m = pn_baked_basis_count(&baked), j = pn_baked_joint_count(&baked);
    printf("%s: %u vertices (%u move), %u bases, %u joints\n", argv[1], n, pn_baked_affected_count(&baked), m, j);

    /* Buffers are allocated once, at load time; the per-frame calls below never allocate. */
    float* weights = malloc(sizeof(float) * m);
    float* deltas = malloc(sizeof(float) * 3 * n);
    float* quats = malloc(sizeof(float) * 4 * (j ? j : 1));
    for (int frame = 0; frame < 5; ++frame) {
        const float v = 0.5f * (float)frame / 4.f;
        pn_weights(&baked, 0.5f, v, weights, m);
        pn_eval_job job = {&baked, weights, m, PN_EVAL_DEFAULT, NULL, 0, deltas, 12, n};
        r = pn_evaluate(&job);
        if (r != PN_OK) {
            fprintf(stderr, "evaluate: %s\n", pn_result_message(r));
            return 1;
        }
        pn_pose(&baked, 0.5f, v, 1.f, 1.f, quats, j);
        float largest = 0.f;
        for (uint32_t i = 0; i < n; ++i) {
            const float d = sqrtf(deltas[3 * i] * deltas[3 * i] + deltas[3 * i + 1] * deltas[3 * i + 1] +
                                  deltas[3 * i + 2] * deltas[3 * i + 2]);
            if (d > largest) largest = d;
        }
        printf("v=%.3f L: largest delta %.3f mm, first joint quaternion w=%.6f\n", v, largest * 1000.f, j ? quats[3] : 1.f);
    }
    free(weights);
    free(deltas);
    free(quats);
    free(bytes);
    return 0;
}
