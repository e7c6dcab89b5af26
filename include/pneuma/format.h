/* Pneuma asset container: the byte layout shared by every Pneuma file.
 *
 * Every Pneuma file (.pnb baked asset, .pnml learned model, .pnc breath clip) is one
 * container: a 32-byte header, a section table, then the sections. Everything is
 * little-endian; every section starts at a multiple of 16 bytes. docs/format.md describes
 * every byte; this header is the machine-readable half of that document.
 *
 * C-compatible, standard library only. */
#ifndef PNEUMA_FORMAT_H
#define PNEUMA_FORMAT_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define PN_FOURCC(a, b, c, d) \
    ((uint32_t)(uint8_t)(a) | ((uint32_t)(uint8_t)(b) << 8) | ((uint32_t)(uint8_t)(c) << 16) | ((uint32_t)(uint8_t)(d) << 24))

/* File kinds: the first four bytes of the file. */
#define PN_MAGIC_BAKED PN_FOURCC('P', 'N', 'B', 'K') /* .pnb  */
#define PN_MAGIC_MODEL PN_FOURCC('P', 'N', 'M', 'L') /* .pnml */
#define PN_MAGIC_CLIP PN_FOURCC('P', 'N', 'C', 'L')  /* .pnc  */

#define PN_CONTAINER_ALIGNMENT 16u
#define PN_HEADER_SIZE 32u
#define PN_SECTION_ENTRY_SIZE 32u
#define PN_MAX_SECTIONS 64u

/* File header, at offset 0. */
typedef struct pn_file_header {
    uint32_t magic;         /* PN_MAGIC_* */
    uint32_t version;       /* format version of this file kind; never reused */
    uint64_t total_size;    /* bytes in the file, header included */
    uint32_t header_size;   /* PN_HEADER_SIZE */
    uint32_t section_count; /* entries in the section table, at most PN_MAX_SECTIONS */
    uint32_t checksum;      /* CRC-32 (IEEE 802.3, reflected, poly 0xEDB88320) of bytes [header_size, total_size) */
    uint32_t flags;         /* reserved, 0 */
} pn_file_header;

/* Section table entry; the table starts at header_size. */
typedef struct pn_section_entry {
    uint32_t kind;     /* PN_SECTION_* fourcc */
    uint32_t version;  /* layout version of this section, 1 for now */
    uint64_t offset;   /* from the start of the file, multiple of 16 */
    uint64_t size;     /* bytes of payload (padding to 16 not included) */
    uint64_t reserved; /* 0 */
} pn_section_entry;

/* Sections of a baked asset (.pnb). */
#define PN_SECTION_INFO PN_FOURCC('I', 'N', 'F', 'O')  /* pn_baked_info */
#define PN_SECTION_RUNS PN_FOURCC('R', 'U', 'N', 'S')  /* run_count x pn_vertex_run */
#define PN_SECTION_BASES PN_FOURCC('B', 'P', 'O', 'S') /* position delta bases, SoA planes */
#define PN_SECTION_NORMALS PN_FOURCC('B', 'N', 'R', 'M') /* optional normal delta bases, same layout */
#define PN_SECTION_BASIS_INFO PN_FOURCC('B', 'I', 'N', 'F') /* basis_count x pn_basis_info */
#define PN_SECTION_WEIGHTS PN_FOURCC('W', 'T', 'A', 'B') /* pn_weight_table_header + knots */
#define PN_SECTION_POSE PN_FOURCC('P', 'O', 'S', 'E')  /* pn_pose_header + joints + coefficients */
#define PN_SECTION_META PN_FOURCC('M', 'E', 'T', 'A')  /* UTF-8 JSON object, no terminator needed */

/* Storage of the basis planes. */
#define PN_STORAGE_FLOAT32 0u
#define PN_STORAGE_INT16 1u

/* Basis values are stored in blocks of this many slots (AoSoA): element (slot, m, c) is at
   ((slot / 32) * basis_count * 3 + m * 3 + c) * 32 + slot % 32. One block of one basis is
   96 contiguous values, a whole block of all bases one contiguous stream, and 32 consecutive
   slots of one component are contiguous (a GPU warp reads 128 bytes at once). */
#define PN_BLOCK_SLOTS 32u
#define PN_LANE_PADDING PN_BLOCK_SLOTS

typedef struct pn_baked_info {
    uint32_t vertex_count;   /* vertices of the character mesh */
    uint32_t affected_count; /* vertices that move (slots) */
    uint32_t padded_count;   /* affected_count rounded up to PN_BLOCK_SLOTS */
    uint32_t run_count;      /* runs of consecutive affected vertex indices */
    uint32_t basis_count;    /* M */
    uint32_t storage;        /* PN_STORAGE_* for positions and normals */
    uint32_t has_normals;    /* 1 when a PN_SECTION_NORMALS is present */
    uint32_t joint_count;    /* joints in the pose section (0 when absent) */
    float max_error_m;       /* bound on |stored - exact| per coordinate, per basis at unit weight (quantization) */
    float rest_volume_l;     /* volume of the rest (mean) shape, litres; 0 when unknown */
    uint32_t reserved[6];
} pn_baked_info; /* 64 bytes */

typedef struct pn_vertex_run {
    uint32_t first; /* first vertex index */
    uint32_t count; /* consecutive vertices */
} pn_vertex_run;

typedef struct pn_basis_info {
    float scale;         /* int16 storage: delta = q * scale (metres); float32: 1 */
    float normal_scale;  /* same for the normal bases */
    float drop_error_mm; /* largest vertex displacement over the control range when this basis
                            and all after it are dropped (first-K level of detail) */
    float max_abs_m;     /* largest |coordinate| of this basis */
} pn_basis_info;

/* Weight table kinds. */
#define PN_TABLE_CUBIC_S_LINEAR_V 0u /* knots[s][m] = {intercept, slope}: w = a(s) + v*b(s) */
#define PN_TABLE_BICUBIC 1u          /* knots[s][v][m] = w: bicubic over (s, v) */

typedef struct pn_weight_table_header {
    uint32_t kind;       /* PN_TABLE_* */
    uint32_t s_knots;    /* >= 2, uniformly spaced over [s_min, s_max] */
    uint32_t v_knots;    /* kind BICUBIC: >= 2 uniformly spaced over [v_min, v_max]; else 0 */
    uint32_t basis_count;/* == pn_baked_info.basis_count */
    float s_min, s_max;  /* control range of the breathing type (chest share) */
    float v_min, v_max;  /* control range of the volume change, litres */
} pn_weight_table_header; /* 32 bytes, then floats */

#define PN_GENDER_COUNT 2u /* 0 = male, 1 = female */
#define PN_JOINT_NAME_SIZE 48u

typedef struct pn_pose_joint {
    uint32_t name_hash;             /* FNV-1a 32 of the name bytes */
    uint32_t reserved;
    char name[PN_JOINT_NAME_SIZE];  /* UTF-8, zero padded, at least one terminating zero */
} pn_pose_joint; /* 56 bytes */

typedef struct pn_pose_header {
    uint32_t joint_count;
    uint32_t reserved[3];
    /* then joint_count x pn_pose_joint,
       then float coef[PN_GENDER_COUNT][joint_count][2][3]: rotation vector (axis * angle, radians,
       in the joint's local frame) = coef[g][j][0] + v * coef[g][j][1] */
} pn_pose_header;

#ifdef __cplusplus
}
#endif

#endif /* PNEUMA_FORMAT_H */
