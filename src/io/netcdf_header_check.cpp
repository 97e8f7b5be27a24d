#include "compasscal/io/netcdf_header_check.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "compasscal/io/bounded_file.h"

namespace compasscal {

namespace {

/// Longest name netCDF allows (NC_MAX_NAME); our readers' name buffers
/// hold this many bytes.
constexpr std::uint64_t kMaxNameBytes = 256;
/// The bytes of a file read at first; more only when the header is longer.
constexpr std::uint64_t kFirstRead = 64 * 1024;

std::string str(std::uint64_t n) { return std::to_string(n); }

/// A name from the file as text fit for a message: bytes outside printable
/// ASCII as \xNN, cut after 64 characters.
std::string printable(const std::string& raw) {
  std::string s;
  for (std::size_t i = 0; i < raw.size() && i < 64; ++i) {
    const unsigned char c = static_cast<unsigned char>(raw[i]);
    if (c >= 0x20 && c < 0x7f && c != '\\') {
      s += static_cast<char>(c);
    } else {
      char b[8];
      std::snprintf(b, sizeof b, "\\x%02X", c);
      s += b;
    }
  }
  return raw.size() > 64 ? s + "..." : s;
}

std::uint64_t mulSaturated(std::uint64_t a, std::uint64_t b) {
  std::uint64_t r;
  return __builtin_mul_overflow(a, b, &r) ? UINT64_MAX : r;
}

std::uint64_t addSaturated(std::uint64_t a, std::uint64_t b) {
  std::uint64_t r;
  return __builtin_add_overflow(a, b, &r) ? UINT64_MAX : r;
}

std::uint64_t padded4(std::uint64_t n) { return addSaturated(n, 3) / 4 * 4; }

/// The bytes of a file in memory or on disk (read on demand: the header's
/// prefix, and the few bytes an HDF5 signature probe needs).
class ByteSource {
 public:
  ByteSource(const std::string& name, const std::uint8_t* data, std::uint64_t size)
      : name_(name), in_memory_(true), data_(data), size_(size) {}
  ByteSource(const std::string& name, int fd, std::uint64_t size)
      : name_(name), fd_(fd), size_(size) {}
  const std::string& name() const { return name_; }
  std::uint64_t size() const { return size_; }
  /// n bytes from pos (pos + n <= size()), valid until the next call.
  const std::uint8_t* bytes(std::uint64_t pos, std::uint64_t n) {
    if (in_memory_) return data_ + pos;
    if (pos + n <= prefix_.size()) return prefix_.data() + pos;
    if (pos > prefix_.size() + kFirstRead) {  // far ahead: read just these
      scratch_.resize(n);
      readInto(pos, n, scratch_.data());
      return scratch_.data();
    }
    const std::uint64_t old = prefix_.size();
    std::uint64_t want = std::max({2 * old, pos + n, kFirstRead});
    if (want > size_) want = size_;
    prefix_.resize(want);
    readInto(old, want - old, prefix_.data() + old);
    return prefix_.data() + pos;
  }

 private:
  void readInto(std::uint64_t pos, std::uint64_t n, std::uint8_t* out) const {
    for (std::uint64_t got = 0; got < n;) {
      const ssize_t r = ::pread(fd_, out + got, n - got, static_cast<off_t>(pos + got));
      if (r <= 0)
        throw std::runtime_error(name_ + ": cannot read: " +
                                 (r < 0 ? std::strerror(errno) : "the file ended early"));
      got += static_cast<std::uint64_t>(r);
    }
  }
  const std::string& name_;
  bool in_memory_ = false;
  const std::uint8_t* data_ = nullptr;
  int fd_ = -1;
  std::uint64_t size_;
  std::vector<std::uint8_t> prefix_, scratch_;
};

/// Big-endian fields of a classic header, read in order.
class HeaderCursor {
 public:
  HeaderCursor(ByteSource& bytes, int version) : bytes_(bytes), version_(version) {}

  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error(bytes_.name() + ": netCDF header: " + what);
  }
  std::uint64_t position() const { return pos_; }
  std::uint64_t fileSize() const { return bytes_.size(); }
  std::uint64_t bytesLeft() const { return bytes_.size() - pos_; }
  int version() const { return version_; }
  /// Bytes of a NON_NEG field (counts, lengths): 8 in CDF-5, else 4.
  int countBytes() const { return version_ == 5 ? 8 : 4; }
  /// Bytes of an OFFSET field (a variable's begin): 4 in CDF-1, else 8.
  int offsetBytes() const { return version_ == 1 ? 4 : 8; }

