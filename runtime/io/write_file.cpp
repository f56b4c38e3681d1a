#include "io/write_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace fms::io {
namespace {

Failure failure(const std::string& path, const std::string& reason) {
  return fail("cannot write " + path + ": " + reason, std::nullopt, ErrorKind::kIo);
}

// All of `bytes` to `fd`, or errno.
int write_all(int fd, std::string_view bytes) {
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd, bytes.data(), bytes.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    bytes.remove_prefix(static_cast<std::size_t>(n));
  }
  return 0;
}

}  // namespace

Result<> write_file(const std::string& path, std::string_view bytes) {
  if (path.empty()) return failure("''", "no file name given");
  if (is_standard_output(path)) {
    errno = 0;
    const bool ok = std::fwrite(bytes.data(), 1, bytes.size(), stdout) == bytes.size() &&
                    std::fflush(stdout) == 0;
    if (!ok) return failure("standard output", errno != 0 ? std::strerror(errno) : "write failed");
    return {};
  }
  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd < 0) return failure(path, std::strerror(errno));
  int err = write_all(fd, bytes);
  if (::close(fd) != 0 && err == 0) err = errno;
  if (err == 0 && std::rename(tmp.c_str(), path.c_str()) != 0) err = errno;
  if (err != 0) {
    std::remove(tmp.c_str());
    return failure(path, std::strerror(err));
  }
  return {};
}

}  // namespace fms::io
