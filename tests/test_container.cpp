// Container rules: CRC-32, header and section-table validation, on hand-made bytes.
#include <doctest/doctest.h>

#include <cstring>
#include <vector>

#include "pneuma/pneuma.h"

namespace {

struct alignas(16) Buffer {
    unsigned char bytes[256];
};

// A minimal valid container with one 16-byte section of kind 'TEST'.
size_t make(Buffer& b) {
    std::memset(b.bytes, 0, sizeof(b.bytes));
    pn_file_header h{};
    h.magic = PN_MAGIC_CLIP;
    h.version = 1;
    h.header_size = PN_HEADER_SIZE;
    h.section_count = 1;
    h.total_size = PN_HEADER_SIZE + PN_SECTION_ENTRY_SIZE + 16;
    pn_section_entry e{PN_FOURCC('T', 'E', 'S', 'T'), 1, PN_HEADER_SIZE + PN_SECTION_ENTRY_SIZE, 16, 0};
    std::memcpy(b.bytes + PN_HEADER_SIZE, &e, sizeof(e));
    for (int i = 0; i < 16; ++i) b.bytes[e.offset + i] = (unsigned char)i;
    h.checksum = pn_crc32(0, b.bytes + PN_HEADER_SIZE, h.total_size - PN_HEADER_SIZE);
    std::memcpy(b.bytes, &h, sizeof(h));
    return h.total_size;
}

void reseal(Buffer& b) {
    pn_file_header h;
    std::memcpy(&h, b.bytes, sizeof(h));
    h.checksum = pn_crc32(0, b.bytes + PN_HEADER_SIZE, h.total_size - PN_HEADER_SIZE);
    std::memcpy(b.bytes, &h, sizeof(h));
}

}  // namespace

TEST_CASE("crc32 matches the IEEE check value") {
    CHECK(pn_crc32(0, "123456789", 9) == 0xCBF43926u);
    CHECK(pn_crc32(0, "", 0) == 0u);
    // chaining equals one pass
    CHECK(pn_crc32(pn_crc32(0, "12345", 5), "6789", 4) == 0xCBF43926u);
}

TEST_CASE("fnv-1a name hash") {
    CHECK(pn_hash_name("", 0) == 2166136261u);
    CHECK(pn_hash_name("a", 1) == 0xE40C292Cu);
}

TEST_CASE("container: valid and each rejection") {
    Buffer b;
    const size_t n = make(b);
    pn_container c;
    REQUIRE(pn_container_open(b.bytes, n, PN_MAGIC_CLIP, 1, &c) == PN_OK);
    uint64_t size = 0;
    const unsigned char* s = (const unsigned char*)pn_container_section(&c, PN_FOURCC('T', 'E', 'S', 'T'), &size);
    REQUIRE(s);
    CHECK(size == 16);
    CHECK(s[15] == 15);
    CHECK(pn_container_section(&c, PN_FOURCC('N', 'O', 'P', 'E'), &size) == nullptr);
    CHECK(size == 0);

    CHECK(pn_container_open(b.bytes, n, PN_MAGIC_BAKED, 1, &c) == PN_ERROR_BAD_MAGIC);
    CHECK(pn_container_open(b.bytes, n - 1, PN_MAGIC_CLIP, 1, &c) == PN_ERROR_TRUNCATED);
    CHECK(pn_container_open(b.bytes, 3, PN_MAGIC_CLIP, 1, &c) == PN_ERROR_TRUNCATED);
    CHECK(pn_container_open(b.bytes + 1, n, PN_MAGIC_CLIP, 1, &c) == PN_ERROR_MISALIGNED);
    CHECK(pn_container_open(nullptr, n, PN_MAGIC_CLIP, 1, &c) == PN_ERROR_NULL_ARGUMENT);

    Buffer v = b;
    v.bytes[4] = 2;  // version 2 > max 1
    CHECK(pn_container_open(v.bytes, n, PN_MAGIC_CLIP, 1, &c) == PN_ERROR_UNSUPPORTED_VERSION);
    v = b;
    v.bytes[4] = 0;
    CHECK(pn_container_open(v.bytes, n, PN_MAGIC_CLIP, 1, &c) == PN_ERROR_UNSUPPORTED_VERSION);
    v = b;
    v.bytes[16] = 48;  // header_size
    CHECK(pn_container_open(v.bytes, n, PN_MAGIC_CLIP, 1, &c) == PN_ERROR_BAD_HEADER);
    v = b;
    v.bytes[PN_HEADER_SIZE + PN_SECTION_ENTRY_SIZE] ^= 1;  // payload bit flip
    CHECK(pn_container_open(v.bytes, n, PN_MAGIC_CLIP, 1, &c) == PN_ERROR_CHECKSUM);

    // section misaligned / outside / overlapping the table, resealed so only that rule fails
    v = b;
    v.bytes[PN_HEADER_SIZE + 8] = 72;
    reseal(v);
    CHECK(pn_container_open(v.bytes, n, PN_MAGIC_CLIP, 1, &c) == PN_ERROR_BAD_SECTION);
    v = b;
    v.bytes[PN_HEADER_SIZE + 16] = 17;  // size past the end
    reseal(v);
    CHECK(pn_container_open(v.bytes, n, PN_MAGIC_CLIP, 1, &c) == PN_ERROR_BAD_SECTION);
    v = b;
    v.bytes[PN_HEADER_SIZE + 8] = 16;  // inside the header
    reseal(v);
    CHECK(pn_container_open(v.bytes, n, PN_MAGIC_CLIP, 1, &c) == PN_ERROR_BAD_SECTION);
}

TEST_CASE("every result code has a distinct static message") {
    for (int i = 0; i < PN_ERROR_COUNT_; ++i) {
        const char* m = pn_result_message((pn_result)i);
        REQUIRE(m != nullptr);
        CHECK(std::strlen(m) > 1);
        for (int j = 0; j < i; ++j) CHECK(std::strcmp(m, pn_result_message((pn_result)j)) != 0);
    }
    CHECK(pn_result_message((pn_result)9999) != nullptr);
}
