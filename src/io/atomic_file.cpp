#include "compasscal/io/atomic_file.h"

#include <sys/statvfs.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace compasscal {

std::string temporaryPathFor(const std::string& path) {
  return path + ".tmp." + std::to_string(::getpid());
}

void commitTemporary(const std::string& tmp, const std::string& path) {
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string err = std::strerror(errno);
    std::remove(tmp.c_str());
    throw std::runtime_error("cannot rename " + tmp + " to " + path + ": " + err);
  }
}

void makeFolders(const std::string& path) {
  std::error_code ec;
  std::filesystem::create_directories(path, ec);
  if (ec) throw std::runtime_error("cannot create folder " + path + ": " + ec.message());
}

AtomicTextFile::AtomicTextFile(const std::string& path)
    : path_(path), tmp_(temporaryPathFor(path)) {
  out_.open(tmp_);
  if (!out_) throw std::runtime_error("cannot write " + tmp_ + ": " + std::strerror(errno));
  out_.precision(10);
}

AtomicTextFile::~AtomicTextFile() {
  if (!done_) {
    out_.close();
    std::remove(tmp_.c_str());
  }
}

void AtomicTextFile::commit() {
  out_.flush();
  if (!out_) throw std::runtime_error("error writing " + tmp_ + fullDiskHint(tmp_));
  out_.close();
  if (out_.fail()) throw std::runtime_error("error writing " + tmp_ + fullDiskHint(tmp_));
  commitTemporary(tmp_, path_);
  done_ = true;
}

void writeFileAtomically(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  writeFileAtomically(path, bytes.data(), bytes.size());
}

void writeFileAtomically(const std::string& path, const void* data, std::size_t size) {
  const std::string tmp = temporaryPathFor(path);
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw std::runtime_error(path + ": cannot create " + tmp + ": " + std::strerror(errno));
    f.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
    f.close();
    if (!f) {
      std::remove(tmp.c_str());
      throw std::runtime_error(path + ": write failed" + fullDiskHint(path));
    }
  }
  commitTemporary(tmp, path);
}

std::string fullDiskHint(const std::string& path) {
  std::string folder = std::filesystem::path(path).parent_path().string();
  if (folder.empty()) folder = ".";
  struct statvfs fs;
  if (::statvfs(folder.c_str(), &fs) != 0) return "";
  const double free_bytes = static_cast<double>(fs.f_bavail) * static_cast<double>(fs.f_frsize);
  return free_bytes < 65536 ? " (the file system holding it is full)" : "";
}

namespace {
std::string uniqueSibling(const std::string& folder, const char* tag) {
  std::string t = folder + tag + "XXXXXX";
  if (!::mkdtemp(&t[0]))
    throw std::runtime_error("cannot create folder " + t + ": " + std::strerror(errno));
  return t;
}
}  // namespace

std::string makeStagingFolder(const std::string& folder) {
  const std::filesystem::path parent = std::filesystem::path(folder).parent_path();
  if (!parent.empty()) makeFolders(parent.string());
  return uniqueSibling(folder, ".partial-");
}

void swapFolderIn(const std::string& staging, const std::string& folder) {
  std::error_code ec;
  const bool had_old = std::filesystem::exists(folder, ec);
  std::string old;
  if (had_old) {
    old = uniqueSibling(folder, ".old-");  // an empty folder: rename() may replace it
    if (std::rename(folder.c_str(), old.c_str()) != 0)
      throw std::runtime_error("cannot move the old outputs " + folder + " aside: " +
                               std::strerror(errno));
  }
  if (std::rename(staging.c_str(), folder.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    if (had_old) std::rename(old.c_str(), folder.c_str());
    throw std::runtime_error("cannot move the new outputs " + staging + " to " + folder + ": " + why);
  }
  if (had_old) std::filesystem::remove_all(old, ec);
}

}  // namespace compasscal
