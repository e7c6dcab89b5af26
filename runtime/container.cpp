// Container validation shared by every Pneuma file kind, CRC-32 and name hashing.
#include "pneuma/pneuma.h"

#include <string.h>

namespace {

// CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320), slicing-by-4 tables built at compile time.
struct CrcTables {
    uint32_t t[4][256];
};

constexpr CrcTables make_crc_tables() {
    CrcTables tables{};
    for (uint32_t i = 0; i < 256; ++i) {
        uint32_t c = i;
        for (int k = 0; k < 8; ++k) c = (c & 1u) ? (0xEDB88320u ^ (c >> 1)) : (c >> 1);
        tables.t[0][i] = c;
    }
    for (uint32_t i = 0; i < 256; ++i)
        for (int s = 1; s < 4; ++s) tables.t[s][i] = (tables.t[s - 1][i] >> 8) ^ tables.t[0][tables.t[s - 1][i] & 0xFFu];
    return tables;
}

constexpr CrcTables kCrc = make_crc_tables();

const char* const kMessages[PN_ERROR_COUNT_] = {
    "ok",
    "a required pointer argument is null",
    "truncated: fewer bytes than the header or its total_size field says",
    "bad magic: not a Pneuma file of the expected kind",
    "unsupported version: the file is newer than this runtime (or version 0)",
    "bad header: header_size, flags or section_count out of range",
    "checksum mismatch: the payload's CRC-32 differs from the header's (corrupted file)",
    "bad section: a section lies outside the file, is misaligned, overlaps another or repeats",
    "missing section: a section this file kind requires is absent",
    "size mismatch: a section's size disagrees with the counts it declares",
    "index out of range: a vertex run points outside the mesh or runs overlap or are unsorted",
    "bad value: a number is NaN, infinite or outside its allowed range",
    "misaligned: the asset bytes must start at a 16-byte aligned address",
    "buffer too small: an output count is below what the size query returns",
    "invalid argument: a count, stride or level of detail is out of range",
    "not linear: collapse needs a weight table that is linear in v",
};

}  // namespace

extern "C" {

const char* pn_result_message(pn_result r) {
    unsigned i = (unsigned)r;
    return i < (unsigned)PN_ERROR_COUNT_ ? kMessages[i] : "unknown pneuma result code";
}

uint32_t pn_crc32(uint32_t crc, const void* data, size_t size) {
    const uint8_t* p = (const uint8_t*)data;
    uint32_t c = ~crc;
    while (size >= 4) {
        uint32_t w;
        memcpy(&w, p, 4);  // little-endian host assumed (x86-64, AArch64)
        c ^= w;
        c = kCrc.t[3][c & 0xFF] ^ kCrc.t[2][(c >> 8) & 0xFF] ^ kCrc.t[1][(c >> 16) & 0xFF] ^ kCrc.t[0][c >> 24];
        p += 4;
        size -= 4;
    }
    while (size--) c = kCrc.t[0][(c ^ *p++) & 0xFF] ^ (c >> 8);
    return ~c;
}

uint32_t pn_hash_name(const char* name, size_t size) {
    uint32_t h = 2166136261u;
    for (size_t i = 0; i < size; ++i) {
        h ^= (uint8_t)name[i];
        h *= 16777619u;
    }
    return h;
}

pn_result pn_container_open(const void* data, size_t size, uint32_t magic, uint32_t max_version, pn_container* out) {
    if (!out) return PN_ERROR_NULL_ARGUMENT;
    memset(out, 0, sizeof(*out));
    if (!data) return PN_ERROR_NULL_ARGUMENT;
    if (((uintptr_t)data & (PN_CONTAINER_ALIGNMENT - 1)) != 0) return PN_ERROR_MISALIGNED;
    const uint8_t* bytes = (const uint8_t*)data;
    if (size < 4) return PN_ERROR_TRUNCATED;
    uint32_t file_magic;
    memcpy(&file_magic, bytes, 4);
    if (file_magic != magic) return PN_ERROR_BAD_MAGIC;
    if (size < PN_HEADER_SIZE) return PN_ERROR_TRUNCATED;
    pn_file_header h;
    memcpy(&h, bytes, sizeof(h));
    if (h.version == 0 || h.version > max_version) return PN_ERROR_UNSUPPORTED_VERSION;
    if (h.header_size != PN_HEADER_SIZE || h.flags != 0 || h.section_count > PN_MAX_SECTIONS) return PN_ERROR_BAD_HEADER;
    if (h.total_size > size) return PN_ERROR_TRUNCATED;
    const uint64_t table_end = (uint64_t)h.header_size + (uint64_t)h.section_count * PN_SECTION_ENTRY_SIZE;
    if (h.total_size < table_end) return PN_ERROR_BAD_HEADER;
    if (pn_crc32(0, bytes + h.header_size, (size_t)(h.total_size - h.header_size)) != h.checksum) return PN_ERROR_CHECKSUM;

    const pn_section_entry* sections = (const pn_section_entry*)(bytes + h.header_size);
    for (uint32_t i = 0; i < h.section_count; ++i) {
        const pn_section_entry& s = sections[i];
        if (s.reserved != 0 || s.version == 0) return PN_ERROR_BAD_SECTION;
        if (s.offset % PN_CONTAINER_ALIGNMENT != 0 || s.offset < table_end) return PN_ERROR_BAD_SECTION;
        if (s.offset > h.total_size || s.size > h.total_size - s.offset) return PN_ERROR_BAD_SECTION;
        for (uint32_t j = 0; j < i; ++j) {
            const pn_section_entry& o = sections[j];
            if (o.kind == s.kind) return PN_ERROR_BAD_SECTION;
            const bool disjoint = s.offset + s.size <= o.offset || o.offset + o.size <= s.offset;
            if (!disjoint && s.size != 0 && o.size != 0) return PN_ERROR_BAD_SECTION;
        }
    }
    out->data = bytes;
    out->size = h.total_size;
    out->header = h;
    out->sections = sections;
    return PN_OK;
}

const void* pn_container_section(const pn_container* c, uint32_t kind, uint64_t* size) {
    if (size) *size = 0;
    if (!c || !c->data) return nullptr;
    for (uint32_t i = 0; i < c->header.section_count; ++i) {
        if (c->sections[i].kind == kind) {
            if (size) *size = c->sections[i].size;
            return c->data + c->sections[i].offset;
        }
    }
    return nullptr;
}

}  // extern "C"
