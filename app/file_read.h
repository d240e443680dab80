// Reading a file a user names (a recording's csv, yaml and images, a script):
// only a regular file, and only up to a size such a file can have, so a FIFO,
// a device or a directory in its place is refused by name, never waited on or
// read without end.
#pragma once

#include <cstddef>
#include <optional>
#include <string>

namespace microsnap::app {

// The file's bytes, or nullopt and why not in `why`: "missing", "is not a
// regular file", "is N bytes, more than the M such a file may have", "cannot
// read: <errno text>".
std::optional<std::string> readRegularFile(const std::string& path, std::size_t maxBytes,
                                           std::string& why);

}  // namespace microsnap::app
