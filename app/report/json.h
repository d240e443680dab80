// The little JSON the commands print: a string needs escaping, nothing else.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace microsnap::app {

// A JSON string literal.  Bytes that are not UTF-8 (a hostile sender's name,
// a file's) become U+FFFD: the line stays valid JSON.
inline std::string jsonString(const std::string& s) {
  return nlohmann::json(s).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace microsnap::app
