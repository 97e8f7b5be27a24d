#include "compasscal/io/folder_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

#include "compasscal/io/atomic_file.h"

namespace compasscal {

std::string folderLockPath(const std::string& folder) {
  std::filesystem::path p = std::filesystem::absolute(folder).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();  // (a trailing separator)
  return (p.parent_path() / ("." + p.filename().string() + kFolderLockSuffix)).string();
}

FolderLock::FolderLock(const std::string& folder) {
  const std::string path = folderLockPath(folder);
  makeFolders(std::filesystem::path(path).parent_path().string());
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0)
    throw std::runtime_error(folder + ": cannot create the lock file " + path + ": " +
                             std::strerror(errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    ::close(fd_);
    fd_ = -1;
    if (err == EWOULDBLOCK)
      throw FolderBusyError(folder + ": another compasscal run is writing into this folder (it "
                            "holds " + path + "); wait for it to end or give another --out");
    throw std::runtime_error(folder + ": cannot lock " + path + ": " + std::strerror(err));
  }
}

FolderLock::~FolderLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the lock; the file stays (see folder_lock.h)
}

}  // namespace compasscal
