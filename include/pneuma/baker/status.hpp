// Offline-side result type: success, or a message a technical artist can act on
// (which file, which field, what was expected).
#pragma once

#include <string>
#include <utility>

namespace pneuma::baker {

class Status {
public:
    Status() = default;
    static Status error(std::string message) {
        Status s;
        s.ok_ = false;
        s.message_ = std::move(message);
        return s;
    }
    bool ok() const { return ok_; }
    explicit operator bool() const { return ok_; }
    const std::string& message() const { return message_; }

private:
    bool ok_ = true;
    std::string message_;
};

// Progress callback for long operations: fraction in [0, 1] and a short stage label.
// Return false to cancel; the operation then fails with a "cancelled" status and writes nothing.
using ProgressFn = bool (*)(void* user, float fraction, const char* stage);

struct Progress {
    ProgressFn fn = nullptr;
    void* user = nullptr;
    bool report(float fraction, const char* stage) const { return fn ? fn(user, fraction, stage) : true; }
};

}  // namespace pneuma::baker
