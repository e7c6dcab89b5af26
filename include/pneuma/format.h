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


/* ---- Learned model (.pnml), written and read by the baker (pneuma::baker::write_model /
 * read_model); the runtime never reads it. docs/format.md, section "Learned model". ---- */
/* Version 1: the components G_m as float32 (GBAS). Version 2: the same sections, with GBAS replaced
 * by GBPK, the components as packed integers (pneuma::baker::compact_model). Readers read both. */
#define PN_MODEL_VERSION 2u

#define PN_SECTION_MODEL_INFO PN_FOURCC('M', 'I', 'N', 'F')  /* pn_model_info */
#define PN_SECTION_TEMPLATE_VERTICES PN_FOURCC('T', 'V', 'R', 'T') /* float[vertex_count][3] */
#define PN_SECTION_TEMPLATE_TRIANGLES PN_FOURCC('T', 'T', 'R', 'I') /* uint32[triangle_count][3] */
#define PN_SECTION_TEMPLATE_LABELS PN_FOURCC('T', 'L', 'A', 'B') /* uint8 part[F], uint8 region[F] */
#define PN_SECTION_PART_NAMES PN_FOURCC('P', 'A', 'R', 'T') /* part_count x pn_pose_joint */
#define PN_SECTION_ANCHOR PN_FOURCC('A', 'N', 'C', 'H')      /* uint32[anchor_count] vertex indices */
#define PN_SECTION_SHAPE_BASES PN_FOURCC('G', 'B', 'A', 'S') /* float[M][F][9]: G_m, 3x3 row-major per triangle (version 1) */
#define PN_SECTION_SHAPE_BASES_PACKED PN_FOURCC('G', 'B', 'P', 'K') /* pn_model_packed_header + steps, widths, bits (version 2) */
#define PN_SECTION_SHAPE_STATS PN_FOURCC('G', 'S', 'T', 'A') /* M x pn_model_component */
#define PN_SECTION_TYPE_BINS PN_FOURCC('T', 'B', 'I', 'N')   /* bin_count x pn_model_type_bin */
#define PN_SECTION_MEAN_SHAPE PN_FOURCC('M', 'S', 'H', 'P')  /* float[2][F][9]: mean intrinsic shape D per gender */
#define PN_SECTION_MEAN_POSE PN_FOURCC('M', 'P', 'O', 'S')   /* float[2][part_count][3]: mean pose a per gender */
#define PN_SECTION_POSE_COMPONENTS PN_FOURCC('P', 'C', 'M', 'P') /* N x pn_model_pose_component */
#define PN_SECTION_POSE_VECTORS PN_FOURCC('P', 'V', 'E', 'C') /* float[N][part_count][3]: P_n */
#define PN_SECTION_POSE_REGRESSION PN_FOURCC('P', 'R', 'E', 'G') /* float[2][2][N]: L_g (gender, [1, v], n) */
/* PN_SECTION_WEIGHTS, PN_SECTION_POSE and PN_SECTION_META are shared with the .pnb layout. */

#define PN_MODEL_MAX_VERTICES (1u << 24)
#define PN_MODEL_MAX_TRIANGLES (1u << 25)
#define PN_MODEL_MAX_PARTS 255u
#define PN_MODEL_MAX_BASES 1024u

#define PN_REGION_NONE 0u
#define PN_REGION_CHEST 1u
#define PN_REGION_STOMACH 2u

#define PN_MODEL_HAS_MALE 1u   /* pn_model_info.flags: male subjects in the training set */
#define PN_MODEL_HAS_FEMALE 2u /* female subjects in the training set */

typedef struct pn_model_info {
    uint32_t vertex_count;         /* template vertices, 3..PN_MODEL_MAX_VERTICES */
    uint32_t triangle_count;       /* F, 1..PN_MODEL_MAX_TRIANGLES */
    uint32_t part_count;           /* P rigid parts (19 in the paper), 1..PN_MODEL_MAX_PARTS */
    uint32_t basis_count;          /* M breathing components, 1..PN_MODEL_MAX_BASES */
    uint32_t pose_component_count; /* N pose components, 0..3P */
    uint32_t anchor_count;         /* vertices the Poisson solve holds in place, 1..vertex_count */
    uint32_t bin_count;            /* breathing-type bins (10 in the paper), 1..1024 */
    uint32_t subject_count;        /* training subjects */
    uint32_t scan_count;           /* training scans */
    uint32_t trial_count;          /* training trials with a usable linear model */
    uint32_t flags;                /* PN_MODEL_HAS_* */
    float beta;                    /* eq. 5 smoothness weight, relative to the mean squared template edge */
    float variance_explained;      /* share of breathing variance in the M components, [0, 1] */
    float rest_volume_l[2];        /* mean training volume per gender, litres (0 when absent) */
    uint32_t reserved;
} pn_model_info; /* 64 bytes */

typedef struct pn_model_component {
    float sigma;              /* standard deviation of the coefficient b_m over the training scans */
    float variance_explained; /* share of the total breathing variance, [0, 1] */
    float volume_correlation; /* Pearson correlation of b_m with v over the training scans */
    float reserved;
} pn_model_component; /* 16 bytes */

/* GBPK (version 2): entry j of triangle t of component m is step[m] * q, q an integer. After the
 * header: float step[M] (finite, > 0), uint8 width[M][F] (0..bits; 0: the triangle's 9 entries are
 * 0), then the bit stream: for each m, t and j in order, q as a width[m][t]-bit two's-complement
 * integer, least significant bit first, from bit 0 of the stream's first byte on without gaps;
 * zero bits fill the last byte. Section size = 16 + 4 M + M F + ceil(9 * sum(width) / 8). */
#define PN_MODEL_PACKED_MAX_BITS 16u

typedef struct pn_model_packed_header {
    uint32_t bits;        /* B, 2..PN_MODEL_PACKED_MAX_BITS: the writer rounds to |q| <= 2^(B-1) - 1 */
    uint32_t reserved[3]; /* 0 */
} pn_model_packed_header; /* 16 bytes */

#define PN_BIN_DATA 0u         /* knot from this bin's trials */
#define PN_BIN_SPARSE 1u       /* from fewer trials than the learner's minimum; flagged in the report */
#define PN_BIN_INTERPOLATED 2u /* no trials: knot interpolated linearly from the neighbouring bins */
#define PN_BIN_OUTSIDE 3u      /* no trials and outside the populated range: not in the table */

typedef struct pn_model_type_bin {
    uint32_t trial_count; /* trials whose breathing type falls in [s_lo, s_hi) */
    uint32_t state;       /* PN_BIN_* */
    float s_lo, s_hi;     /* bin bounds */
    float s_mean;         /* mean type of its trials (bin centre when empty) */
    float reserved[3];
} pn_model_type_bin; /* 32 bytes */

typedef struct pn_model_pose_component {
    float variance;           /* eigenvalue of the residual-pose covariance, rad^2 */
    float volume_correlation; /* Pearson correlation of p_n with v */
    uint32_t kept;            /* 1 when used by E(g, v) (|correlation| >= the learner's threshold) */
    float reserved;
} pn_model_pose_component; /* 16 bytes */

#ifdef __cplusplus
}
#endif

#endif /* PNEUMA_FORMAT_H */
