#include "compasscal/io/mat5_structure.h"

#include <zlib.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <stdexcept>
#include <vector>

#include "compasscal/core/printable_text.h"

namespace compasscal {

namespace {

// Data types of a Level 5 element tag (MAT-File Format, table 1-1).
enum : std::uint32_t {
  miINT8 = 1, miUINT8 = 2, miINT16 = 3, miUINT16 = 4, miINT32 = 5, miUINT32 = 6,
  miSINGLE = 7, miDOUBLE = 9, miINT64 = 12, miUINT64 = 13, miMATRIX = 14,
  miCOMPRESSED = 15, miUTF8 = 16, miUTF16 = 17, miUTF32 = 18
};

// Array classes of the array flags (table 1-3).
enum : std::uint32_t {
  mxCELL = 1, mxSTRUCT = 2, mxOBJECT = 3, mxCHAR = 4, mxSPARSE = 5, mxDOUBLE = 6, mxUINT64 = 15
};

constexpr int kMaxDepth = 32;
constexpr std::size_t kMaxFieldNameLength = 1024;  // MATLAB writes 32 or 64

/// Bytes per value of a numeric or character data type; 0 for the others.
std::size_t valueBytes(std::uint32_t type) {
  switch (type) {
    case miINT8: case miUINT8: case miUTF8: return 1;
    case miINT16: case miUINT16: case miUTF16: return 2;
    case miINT32: case miUINT32: case miSINGLE: case miUTF32: return 4;
    case miDOUBLE: case miINT64: case miUINT64: return 8;
    default: return 0;
  }
}

/// An element's tag within its region: its type, byte count, where its
/// data begin and where the next element begins (all region offsets).
struct Tag {
  std::uint32_t type = 0;
  std::size_t nbytes = 0, data = 0, next = 0;
};

/// The walk over one file's elements.
class Walker {
 public:
  Walker(const std::string& label, bool swap) : label_(label), swap_(swap) {}

  /// Bytes [off, off + n) of the file into out (the range lies inside it).
  using ByteReader = std::function<void(std::size_t off, std::size_t n, std::uint8_t* out)>;
  /// The top-level elements from byte 128 of the file's size bytes.
  void file(std::size_t size, const ByteReader& read) const;

 private:
  std::uint32_t u32(const std::uint8_t* b) const {
    return swap_ ? (std::uint32_t{b[0]} << 24 | std::uint32_t{b[1]} << 16 |
                    std::uint32_t{b[2]} << 8 | b[3])
                 : (std::uint32_t{b[3]} << 24 | std::uint32_t{b[2]} << 16 |
                    std::uint32_t{b[1]} << 8 | b[0]);
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error(label_ + ": " + what);
  }
  [[noreturn]] void malformed(const std::string& where, const std::string& what) const {
    fail("malformed MAT file: " + where + ": " + what);
  }
  /// The tag at off of the region [d, d + n) (a sub-element of `where`).
  Tag tagAt(const std::uint8_t* d, std::size_t n, std::size_t off, const std::string& where) const;
  /// A sub-element of the given data type (any numeric one: type 0).
  Tag subElement(const std::uint8_t* d, std::size_t n, std::size_t off, std::uint32_t type,
                 const char* what, const std::string& where) const;
  /// An array's data [d, d + n): flags, dimensions, name, then its class's parts.
  void matrix(const std::uint8_t* d, std::size_t n, std::string where, int depth) const;
  std::size_t values(const std::uint8_t* d, const Tag& dims, const std::string& where) const;
  void numericParts(const std::uint8_t* d, std::size_t n, std::size_t off, std::size_t values,
                    bool complex, const std::string& where) const;
  void charPart(const std::uint8_t* d, std::size_t n, std::size_t off, std::size_t values,
                const std::string& where) const;
  void structParts(const std::uint8_t* d, std::size_t n, std::size_t off, std::size_t values,
                   bool object, const std::string& where, int depth) const;
  void cellParts(const std::uint8_t* d, std::size_t n, std::size_t off, std::size_t values,
                 const std::string& where, int depth) const;
  void sparseParts(const std::uint8_t* d, std::size_t n, std::size_t off, std::size_t columns,
                   std::size_t nzmax, bool complex, const std::string& where) const;
  /// One array element (tag miMATRIX) at off of a struct's or cell's data.
  std::size_t arrayAt(const std::uint8_t* d, std::size_t n, std::size_t off,
                      const std::string& where, int depth) const;
  /// A compressed element's data: inflated whole, then its elements.
  void compressed(const std::uint8_t* d, std::size_t n, const std::string& where) const;