  /// Pass over n bytes; fails when the file ends first.
  void skip(std::uint64_t n, const std::string& what) {
    if (n > bytesLeft())
      fail(what + " at byte " + str(pos_) + " needs " + str(n) + " bytes; the file ends at byte " +
           str(bytes_.size()));
    pos_ += n;
  }
  /// The next n bytes (n small); fails when the file ends first.
  const std::uint8_t* take(std::uint64_t n, const std::string& what) {
    const std::uint64_t at = pos_;
    skip(n, what);
    return bytes_.bytes(at, n);
  }
  std::uint64_t unsignedField(int bytes, const std::string& what) {
    const std::uint8_t* p = take(static_cast<std::uint64_t>(bytes), what);
    std::uint64_t v = 0;
    for (int i = 0; i < bytes; ++i) v = v << 8 | p[i];
    return v;
  }
  /// A non-negative signed field of `bytes` bytes.
  std::uint64_t nonNegative(int bytes, const std::string& what) {
    const std::uint64_t v = unsignedField(bytes, what);
    if (v >> (8 * bytes - 1)) fail(what + " is negative (bytes " + hex(v, bytes) + ")");
    return v;
  }
  std::uint64_t count(const std::string& what) { return nonNegative(countBytes(), what); }
  static std::string hex(std::uint64_t v, int bytes) {
    char b[24];
    std::snprintf(b, sizeof b, "0x%0*llX", 2 * bytes, static_cast<unsigned long long>(v));
    return b;
  }

