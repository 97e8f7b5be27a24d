#pragma once
// An exclusive lock on an output folder for a run's duration, so that two
// runs into the same folder at once cannot leave a mix of their files: the
// second is refused at once, before it writes anything.

#include <stdexcept>
#include <string>

namespace compasscal {

/// The lock file of folder DIR/NAME is DIR/.NAME.compasscal.lock, beside
/// the folder, not in it: a run swaps its finished outputs in for the
/// folder (rename), and a lock inside would be away for that moment.  It is
/// never removed (a removed lock file lets a later run lock a new one while
/// another still holds the old).
inline constexpr const char* kFolderLockSuffix = ".compasscal.lock";
std::string folderLockPath(const std::string& folder);

/// Thrown when another process holds the folder's lock.
class FolderBusyError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// flock(LOCK_EX | LOCK_NB) on folderLockPath(folder) (its parents created
/// if absent; the folder itself is not), held until destruction.  Throws
/// FolderBusyError naming the folder when another run holds it, and
/// std::runtime_error when the file cannot be created.
class FolderLock {
 public:
  explicit FolderLock(const std::string& folder);
  ~FolderLock();
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace compasscal
