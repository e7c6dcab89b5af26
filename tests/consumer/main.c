/* Out-of-tree consumer: loads a .pnb through the installed headers and library. */
#include <stdio.h>
#include <stdlib.h>

#include "pneuma/pneuma.h"

int main(int argc, char** argv) {
    if (argc != 2) return 2;
    FILE* f = fopen(argv[1], "rb");
    if (!f) return 1;
    fseek(f, 0, SEEK_END);
    long size = ftell(f);
    fseek(f, 0, SEEK_SET);
    void* bytes = aligned_alloc(16, ((size_t)size + 15) / 16 * 16);
    if (fread(bytes, 1, (size_t)size, f) != (size_t)size) return 1;
    fclose(f);
    pn_baked b;
    pn_result r = pn_baked_load(bytes, (size_t)size, &b);
    printf("consumer: %s, %u vertices, kernels %s\n", pn_result_message(r), pn_baked_vertex_count(&b),
           pn_isa_name(pn_active_isa()));
    free(bytes);
    return r == PN_OK ? 0 : 1;
}
