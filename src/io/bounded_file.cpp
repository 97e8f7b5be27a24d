// compasscal: a whole input file read with a limit (see
// include/compasscal/io/bounded_file.h).
#include "compasscal/io/bounded_file.h"

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>

namespace compasscal {

namespace {

/// What one stat of `path` says: a folder, or a regular file's size (-1
/// for anything else: a pipe, a character device such as /dev/zero, or a
/// path that does not exist, which opening then reports).
struct PathKind {
  bool folder = false;
  std::int64_t regular_size = -1;
};

PathKind pathKind(const std::string& path) {
  struct stat st {};
  PathKind k;
  if (::stat(path.c_str(), &st) != 0) return k;
  k.folder = S_ISDIR(st.st_mode);
  if (S_ISREG(st.st_mode)) k.regular_size = static_cast<std::int64_t>(st.st_size);
  return k;
}

/// Up to max_bytes + 1 bytes of a stream, in chunks.
std::string readStream(std::ifstream& in, std::size_t max_bytes) {
  std::string buf;
  constexpr std::size_t kChunk = 1 << 20;
  while (in && buf.size() <= max_bytes) {
    const std::size_t at = buf.size();
    const std::size_t want = std::min(kChunk, max_bytes + 1 - at);
    buf.resize(at + want);
    in.read(&buf[at], static_cast<std::streamsize>(want));
    buf.resize(at + static_cast<std::size_t>(in.gcount()));
  }
  return buf;
}

/// "more than N bytes (M MiB) ..." of a refused size.
std::string tooLargeText(std::size_t max_bytes, const std::string& size_hint) {
  std::ostringstream s;
  s << "more than " << max_bytes << " bytes (" << (max_bytes >> 20)
    << " MiB), the most read of one such file";
  if (!size_hint.empty()) s << " (" << size_hint << ")";
  s << "; refused rather than read without end";
  return s.str();
}

}  // namespace

std::string readBoundedFile(const std::string& path, std::size_t max_bytes,
                            const std::string& size_hint) {
  const PathKind kind = pathKind(path);
  if (kind.folder) throw BoundedReadError("is a folder, not a file");
  const std::int64_t size = kind.regular_size;
  if (size > 0 && static_cast<std::uint64_t>(size) > max_bytes)
    throw BoundedReadError("the file holds " + std::to_string(size) + " bytes: " +
                           tooLargeText(max_bytes, size_hint));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw BoundedReadError(std::string("cannot open: ") + std::strerror(errno));
  std::string buf;
  if (size > 0) {  // a regular file: one read of its size
    buf.resize(static_cast<std::size_t>(size));
    in.read(&buf[0], size);
    buf.resize(static_cast<std::size_t>(in.gcount()));
  } else {  // a pipe, a device or a file that says 0 bytes (/proc): a stream, bounded
    buf = readStream(in, max_bytes);
    if (buf.size() > max_bytes)
      throw BoundedReadError("read as a stream, it gave " + tooLargeText(max_bytes, size_hint));
  }
  if (in.bad()) throw BoundedReadError("read error after " + std::to_string(buf.size()) + " bytes");
  return buf;
}

}  // namespace compasscal
