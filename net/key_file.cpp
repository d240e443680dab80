#include <stdexcept>
#include <string>

#include "net/file_read.h"
#include "net/protocol.h"

namespace microsnap::net {

Key loadKeyFile(const std::string& path) {
  const FileRead file = readRegularFile(path, kMaxKeyFileBytes);
  switch (file.refusal) {
    case FileRefusal::None:
      break;
    case FileRefusal::Missing:
      throw std::runtime_error("cannot read key file '" + path + "': missing");
    case FileRefusal::Directory:
      throw std::runtime_error("key file '" + path + "' is a directory, not a file holding a key");
    case FileRefusal::NotRegular:
      throw std::runtime_error("key file '" + path +
                               "' is not a regular file (a device, FIFO or socket)");
    case FileRefusal::TooLarge:
      throw std::runtime_error("key file '" + path + "' " + file.why);
    case FileRefusal::Unreadable:
      throw std::runtime_error("key file '" + path + "': " + file.why);
  }
  Key key;
  key.bytes.assign(file.bytes->begin(), file.bytes->end());
  if (!key.bytes.empty() && key.bytes.back() == '\n') key.bytes.pop_back();
  if (!key.bytes.empty() && key.bytes.back() == '\r') key.bytes.pop_back();
  if (key.bytes.size() < 16) {
    throw std::runtime_error("key file '" + path + "' holds " + std::to_string(key.bytes.size()) +
                             " bytes; a key needs at least 16");
  }
  return key;
}

}  // namespace microsnap::net
