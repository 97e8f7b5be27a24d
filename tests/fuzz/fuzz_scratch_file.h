// The fuzz targets of readers that take only a path (matio, the GPS CSV
// reader): each input is written to one temporary file of the process.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace fuzzscratch {

/// The process's scratch file (in $TMPDIR, else /tmp), made once.
inline const std::string& path(const char* stem) {
  static const std::string p = [stem] {
    const char* dir = std::getenv("TMPDIR");
    std::string s = std::string(dir && *dir ? dir : "/tmp") + "/" + stem + ".XXXXXX";
    const int fd = mkstemp(s.data());
    if (fd < 0) std::abort();
    close(fd);
    return s;
  }();
  return p;
}

/// The bytes written to the scratch file; its path.
inline const std::string& write(const char* stem, const std::uint8_t* data, std::size_t size) {
  const std::string& p = path(stem);
  std::FILE* f = std::fopen(p.c_str(), "wb");
  if (!f) std::abort();
  if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  return p;
}

}  // namespace fuzzscratch
