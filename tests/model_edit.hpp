// A committed .pnml with one section's bytes changed and its checksum made right, so that the
// change reaches the model reader's own validation (the damage tests of test_learn.cpp and
// test_model_compact.cpp).
#pragma once

#include <doctest/doctest.h>

#include <cstring>
#include <string>

#include "pneuma/baker/io.hpp"
#include "pneuma/baker/model_file.hpp"
#include "pneuma/pneuma.h"

namespace pneuma_test {

// `edit(bytes, size)` changes section `kind` of the model at `path` in place; the result of
// reading it back as "edited.pnml".
template <class Edit>
pneuma::baker::Status read_edited_model(const std::string& path, uint32_t kind, Edit edit) {
    using namespace pneuma::baker;
    AlignedBytes bytes;
    REQUIRE(read_file(path, bytes).ok());
    pn_container c;
    REQUIRE(pn_container_open(bytes.data(), bytes.size(), PN_MAGIC_MODEL, PN_MODEL_VERSION, &c) == PN_OK);
    uint64_t size = 0;
    const uint8_t* at = (const uint8_t*)pn_container_section(&c, kind, &size);
    REQUIRE(at);
    edit(bytes.data() + (at - bytes.data()), size);
    const uint32_t crc = pn_crc32(0, bytes.data() + PN_HEADER_SIZE, bytes.size() - PN_HEADER_SIZE);
    std::memcpy(bytes.data() + 24, &crc, 4);
    LearnedModel m;
    return read_model(bytes.span(), "edited.pnml", m);
}

}  // namespace pneuma_test