 private:
  ByteSource& bytes_;
  std::uint64_t pos_ = 0;
  int version_;
};

/// The header's list tags.
constexpr std::uint64_t kTagDimension = 0x0A, kTagVariable = 0x0B, kTagAttribute = 0x0C;

/// Bytes of one value of nc_type code t (NC_BYTE = 1 ... NC_UINT64 = 11), 0
/// when the code is not a type of this format version.
std::uint64_t typeBytes(std::uint64_t t, int version) {
  static const std::uint64_t bytes[] = {0, 1, 1, 2, 4, 4, 8, 1, 2, 4, 8, 8};
  const std::uint64_t last = version == 5 ? 11 : 6;
  return t >= 1 && t <= last ? bytes[t] : 0;
}

std::uint64_t readType(HeaderCursor& c, const std::string& what) {
  const std::uint64_t t = c.unsignedField(4, what + " type");
  if (typeBytes(t, c.version()) == 0)
    c.fail(what + " has type code " + str(t) + ", not a type of netCDF format CDF-" +
           str(static_cast<std::uint64_t>(c.version())));
  return t;
}

std::string readName(HeaderCursor& c, const std::string& what) {
  const std::uint64_t n = c.count(what + " name length");
  if (n == 0 || n > kMaxNameBytes)
    c.fail(what + " name length " + str(n) + " at byte " + str(c.position()) +
           ": a netCDF name has 1 to " + str(kMaxNameBytes) + " bytes");
  const std::uint8_t* p = c.take(padded4(n), what + " name");
  return std::string(reinterpret_cast<const char*>(p), n);
}

/// A list's tag and element count; 0 for an absent list.  A count that
/// items of at least min_item_bytes each cannot fit in the rest of the
/// file is refused.
std::uint64_t readListCount(HeaderCursor& c, std::uint64_t tag, const std::string& what,
                            std::uint64_t min_item_bytes) {
  const std::uint64_t at = c.position();
  const std::uint64_t t = c.unsignedField(4, what + " tag");
  const std::uint64_t n = c.count(what + " count");
  if (t == 0 && n == 0) return 0;
  if (t != tag)
    c.fail(what + " at byte " + str(at) + ": tag " + HeaderCursor::hex(t, 4) + ", expected " +
           HeaderCursor::hex(tag, 4) + " or an absent list (zero)");
  if (n > c.bytesLeft() / min_item_bytes)
    c.fail(what + " count " + str(n) + " at byte " + str(at + 4) + ": that many need at least " +
           str(mulSaturated(n, min_item_bytes)) + " bytes; only " + str(c.bytesLeft()) +
           " of the file's " + str(c.fileSize()) + " bytes follow");
  return n;
}

void skipAttributes(HeaderCursor& c, const std::string& owner) {
  const std::uint64_t min_attribute = 2 * c.countBytes() + 8;
  const std::uint64_t n = readListCount(c, kTagAttribute, owner + " attribute list", min_attribute);
  for (std::uint64_t i = 0; i < n; ++i) {
    const std::string what = owner + " attribute " + str(i);
    const std::string att = "attribute '" + (owner == "global" ? "" : owner + ":") +
                            printable(readName(c, what)) + "'";
    const std::uint64_t size = typeBytes(readType(c, att), c.version());
    const std::uint64_t values = c.count(att + " value count");
    if (values > c.bytesLeft() / size)
      c.fail(att + ": " + str(values) + " values x " + str(size) + " bytes at byte " +
             str(c.position()) + "; only " + str(c.bytesLeft()) + " of the file's " +
             str(c.fileSize()) + " bytes follow");
    c.skip(padded4(values * size), att + " values");
  }
}

struct Dimension {
  std::string name;
  std::uint64_t length;  ///< 0: the record (unlimited) dimension
};

struct Variable {
  std::string name;
  std::vector<std::uint64_t> dims;  ///< dimension ids, outer first
  std::uint64_t type = 0, vsize = 0, begin = 0;
};

std::vector<Dimension> readDimensions(HeaderCursor& c) {
  const std::uint64_t n =
      readListCount(c, kTagDimension, "dimension list", 2 * c.countBytes() + 4);
  std::vector<Dimension> dims;
  for (std::uint64_t i = 0; i < n; ++i) {
    Dimension d;
    d.name = readName(c, "dimension " + str(i));
    d.length = c.count("dimension '" + printable(d.name) + "' length");
    for (const Dimension& e : dims)
      if (d.length == 0 && e.length == 0)
        c.fail("dimensions '" + printable(e.name) + "' and '" + printable(d.name) +
               "' both have length 0 (unlimited); a classic file has at most one");
    dims.push_back(d);
  }
  return dims;
}

std::vector<Variable> readVariables(HeaderCursor& c, const std::vector<Dimension>& dims) {
  const std::uint64_t min_variable = 4 * c.countBytes() + 12 + c.offsetBytes();
  const std::uint64_t n = readListCount(c, kTagVariable, "variable list", min_variable);
  std::vector<Variable> vars;
  for (std::uint64_t i = 0; i < n; ++i) {
    Variable v;
    v.name = readName(c, "variable " + str(i));
    const std::string what = "variable '" + printable(v.name) + "'";
    const std::uint64_t rank = c.count(what + " dimension count");
    if (rank > c.bytesLeft() / c.countBytes())
      c.fail(what + " dimension count " + str(rank) + " at byte " + str(c.position()) +
             ": more ids than the " + str(c.bytesLeft()) + " bytes that follow can hold");
    for (std::uint64_t k = 0; k < rank; ++k) {
      const std::uint64_t id = c.count(what + " dimension id");
      if (id >= dims.size())
        c.fail(what + " dimension " + str(k) + " has id " + str(id) + "; the file defines " +
               str(dims.size()) + " dimensions");
      if (k > 0 && dims[id].length == 0)
        c.fail(what + ": the unlimited dimension '" + printable(dims[id].name) +
               "' is not its first dimension");
      v.dims.push_back(id);
    }
    skipAttributes(c, printable(v.name));
    v.type = readType(c, what);
    // unsigned: a CDF-1/2 variable over 4 GiB has vsize 2^32 - 1
    v.vsize = c.unsignedField(c.countBytes(), what + " vsize");
    v.begin = c.nonNegative(c.offsetBytes(), what + " begin offset");
    vars.push_back(v);
  }
  return vars;
}

/// "(time = 7 records, bin = 20) x 4-byte values" for a message.
std::string shapeText(const Variable& v, const std::vector<Dimension>& dims,
                      std::uint64_t numrecs, bool streaming) {
  std::string s = "(";
  for (std::size_t k = 0; k < v.dims.size(); ++k) {
    const Dimension& d = dims[v.dims[k]];
    s += (k ? ", " : "") + printable(d.name) + " = ";
    s += d.length ? str(d.length) : streaming ? "? records" : str(numrecs) + " records";
  }
  return s + ") x " + str(typeBytes(v.type, 5)) + "-byte values";
}

/// Every variable's data inside the file, after the header.
void checkVariableData(HeaderCursor& c, const std::vector<Dimension>& dims,
                       const std::vector<Variable>& vars, std::uint64_t numrecs,
                       bool streaming) {
  const std::uint64_t header_end = c.position(), size = c.fileSize();
  std::vector<std::uint64_t> bytes(vars.size());  // fixed: all; record: one record
  std::uint64_t record_bytes = 0;  // a lower bound on one record (padding aside)
  for (std::size_t i = 0; i < vars.size(); ++i) {
    const Variable& v = vars[i];
    const std::string what = "variable '" + printable(v.name) + "' ";
    bytes[i] = typeBytes(v.type, c.version());
    for (std::uint64_t id : v.dims)
      if (dims[id].length) bytes[i] = mulSaturated(bytes[i], dims[id].length);
    const bool record = !v.dims.empty() && dims[v.dims[0]].length == 0;
    if (record) record_bytes = addSaturated(record_bytes, bytes[i]);
    if (v.begin < header_end)
      c.fail(what + "begins at byte " + str(v.begin) + ", inside the header (bytes 0 to " +
             str(header_end) + ")");
    if (v.vsize > size)
      c.fail(what + "vsize " + str(v.vsize) + " exceeds the file's " + str(size) + " bytes");
    const std::uint64_t records = record ? (streaming ? 1 : numrecs) : 1;
    if (records > 0 && addSaturated(v.begin, bytes[i]) > size)
      c.fail(what + shapeText(v, dims, numrecs, streaming) + " = " + str(bytes[i]) +
             " bytes from byte " + str(v.begin) + " exceed the file's " + str(size) + " bytes");
  }
  if (streaming || numrecs == 0) return;
  for (std::size_t i = 0; i < vars.size(); ++i) {
    const Variable& v = vars[i];
    if (v.dims.empty() || dims[v.dims[0]].length != 0) continue;
    const std::uint64_t end = addSaturated(
        addSaturated(v.begin, mulSaturated(numrecs - 1, record_bytes)), bytes[i]);
    if (end > size)
      c.fail("variable '" + printable(v.name) + "' " + shapeText(v, dims, numrecs, streaming) +
             ": its last record (of at least " + str(record_bytes) + " bytes each) ends at byte " +
             str(end) + ", past the file's " + str(size) + " bytes");
  }
}

/// The classic header (magic already matched).
void checkClassic(ByteSource& bytes, int version) {
  HeaderCursor c(bytes, version);
  c.skip(4, "magic");
  const int n = c.countBytes();
  const std::uint64_t numrecs = c.unsignedField(n, "record count");
  const bool streaming = numrecs == (n == 8 ? UINT64_MAX : 0xFFFFFFFFull);
  if (!streaming && numrecs >> (8 * n - 1))
    c.fail("record count is negative (bytes " + HeaderCursor::hex(numrecs, n) + ")");
  if (!streaming && numrecs > c.fileSize())
    c.fail("record count " + str(numrecs) + " exceeds the file's " + str(c.fileSize()) + " bytes");
  const std::vector<Dimension> dims = readDimensions(c);
  skipAttributes(c, "global");
  const std::vector<Variable> vars = readVariables(c, dims);
  checkVariableData(c, dims, vars, numrecs, streaming);
}

const std::uint8_t kHdf5Signature[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};

std::uint64_t littleEndian(const std::uint8_t* p, int bytes) {
  std::uint64_t v = 0;
  for (int i = bytes - 1; i >= 0; --i) v = v << 8 | p[i];
  return v;
}

/// The end of the file that the HDF5 superblock at byte `at` (its signature
/// matched) records: its base address plus its end-of-file address (HDF5
/// File Format Specification, superblock versions 0 to 3).  false for a
/// later version (left to libhdf5), an offset size libhdf5 refuses, or an
/// undefined address; throws when the bytes end inside the superblock.
bool superblockEnd(ByteSource& bytes, std::uint64_t at, const std::string& what,
                   std::uint64_t* end) {
  const std::uint64_t size = bytes.size();
  auto field = [&](std::uint64_t offset, int n) {
    if (at + offset + n > size) throw std::runtime_error(what + " is shorter than its superblock");
    return bytes.bytes(at + offset, static_cast<std::uint64_t>(n));
  };
  const int version = field(8, 1)[0];
  if (version > 3) return false;
  const int offset_bytes = field(version < 2 ? 13 : 9, 1)[0];
  if (offset_bytes != 2 && offset_bytes != 4 && offset_bytes != 8) return false;
  const std::uint64_t base_at = version == 0 ? 24 : version == 1 ? 28 : 12;
  const std::uint64_t eof_at = base_at + 2 * static_cast<std::uint64_t>(offset_bytes);
  const std::uint64_t base = littleEndian(field(base_at, offset_bytes), offset_bytes);
  const std::uint64_t eof = littleEndian(field(eof_at, offset_bytes), offset_bytes);
  const std::uint64_t undefined = offset_bytes == 8 ? UINT64_MAX : (1ull << (8 * offset_bytes)) - 1;
  if (eof == undefined || base == undefined) return false;
  *end = addSaturated(base, eof);
  return true;
}

/// The HDF5 superblock at byte `at`: the file must be as long as the
/// end-of-file address it records.
void checkHdf5(ByteSource& bytes, std::uint64_t at) {
  const std::uint64_t size = bytes.size();
  const std::string what = bytes.name() + ": netCDF-4 (HDF5) file of " + str(size) + " bytes";
  std::uint64_t end = 0;
  if (superblockEnd(bytes, at, what, &end) && end > size)
    throw std::runtime_error(what + " is truncated: its superblock says it ends at byte " +
                             str(end));
}

/// Where the HDF5 signature is (0, 512, 1024, 2048, ...), or size().
std::uint64_t hdf5SignatureAt(ByteSource& bytes) {
  for (std::uint64_t at = 0; at + 8 <= bytes.size(); at = at ? 2 * at : 512)
    if (std::memcmp(bytes.bytes(at, 8), kHdf5Signature, 8) == 0) return at;
  return bytes.size();
}

void checkBytes(ByteSource& bytes) {
  const std::uint8_t* m = bytes.size() >= 4 ? bytes.bytes(0, 4) : nullptr;
  if (m && m[0] == 'C' && m[1] == 'D' && m[2] == 'F' && (m[3] == 1 || m[3] == 2 || m[3] == 5))
    return checkClassic(bytes, m[3]);
  const std::uint64_t at = hdf5SignatureAt(bytes);
  if (at < bytes.size()) return checkHdf5(bytes, at);
  throw std::runtime_error(bytes.name() + ": not a netCDF file: it begins with neither 'CDF' " +
                           "and a classic format version (1, 2 or 5) nor the HDF5 signature of " +
                           "netCDF-4 (" + str(bytes.size()) + " bytes)");
}

/// Closes a file descriptor.
struct FileDescriptor {
  int fd;
  ~FileDescriptor() {
    if (fd >= 0) ::close(fd);
  }
};

}  // namespace

