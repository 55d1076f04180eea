// Reading a whole input file named on the command line (a waveform, a parameter file),
// with an error that says why it cannot be read: a missing file, no permission, or a
// directory (which std::ifstream opens without complaint and reads as empty).
#pragma once

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>

namespace ossicle::runtime {

// The bytes of `path`; throws std::invalid_argument "<path>: cannot read the <what>: <why>".
inline std::string read_text_file(const std::string& path, const std::string& what) {
  auto fail = [&] {
    throw std::invalid_argument(path + ": cannot read the " + what + ": " + std::strerror(errno));
  };
  errno = 0;
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) fail();
  std::string text;
  char buf[1 << 16];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, f.get())) > 0) text.append(buf, n);
  if (std::ferror(f.get())) fail();  // e.g. EISDIR
  return text;
}

}  // namespace ossicle::runtime
