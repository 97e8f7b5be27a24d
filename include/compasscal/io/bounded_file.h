// compasscal: a whole input file read with a limit, so that no file, pipe
// or device (an endless `yes`, /dev/zero, a named pipe nobody writes to)
// can make a reader hang or take all memory.  A regular file's size is
// checked before it is read; a pipe or device is read as a stream (e.g.
// `<(zcat x.000.gz)`), no further than the limit and never waiting for
// ever.
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>

namespace compasscal {

/// Why a file could not be read whole; the message says the problem
/// without the path (the reader's own error names the file).
class BoundedReadError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// How long a pipe read as a stream may keep a reader waiting, s.
struct PipeWaits {
  double writer_s = 5;   ///< a named pipe (FIFO) with no writer yet, > 0
  double idle_s = 300;   ///< a writer that sends nothing, > 0
};

/// The bytes of the file at `path`, at most `max_bytes` of them.  Throws
/// BoundedReadError when it cannot be opened or read, or holds more than
/// `max_bytes`; the message then ends with `size_hint` (what a real file
/// of the kind holds, e.g. "a 6-hour cast at one ping a second is about
/// 20 MB").  A named pipe that no program writes to within
/// waits.writer_s, or whose writer sends nothing for waits.idle_s, is
/// refused saying so.  An empty file gives an empty string.
std::string readBoundedFile(const std::string& path, std::size_t max_bytes,
                            const std::string& size_hint, const PipeWaits& waits = {});

/// Why `path` is not a regular file ("file not found", "is a named pipe
/// (FIFO), not a regular file", ...), or "" when it is one.  For inputs a
/// library opens itself (netCDF, MATLAB, magnetic models): opening a FIFO
/// would wait for a writer for ever.
std::string notARegularFile(const std::string& path);

}  // namespace compasscal
