// Describes any Pneuma asset (.pnb, .pnml, .pnc) as JSON: header, sections and metadata.
#pragma once

#include <cstdint>
#include <span>
#include <string>

#include "pneuma/baker/status.hpp"

namespace pneuma::baker {

// Validates `bytes` (16-byte aligned) as the kind its magic names and writes a JSON
// description into `json`. `name` labels errors (usually the path).
Status describe_asset(std::span<const uint8_t> bytes, const std::string& name, std::string& json);

}  // namespace pneuma::baker
