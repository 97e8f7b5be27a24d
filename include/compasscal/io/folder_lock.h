#pragma once
// An exclusive lock on an output folder for a run's duration, so that two
// runs into the same folder at once cannot leave a mix of their files: the
// second is refused at once, before it writes anything.

#include <stdexcept>
#include <string>

namespace compasscal {

/// The lock file's name inside a locked folder.
inline constexpr const char* kFolderLockName = ".compasscal.lock";

/// Thrown when another process holds the folder's lock.
class FolderBusyError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// flock(LOCK_EX | LOCK_NB) on <folder>/.compasscal.lock (the folder and
/// its parents created if absent), held until destruction.  Throws
/// FolderBusyError naming the folder when another run holds it, and
/// std::runtime_error when the file cannot be created.  A folder it
/// created that holds nothing but the lock file at destruction (a run that
/// failed before writing) is removed again.
class FolderLock {
 public:
  explicit FolderLock(const std::string& folder);
  ~FolderLock();
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

 private:
  std::string folder_;
  int fd_ = -1;
  bool created_ = false;
};

/// Hard-link <from>/.compasscal.lock (where present) to <to>/, so that a
/// folder swapped in for `from` keeps the held lock's file: a run starting
/// during or after the swap meets the same lock.  Failure is ignored (the
/// lock is then only as good as before the swap).
void carryFolderLock(const std::string& from, const std::string& to);

}  // namespace compasscal
