// Shared by every JSON reader (scene JSON, glTF pre-validation, config):
// the words an error message uses for a JSON value's type.
#pragma once
#include <nlohmann/json.hpp>

namespace stochz {

inline const char* json_type_name(const nlohmann::json& j) {
    switch (j.type()) {
        case nlohmann::json::value_t::null: return "null";
        case nlohmann::json::value_t::object: return "an object";
        case nlohmann::json::value_t::array: return "an array";
        case nlohmann::json::value_t::string: return "a string";
        case nlohmann::json::value_t::boolean: return "a boolean";
        case nlohmann::json::value_t::number_integer:
        case nlohmann::json::value_t::number_unsigned: return "an integer";
        case nlohmann::json::value_t::number_float: return "a number";
        default: return "an unsupported JSON value";
    }
}

}  // namespace stochz
