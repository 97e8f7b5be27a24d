#include "compasscal/io/folder_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

#include "compasscal/io/atomic_file.h"

namespace compasscal {

FolderLock::FolderLock(const std::string& folder) : folder_(folder) {
  std::error_code ec;
  created_ = !std::filesystem::exists(folder, ec);
  if (created_) makeFolders(folder);
  const std::string path = folder + "/" + kFolderLockName;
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
  if (fd_ < 0) return;
  if (created_) {  // nothing but the lock file: the run wrote nothing, leave no folder
    std::error_code ec;
    std::size_t entries = 0;
    for (auto it = std::filesystem::directory_iterator(folder_, ec);
         !ec && it != std::filesystem::directory_iterator(); it.increment(ec))
      ++entries;
    if (!ec && entries == 1) {
      std::filesystem::remove(folder_ + "/" + kFolderLockName, ec);
      std::filesystem::remove(folder_, ec);
    }
  }
  ::close(fd_);  // releases the lock
}

void carryFolderLock(const std::string& from, const std::string& to) {
  const std::string lock = from + "/" + kFolderLockName;
  if (::access(lock.c_str(), F_OK) == 0) ::link(lock.c_str(), (to + "/" + kFolderLockName).c_str());
}

}  // namespace compasscal