void checkNetcdfHeader(const std::string& name, const std::uint8_t* data, std::size_t size) {
  ByteSource bytes(name, data, size);
  checkBytes(bytes);
}

std::size_t hdf5EndOfFile(const std::uint8_t* data, std::size_t size) {
  ByteSource bytes("image", data, size);
  const std::uint64_t at = hdf5SignatureAt(bytes);
  if (at >= size) return size;
  std::uint64_t end = 0;
  try {
    if (superblockEnd(bytes, at, "image", &end) && end <= size) return static_cast<std::size_t>(end);
  } catch (const std::runtime_error&) {
    // (the image ends inside its superblock: left whole)
  }
  return size;
}

void checkNetcdfFileHeader(const std::string& path) {
  // O_NONBLOCK: a named pipe that no program writes to would keep open() waiting
  const FileDescriptor f{::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC)};
  struct stat st;
  if (f.fd < 0) throw std::runtime_error(path + ": cannot open as netCDF: " + std::strerror(errno));
  if (::fstat(f.fd, &st) != 0 || !S_ISREG(st.st_mode))
    throw std::runtime_error(path + ": cannot open as netCDF: " + notARegularFile(path));
  ByteSource bytes(path, f.fd, static_cast<std::uint64_t>(st.st_size));
  checkBytes(bytes);
}

}  // namespace compasscal
