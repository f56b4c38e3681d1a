// The link's shared key: 32 random bytes, kept in a file as 64 hex digits (then at most one
// newline, LF or CRLF), e.g. made by `(umask 077 && openssl rand -hex 32 > fms.key)` or by
// write_new_key(). The key never crosses the link; both sides load it from their own file.
#pragma once

#include <stdexcept>
#include <string>

#include "link/frame.h"

namespace fms::link {

class KeyError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Reads a key file. Refuses, with KeyError naming the file and the reason, a file that is not
// a regular file, that group or others may read or write (as ssh refuses such private keys),
// or whose content is not exactly 64 hex digits and at most one line end (LF or CRLF).
Key load_key(const std::string& path);

// Makes a new random key (OpenSSL RAND_bytes) and writes it to a new file of mode 0600;
// refuses to overwrite an existing file.
Key write_new_key(const std::string& path);

// The key's content as the file holds it: 64 lower-case hex digits and a newline.
std::string key_file_text(const Key& key);

}  // namespace fms::link
