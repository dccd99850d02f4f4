// Error types shared by every layer.
// InputError is bad input from the user (exit code 2); its message is one line
// that names the file and the field or index. Anything else is a bug (exit 1).
#pragma once
#include <stdexcept>
#include <string>

namespace stochz {

struct InputError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

// "file: field: what" — the one-line form every bad-input message takes.
inline InputError input_error(const std::string& file, const std::string& field,
                              const std::string& what) {
    std::string msg = file.empty() ? std::string("<input>") : file;
    if (!field.empty()) msg += ": " + field;
    msg += ": " + what;
    return InputError(msg);
}

}  // namespace stochz
