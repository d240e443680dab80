// Reading a file a user names (a key file; a recording's csv, yaml and images;
// a script): only a regular file, and only up to a size such a file can have,
// so a FIFO, a device or a directory in its place is refused by what it is,
// never waited on or read without end.  Each caller words the refusal for its
// own kind of file; `why` is a wording that fits any.
#pragma once

#include <cstddef>
#include <optional>
#include <string>

namespace microsnap::net {

enum class FileRefusal { None, Missing, Directory, NotRegular, TooLarge, Unreadable };

struct FileRead {
  std::optional<std::string> bytes;  // the whole file, when it could be read
  FileRefusal refusal = FileRefusal::None;
  // "missing", "is not a regular file" (also for a directory), "is N bytes, more
  // than the M such a file may have", "cannot read: <errno text>".
  std::string why;
};

FileRead readRegularFile(const std::string& path, std::size_t maxBytes);

}  // namespace microsnap::net
