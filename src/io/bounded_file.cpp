// compasscal: a whole input file read with a limit (see
// include/compasscal/io/bounded_file.h).
#include "compasscal/io/bounded_file.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <sstream>
#include <thread>

namespace compasscal {

namespace {

/// An open descriptor, closed when it goes.
struct Descriptor {
  int fd = -1;
  ~Descriptor() {
    if (fd >= 0) ::close(fd);
  }
};

/// "more than N bytes (M MiB) ..." of a refused size.
std::string tooLargeText(std::size_t max_bytes, const std::string& size_hint) {
  std::ostringstream s;
  s << "more than " << max_bytes << " bytes (" << (max_bytes >> 20)
    << " MiB), the most read of one such file";
  if (!size_hint.empty()) s << " (" << size_hint << ")";
  s << "; refused rather than read without end";
  return s.str();
}

std::string seconds(double s) {
  std::ostringstream o;
  o << s << " s";
  return o.str();
}

/// A regular file of `size` bytes, read whole.
std::string readRegular(int fd, std::size_t size) {
  std::string buf(size, '\0');
  std::size_t at = 0;
  while (at < size) {
    const ssize_t n = ::read(fd, &buf[at], size - at);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw BoundedReadError("read error after " + std::to_string(at) + " bytes: " +
                                      std::strerror(errno));
    if (n == 0) break;  // shrank while read
    at += static_cast<std::size_t>(n);
  }
  buf.resize(at);
  return buf;
}

/// Up to max_bytes + 1 bytes of a pipe, FIFO or device opened without
/// blocking.  A FIFO that no program has open for writing reads as the end
/// of the file at once; it is given waits.writer_s for a writer to come
/// (a named pipe opened before its writer), then refused.  A pipe whose
/// writer sends nothing for waits.idle_s is refused as well: no read waits
/// for ever.
std::string readStream(int fd, bool fifo, std::size_t max_bytes, const PipeWaits& waits) {
  using Clock = std::chrono::steady_clock;
  std::string buf;
  bool writer_seen = !fifo;
  const Clock::time_point opened = Clock::now();
  constexpr std::size_t kChunk = 1 << 20;
  while (buf.size() <= max_bytes) {
    const std::size_t at = buf.size();
    buf.resize(at + std::min(kChunk, max_bytes + 1 - at));
    const ssize_t n = ::read(fd, &buf[at], buf.size() - at);
    const int err = errno;
    buf.resize(at + static_cast<std::size_t>(std::max<ssize_t>(n, 0)));
    if (n > 0) {
      writer_seen = true;
      continue;
    }
    if (n == 0 && writer_seen) break;  // the end of the stream
    if (n == 0) {                      // a FIFO with no writer yet
      const double waited = std::chrono::duration<double>(Clock::now() - opened).count();
      if (waited >= waits.writer_s)
        throw BoundedReadError("a named pipe (FIFO) that no program writes to: nothing came in " +
                               seconds(waits.writer_s));
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      continue;
    }
    if (err == EINTR) continue;
    if (err != EAGAIN && err != EWOULDBLOCK)
      throw BoundedReadError("read error after " + std::to_string(buf.size()) + " bytes: " +
                             std::strerror(err));
    writer_seen = true;  // a writer holds it open and has sent nothing yet
    pollfd p{fd, POLLIN, 0};
    const int ready = ::poll(&p, 1, static_cast<int>(waits.idle_s * 1000));
    if (ready == 0)
      throw BoundedReadError("the pipe's writer sent nothing for " + seconds(waits.idle_s) +
                             " after " + std::to_string(buf.size()) + " bytes");
  }
  return buf;
}

}  // namespace

std::string readBoundedFile(const std::string& path, std::size_t max_bytes,
                            const std::string& size_hint, const PipeWaits& waits) {
  // O_NONBLOCK: opening a FIFO that no program writes to would otherwise
  // wait for a writer for ever.
  Descriptor f{::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC)};
  if (f.fd < 0) throw BoundedReadError(std::string("cannot open: ") + std::strerror(errno));
  struct stat st {};
  if (::fstat(f.fd, &st) != 0)
    throw BoundedReadError(std::string("cannot open: ") + std::strerror(errno));
  if (S_ISDIR(st.st_mode)) throw BoundedReadError("is a folder, not a file");
  if (S_ISREG(st.st_mode) && st.st_size > 0) {
    const auto size = static_cast<std::uint64_t>(st.st_size);
    if (size > max_bytes)
      throw BoundedReadError("the file holds " + std::to_string(size) + " bytes: " +
                             tooLargeText(max_bytes, size_hint));
    return readRegular(f.fd, static_cast<std::size_t>(size));
  }
  // a pipe, a FIFO, a device or a file that says 0 bytes (/proc): a stream, bounded
  std::string buf = readStream(f.fd, S_ISFIFO(st.st_mode), max_bytes, waits);
  if (buf.size() > max_bytes)
    throw BoundedReadError("read as a stream, it gave " + tooLargeText(max_bytes, size_hint));
  return buf;
}

std::string notARegularFile(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return "file not found";
  if (S_ISREG(st.st_mode)) return "";
  if (S_ISDIR(st.st_mode)) return "is a folder, not a file";
  if (S_ISFIFO(st.st_mode)) return "is a named pipe (FIFO), not a regular file";
  if (S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode)) return "is a device, not a regular file";
  if (S_ISSOCK(st.st_mode)) return "is a socket, not a regular file";
  return "is not a regular file";
}

}  // namespace compasscal