  const std::string& label_;
  bool swap_;
};

Tag Walker::tagAt(const std::uint8_t* d, std::size_t n, std::size_t off,
                  const std::string& where) const {
  if (off > n || n - off < 8)
    fail("truncated MAT file: " + where + ": a sub-element's tag needs 8 bytes, " +
         std::to_string(off > n ? 0 : n - off) + " are left");
  Tag t;
  const std::uint32_t word = u32(d + off);
  if (word >> 16) {  // small data element: byte count and type in one word, data in the next 4
    t.type = word & 0xFFFFu;
    t.nbytes = word >> 16;
    if (t.nbytes > 4)
      malformed(where, "a small data element of " + std::to_string(t.nbytes) + " bytes (at most 4)");
    t.data = off + 4;
    t.next = off + 8;
    return t;
  }
  t.type = word;
  t.nbytes = u32(d + off + 4);
  t.data = off + 8;
  if (t.nbytes > n - t.data)
    fail("truncated MAT file: " + where + ": a sub-element of " + std::to_string(t.nbytes) +
         " bytes runs past its array's " + std::to_string(n - t.data) + " remaining bytes");
  const std::size_t padded = t.data + (t.nbytes + 7) / 8 * 8;
  t.next = padded < n ? padded : n;
  return t;
}

Tag Walker::subElement(const std::uint8_t* d, std::size_t n, std::size_t off, std::uint32_t type,
                       const char* what, const std::string& where) const {
  const Tag t = tagAt(d, n, off, where);
  const bool ok = type == 0 ? valueBytes(t.type) > 0 && t.type != miUTF8 &&
                                  t.type != miUTF16 && t.type != miUTF32
                            : t.type == type;
  if (!ok)
    malformed(where, std::string("its ") + what + " has data type " + std::to_string(t.type) +
                         (type == 0 ? " (not numeric)" : " (expected " + std::to_string(type) + ")"));
  return t;
}

std::size_t Walker::values(const std::uint8_t* d, const Tag& dims, const std::string& where) const {
  if (dims.nbytes % 4 != 0 || dims.nbytes < 8)
    malformed(where, "its dimensions take " + std::to_string(dims.nbytes) +
                         " bytes (4 per dimension, at least 2 dimensions)");
  std::size_t count = 1;
  std::string shape;
  for (std::size_t k = 0; k < dims.nbytes / 4; ++k) {
    const auto dim = static_cast<std::int32_t>(u32(d + dims.data + 4 * k));
    shape += (k ? " x " : "") + std::to_string(dim);
    if (dim < 0) malformed(where, "a negative dimension (" + shape + ")");
    if (dim > 0 && count > kMat5MaxValues / static_cast<std::size_t>(dim))
      malformed(where, "its dimensions (" + shape + " ...) give more than 2^28 values");
    count *= static_cast<std::size_t>(dim);
  }
  return count;
}

void Walker::matrix(const std::uint8_t* d, std::size_t n, std::string where, int depth) const {
  if (n == 0) return;  // an empty array (MATLAB writes empty struct fields so)
  if (depth > kMaxDepth) malformed(where, "arrays nested more than 32 deep");
  const Tag flags = subElement(d, n, 0, miUINT32, "array flags", where);
  if (flags.nbytes != 8) malformed(where, "its array flags take " + std::to_string(flags.nbytes) + " bytes, not 8");
  const std::uint32_t cls = u32(d + flags.data) & 0xFFu;
  const bool complex = (u32(d + flags.data) & 0x0800u) != 0;
  const std::size_t nzmax = u32(d + flags.data + 4);
  const Tag dims = subElement(d, n, flags.next, miINT32, "dimensions", where);
  const std::size_t count = values(d, dims, where);
  const Tag name = subElement(d, n, dims.next, miINT8, "name", where);
  if (depth == 0 && name.nbytes > 0)
    where += ", variable '" + printableExcerpt(std::string(reinterpret_cast<const char*>(d + name.data), name.nbytes), 64) + "'";
  if (cls >= mxDOUBLE && cls <= mxUINT64) return numericParts(d, n, name.next, count, complex, where);
  switch (cls) {
    case mxCHAR: return charPart(d, n, name.next, count, where);
    case mxSTRUCT: return structParts(d, n, name.next, count, false, where, depth);
    case mxOBJECT: return structParts(d, n, name.next, count, true, where, depth);
    case mxCELL: return cellParts(d, n, name.next, count, where, depth);
    case mxSPARSE: {
      const std::size_t columns = static_cast<std::uint32_t>(u32(d + dims.data + 4));
      if (nzmax > kMat5MaxValues) malformed(where, "a sparse array's nzmax above 2^28");
      return sparseParts(d, n, name.next, columns, nzmax, complex, where);
    }
    default:
      malformed(where, "MATLAB class " + std::to_string(cls) +
                           " is not read here (numeric, logical, char, struct, object, cell or sparse)");
  }
}

void Walker::numericParts(const std::uint8_t* d, std::size_t n, std::size_t off, std::size_t count,
                          bool complex, const std::string& where) const {
  if (off >= n && count == 0) return;  // an empty array without its (empty) data
  for (const char* part : {"real part", "imaginary part"}) {
    if (part[0] == 'i' && !complex) break;
    const Tag t = subElement(d, n, off, 0, part, where);
    const std::size_t need = count * valueBytes(t.type);
    if (t.nbytes != need)
      malformed(where, std::string("its ") + part + " holds " + std::to_string(t.nbytes) +
                           " bytes, its " + std::to_string(count) + " values of data type " +
                           std::to_string(t.type) + " need " + std::to_string(need));
    off = t.next;
  }
}

void Walker::charPart(const std::uint8_t* d, std::size_t n, std::size_t off, std::size_t count,
                      const std::string& where) const {
  if (off >= n && count == 0) return;
  const Tag t = tagAt(d, n, off, where);
  const std::size_t w = valueBytes(t.type);
  if (w == 0 || t.type == miSINGLE || t.type == miDOUBLE || t.type == miINT64 || t.type == miUINT64)
    malformed(where, "its characters have data type " + std::to_string(t.type));
  const bool ok = t.type == miUTF8 ? t.nbytes >= count && t.nbytes <= 4 * count : t.nbytes == count * w;
  if (!ok)
    malformed(where, "its characters take " + std::to_string(t.nbytes) + " bytes for " +
                         std::to_string(count) + " characters of data type " + std::to_string(t.type));
}

std::size_t Walker::arrayAt(const std::uint8_t* d, std::size_t n, std::size_t off,
                            const std::string& where, int depth) const {
  const Tag t = tagAt(d, n, off, where);
  if (t.type != miMATRIX) malformed(where, "an element of data type " + std::to_string(t.type) + ", not an array");
  matrix(d + t.data, t.nbytes, where, depth + 1);
  return t.next;
}

void Walker::structParts(const std::uint8_t* d, std::size_t n, std::size_t off, std::size_t count,
                         bool object, const std::string& where, int depth) const {
  if (object) off = subElement(d, n, off, miINT8, "class name", where).next;
  const Tag len = subElement(d, n, off, miINT32, "field name length", where);
  if (len.nbytes != 4) malformed(where, "its field name length takes " + std::to_string(len.nbytes) + " bytes, not 4");
  const std::size_t L = u32(d + len.data);
  if (L < 1 || L > kMaxFieldNameLength)
    malformed(where, "a field name length of " + std::to_string(L) + " (1 to 1024)");
  const Tag names = subElement(d, n, len.next, miINT8, "field names", where);
  if (names.nbytes % L != 0)
    malformed(where, "its field names take " + std::to_string(names.nbytes) +
                         " bytes, not a multiple of their length " + std::to_string(L));
  const std::size_t fields = names.nbytes / L;
  // every field of every element is an array element of at least its 8-byte tag
  if (fields > 0 && count > (n - names.next) / 8 / fields)
    fail("truncated MAT file: " + where + ": " + std::to_string(count) + " x " +
         std::to_string(fields) + " fields cannot fit in its " + std::to_string(n - names.next) + " bytes");
  off = names.next;
  for (std::size_t e = 0; e < count; ++e)
    for (std::size_t f = 0; f < fields; ++f) {
      const char* p = reinterpret_cast<const char*>(d + names.data + f * L);
      const std::string field = printableExcerpt(std::string(p, strnlen(p, L)), 64);
      off = arrayAt(d, n, off, where + ", field '" + field + "'" + (count > 1 ? " of element " + std::to_string(e + 1) : ""), depth);
    }
}

void Walker::cellParts(const std::uint8_t* d, std::size_t n, std::size_t off, std::size_t count,
                       const std::string& where, int depth) const {
  if (count > (n - off) / 8)
    fail("truncated MAT file: " + where + ": " + std::to_string(count) + " cells cannot fit in its " +
         std::to_string(n - off) + " bytes");
  for (std::size_t e = 0; e < count; ++e) off = arrayAt(d, n, off, where + ", cell " + std::to_string(e + 1), depth);
}

void Walker::sparseParts(const std::uint8_t* d, std::size_t n, std::size_t off, std::size_t columns,
                         std::size_t nzmax, bool complex, const std::string& where) const {
  const Tag ir = tagAt(d, n, off, where);
  const Tag jc = tagAt(d, n, ir.next, where);
  if (valueBytes(ir.type) != 4 || valueBytes(jc.type) != 4 || ir.nbytes / 4 > nzmax ||
      jc.nbytes != 4 * (columns + 1))
    malformed(where, "a sparse array's row and column indices (" + std::to_string(ir.nbytes) + " and " +
                         std::to_string(jc.nbytes) + " bytes) do not fit its nzmax " + std::to_string(nzmax) +
                         " and " + std::to_string(columns) + " columns");
  off = jc.next;
  for (const char* part : {"real part", "imaginary part"}) {
    if (part[0] == 'i' && !complex) break;
    const Tag t = subElement(d, n, off, 0, part, where);
    if (t.nbytes / valueBytes(t.type) > nzmax || t.nbytes % valueBytes(t.type) != 0)
      malformed(where, std::string("a sparse array's ") + part + " of " + std::to_string(t.nbytes) +
                           " bytes beyond its nzmax " + std::to_string(nzmax));
    off = t.next;
  }
}

/// Inflate a zlib stream whole: false unless it ends exactly at the end of
/// its n bytes with the right checksum and inflates to at most `cap` bytes.
bool inflateWhole(const std::uint8_t* d, std::size_t n, std::size_t cap, std::vector<std::uint8_t>* out) {
  z_stream z;
  std::memset(&z, 0, sizeof z);
  if (inflateInit(&z) != Z_OK) return false;
  out->clear();
  std::vector<std::uint8_t> buf(1 << 16);
  std::size_t left = n;
  const std::uint8_t* in = d;
  int rc = Z_OK;
  while (rc == Z_OK) {
    if (z.avail_in == 0) {
      if (left == 0) break;  // the input used up before the stream ended
      const std::size_t chunk = left < (1u << 30) ? left : (1u << 30);
      z.next_in = const_cast<Bytef*>(in);
      z.avail_in = static_cast<uInt>(chunk);
      in += chunk;
      left -= chunk;
    }
    z.next_out = buf.data();
    z.avail_out = static_cast<uInt>(buf.size());
    rc = inflate(&z, Z_NO_FLUSH);
    out->insert(out->end(), buf.data(), buf.data() + (buf.size() - z.avail_out));
    if (out->size() > cap) break;
    if (rc == Z_BUF_ERROR && z.avail_in == 0 && left > 0) rc = Z_OK;
  }
  const bool ok = rc == Z_STREAM_END && z.avail_in == 0 && left == 0 && out->size() <= cap;
  inflateEnd(&z);
  return ok;
}

void Walker::compressed(const std::uint8_t* d, std::size_t n, const std::string& where) const {
  std::vector<std::uint8_t> plain;
  if (!inflateWhole(d, n, kMat5MaxInflatedBytes, &plain))
    fail("corrupt MAT file: the compressed data of " + where +
         " does not inflate cleanly (zlib error or checksum mismatch, or more than 2^31 bytes)");
  for (std::size_t off = 0; off < plain.size();) {
    const Tag t = tagAt(plain.data(), plain.size(), off, where + " (inflated)");
    if (t.type == miMATRIX) matrix(plain.data() + t.data, t.nbytes, where, 0);
    off = t.next;
  }
}

void Walker::file(std::size_t size, const ByteReader& read) const {
  std::vector<std::uint8_t> buf;
  std::size_t off = 128;
  for (int index = 0; off < size; ++index) {
    const std::string where = "element " + std::to_string(index) + " at offset " + std::to_string(off);
    if (size - off < 8)
      fail("truncated MAT file: " + std::to_string(size - off) + " stray bytes at offset " +
           std::to_string(off) + " (element " + std::to_string(index) + ")");
    std::uint8_t tag[8];
    read(off, 8, tag);
    const std::uint32_t type = u32(tag);
    std::size_t nbytes = 0, next = off + 8;
    if (!(type >> 16)) {
      nbytes = u32(tag + 4);
      next = off + 8 + nbytes + (type == miCOMPRESSED ? 0 : (8 - nbytes % 8) % 8);
    }
    if (next > size)
      fail("truncated MAT file: element " + std::to_string(index) + " at offset " + std::to_string(off) +
           " needs " + std::to_string(next - off) + " bytes, the file has " + std::to_string(size - off) +
           " left");
    if (type == miMATRIX || type == miCOMPRESSED) {
      // one element at a time: at most its own size in memory
      buf.resize(nbytes);
      if (nbytes > 0) read(off + 8, nbytes, buf.data());
      if (type == miMATRIX) matrix(buf.data(), nbytes, where, 0);
      else compressed(buf.data(), nbytes, where);
    }
    off = next;
  }
}

}  // namespace

namespace {

/// The 128-byte header: whether the file's bytes are swapped; false for a
/// v7.3 file (left to matio).  Throws for anything but Level 5 or v7.3.
bool level5Header(const std::uint8_t* h, std::size_t size, const std::string& label, bool* swap) {
  if (size >= 128 && h[126] == 'I' && h[127] == 'M') *swap = false;
  else if (size >= 128 && h[126] == 'M' && h[127] == 'I') *swap = true;
  else
    throw std::runtime_error(label + ": cannot open as a MATLAB file: no Level 5 header (128 bytes "
                                     "ending in the endian indicator 'IM' or 'MI'); MAT v4 files are "
                                     "not read");
  const unsigned version = *swap ? (h[124] << 8 | h[125]) : (h[125] << 8 | h[124]);
  if (version == 0x0200) return false;  // v7.3: HDF5, left to matio
  if (version != 0x0100) {
    char v[8];
    std::snprintf(v, sizeof v, "0x%04X", version);
    throw std::runtime_error(label + ": cannot open as a MATLAB file: unknown MAT version " + v +
                             " in its header (Level 5 is 0x0100, v7.3 0x0200)");
  }
  return true;
}

}  // namespace

void checkMat5File(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return;  // matio reports it
  const std::streamoff end = in.tellg();
  if (end < 0) return;
  const auto size = static_cast<std::size_t>(end);
  std::uint8_t header[128] = {};
  in.seekg(0);
  if (size >= 128 && !in.read(reinterpret_cast<char*>(header), 128)) return;  // matio reports it
  bool swap = false;
  if (!level5Header(header, size, path, &swap)) return;
  Walker(path, swap).file(size, [&](std::size_t off, std::size_t n, std::uint8_t* out) {
    in.clear();
    in.seekg(static_cast<std::streamoff>(off));
    if (!in.read(reinterpret_cast<char*>(out), static_cast<std::streamsize>(n)))
      throw std::runtime_error(path + ": cannot read " + std::to_string(n) + " bytes at offset " +
                               std::to_string(off));
  });
}

}  // namespace compasscal
