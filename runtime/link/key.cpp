#include "link/key.h"

#include <fcntl.h>
#include <openssl/crypto.h>
#include <openssl/rand.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace fms::link {

namespace {

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// Closes the descriptor on every path out.
struct Fd {
  int fd;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

}  // namespace

Key load_key(const std::string& path) {
  // O_NOFOLLOW is not used: a symlink to a protected file is fine, fstat sees the target. The
  // mode is checked on the opened descriptor, so the file checked is the file read.
  Fd f{::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK)};
  if (f.fd < 0) throw KeyError(path + ": cannot open key file: " + std::strerror(errno));
  struct stat st {};
  if (::fstat(f.fd, &st) != 0)
    throw KeyError(path + ": cannot stat key file: " + std::strerror(errno));
  if (!S_ISREG(st.st_mode)) throw KeyError(path + ": key file is not a regular file");
  if ((st.st_mode & 077) != 0) {
    char mode[8];
    std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
    throw KeyError(path + ": key file permissions " + mode +
                   " are too open: group or others may access it (chmod 600 " + path + ")");
  }
  char text[130];
  std::size_t n = 0;
  while (n < sizeof text) {
    const ssize_t got = ::read(f.fd, text + n, sizeof text - n);
    if (got < 0 && errno == EINTR) continue;
    if (got < 0) throw KeyError(path + ": cannot read key file: " + std::strerror(errno));
    if (got == 0) break;
    n += static_cast<std::size_t>(got);
  }
  // At most one line end after the digits: LF or CRLF.
  std::size_t len = n;
  if (len > 0 && text[len - 1] == '\n') --len;
  if (len > 0 && text[len - 1] == '\r' && len < n) --len;
  if (len > 0 && (text[len - 1] == '\n' || text[len - 1] == '\r')) {
    OPENSSL_cleanse(text, sizeof text);
    throw KeyError(path + ": key file must end with at most one newline (LF or CRLF) after its " +
                   std::to_string(2 * kKeyBytes) + " hex digits, not more line ends or a lone CR");
  }
  Key key{};
  const std::string bad = path + ": key file must hold exactly " + std::to_string(2 * kKeyBytes) +
                          " hex digits (32 bytes)";
  if (len != 2 * kKeyBytes) {
    OPENSSL_cleanse(text, sizeof text);
    throw KeyError(
        bad + ", it holds " +
        (n == sizeof text ? "more than " + std::to_string(len - 1) : std::to_string(len)) +
        " characters");
  }
  for (std::size_t i = 0; i < kKeyBytes; ++i) {
    const int hi = hex_value(text[2 * i]), lo = hex_value(text[2 * i + 1]);
    if (hi < 0 || lo < 0) {
      OPENSSL_cleanse(text, sizeof text);
      throw KeyError(bad + ", character " + std::to_string(2 * i + (hi < 0 ? 1 : 2)) +
                     " is not one");
    }
    key[i] = static_cast<std::uint8_t>(hi << 4 | lo);
  }
  OPENSSL_cleanse(text, sizeof text);
  return key;
}

std::string key_file_text(const Key& key) {
  return to_hex(key) + "\n";
}

Key write_new_key(const std::string& path) {
  Key key{};
  if (RAND_bytes(key.data(), static_cast<int>(key.size())) != 1)
    throw KeyError("cannot draw a random key (OpenSSL RAND_bytes failed)");
  Fd f{::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600)};
  if (f.fd < 0) throw KeyError(path + ": cannot create key file: " + std::strerror(errno));
  // The umask may only remove bits, but make sure nothing more than 0600 remains.
  if (::fchmod(f.fd, 0600) != 0)
    throw KeyError(path + ": cannot set key file mode: " + std::strerror(errno));
  const std::string text = key_file_text(key);
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t put = ::write(f.fd, text.data() + done, text.size() - done);
    if (put < 0 && errno == EINTR) continue;
    if (put < 0) throw KeyError(path + ": cannot write key file: " + std::strerror(errno));
    done += static_cast<std::size_t>(put);
  }
  return key;
}

}  // namespace fms::link
