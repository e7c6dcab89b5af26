// The common driver of the container fuzzers: the input copied to 16-byte aligned storage (the
// loaders require it; the fuzzer's buffer has none) and exercised twice, as given and with the
// header checksum made right, so that mutations also reach the structural validation behind it.
#pragma once

#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "pneuma/format.h"
#include "pneuma/pneuma.h"

template <class Exercise>
int fuzz_container_input(const uint8_t* data, size_t size, Exercise exercise) {
    void* bytes = std::aligned_alloc(16, (size + 16) & ~size_t(15));
    if (!bytes) return 0;
    if (size) std::memcpy(bytes, data, size);
    exercise(bytes, size);
    if (size >= PN_HEADER_SIZE) {
        pn_file_header h;
        std::memcpy(&h, bytes, sizeof(h));
        if (h.total_size >= PN_HEADER_SIZE && h.total_size <= size) {
            h.checksum = pn_crc32(0, (const uint8_t*)bytes + PN_HEADER_SIZE, (size_t)(h.total_size - PN_HEADER_SIZE));
            std::memcpy(bytes, &h, sizeof(h));
            exercise(bytes, size);
        }
    }
    std::free(bytes);
    return 0;
}
