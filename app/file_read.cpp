#include "app/file_read.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>

namespace microsnap::app {

std::optional<std::string> readRegularFile(const std::string& path, std::size_t maxBytes,
                                           std::string& why) {
  // O_NONBLOCK: opening a FIFO for reading would otherwise wait for a writer.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    why = errno == ENOENT ? "missing" : std::string("cannot read: ") + std::strerror(errno);
    return std::nullopt;
  }
  struct stat st {};
  std::optional<std::string> bytes;
  if (::fstat(fd, &st) != 0) {
    why = std::string("cannot read: ") + std::strerror(errno);
  } else if (!S_ISREG(st.st_mode)) {
    why = "is not a regular file";
  } else if (static_cast<std::uintmax_t>(st.st_size) > maxBytes) {
    why = "is " + std::to_string(st.st_size) + " bytes, more than the " +
          std::to_string(maxBytes) + " such a file may have";
  } else {
    bytes.emplace();
    char buffer[1 << 16];
    for (;;) {
      const ssize_t n = ::read(fd, buffer, sizeof buffer);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) {
        why = std::string("cannot read: ") + std::strerror(errno);
        bytes.reset();
        break;
      }
      if (n == 0) break;
      bytes->append(buffer, static_cast<std::size_t>(n));
      if (bytes->size() > maxBytes) {  // it grew since fstat
        why = "is more than the " + std::to_string(maxBytes) + " bytes such a file may have";
        bytes.reset();
        break;
      }
    }
  }
  ::close(fd);
  return bytes;
}

}  // namespace microsnap::app
