// compasscal: write outputs to a temporary name and rename, so that nothing
// already written is lost when a run fails half-way.
#pragma once

#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

namespace compasscal {

/// A text file written to PATH.tmp.PID and renamed to PATH by commit().
/// Destroyed without commit(): the temporary file is removed, PATH untouched.
class AtomicTextFile {
 public:
  /// Throws std::runtime_error naming the path when it cannot be created.
  explicit AtomicTextFile(const std::string& path);
  ~AtomicTextFile();
  AtomicTextFile(const AtomicTextFile&) = delete;
  AtomicTextFile& operator=(const AtomicTextFile&) = delete;
  std::ofstream& out() { return out_; }
  /// Flush, close and rename; throws std::runtime_error on failure.
  void commit();

 private:
  std::string path_, tmp_;
  std::ofstream out_;
  bool done_ = false;
};

/// Write bytes to path by way of a temporary file beside it (removed on a
/// failure, path untouched); throws std::runtime_error naming path.
void writeFileAtomically(const std::string& path, const std::vector<std::uint8_t>& bytes);
/// The same for size bytes at data.
void writeFileAtomically(const std::string& path, const void* data, std::size_t size);

/// Temporary name for a binary output (e.g. netCDF) beside path.
std::string temporaryPathFor(const std::string& path);
/// Rename tmp to path; throws std::runtime_error naming both on failure.
void commitTemporary(const std::string& tmp, const std::string& path);
/// " (the file system holding it is full)" where the folder of path has
/// less than 64 kB free for us (statvfs), else "": the likely cause a
/// library's own message on a failed write does not give (netCDF said
/// "Permission denied", PLplot nothing at all, on a full disk).
std::string fullDiskHint(const std::string& path);
/// Create a folder and its parents; throws std::runtime_error.
void makeFolders(const std::string& path);

/// A new empty folder beside `folder` (its parents created), named
/// "<folder>.partial-XXXXXX", to write a set of outputs into before
/// swapFolderIn.  Throws std::runtime_error.
std::string makeStagingFolder(const std::string& folder);
/// Put the staging folder in the place of `folder` (which need not exist):
/// the old folder is renamed aside, the staging folder renamed into place,
/// then the old one removed, so that `folder` holds either the old set or
/// the new one, never a mix.  Throws std::runtime_error (the old folder
/// restored) when a rename fails.
void swapFolderIn(const std::string& staging, const std::string& folder);

}  // namespace compasscal
