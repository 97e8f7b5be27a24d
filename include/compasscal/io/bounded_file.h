// compasscal: a whole input file read with a limit, so that no file, pipe
// or device (an endless `yes`, /dev/zero) can make a reader hang or take
// all memory.  A regular file's size is checked before it is read; a pipe
// or device is read as a stream (e.g. `<(zcat x.000.gz)`) and no further
// than the limit.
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

/// The bytes of the file at `path`, at most `max_bytes` of them.  Throws
/// BoundedReadError when it cannot be opened or read, or holds more than
/// `max_bytes`; the message then ends with `size_hint` (what a real file
/// of the kind holds, e.g. "a 6-hour cast at one ping a second is about
/// 20 MB").  An empty file gives an empty string.
std::string readBoundedFile(const std::string& path, std::size_t max_bytes,
                            const std::string& size_hint);

}  // namespace compasscal
