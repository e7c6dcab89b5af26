// pneuma::baker library version; the learning, synthesis and baking stages add their own files.
#include "pneuma/pneuma.h"

namespace pneuma::baker {
const char* version_string() { return "0.1.0"; }
}  // namespace pneuma::baker
