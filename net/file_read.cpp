#include "net/file_read.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>

namespace microsnap::net {

namespace {

FileRead refused(FileRefusal refusal, std::string why) {
  FileRead r;
  r.refusal = refusal;
  r.why = std::move(why);
  return r;
}

std::string tooLarge(std::uintmax_t size, std::size_t maxBytes) {
  return "is " + std::to_string(size) + " bytes, more than the " + std::to_string(maxBytes) +
         " such a file may have";
}

}  // namespace

FileRead readRegularFile(const std::string& path, std::size_t maxBytes) {
  // O_NONBLOCK: opening a FIFO for reading would otherwise wait for a writer.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (fd < 0) {
    if (errno == ENOENT) return refused(FileRefusal::Missing, "missing");
    return refused(FileRefusal::Unreadable, std::string("cannot read: ") + std::strerror(errno));
  }
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    return refused(FileRefusal::Unreadable, std::string("cannot read: ") + std::strerror(errno));
  }
  if (S_ISDIR(st.st_mode)) return refused(FileRefusal::Directory, "is not a regular file");
  if (!S_ISREG(st.st_mode)) return refused(FileRefusal::NotRegular, "is not a regular file");
  if (static_cast<std::uintmax_t>(st.st_size) > maxBytes) {
    return refused(FileRefusal::TooLarge,
                   tooLarge(static_cast<std::uintmax_t>(st.st_size), maxBytes));
  }
  std::string bytes;
  bytes.reserve(static_cast<std::size_t>(st.st_size));
  char buffer[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      return refused(FileRefusal::Unreadable, std::string("cannot read: ") + std::strerror(errno));
    }
    if (n == 0) break;
    bytes.append(buffer, static_cast<std::size_t>(n));
    if (bytes.size() > maxBytes) {  // it grew since fstat
      return refused(FileRefusal::TooLarge,
                     tooLarge(bytes.size(), maxBytes) + " (it grew while read)");
    }
  }
  FileRead r;
  r.bytes = std::move(bytes);
  return r;
}

}  // namespace microsnap::net
