// compasscal: jobs split between this process and forked children (see
// process_split.h).
#include "compasscal/report/process_split.h"

#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <exception>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace compasscal {

namespace {

/// A forked child: its pid and the read end of the pipe its error comes by.
struct Child {
  pid_t pid = -1;
  int error_fd = -1;
};

/// Run the jobs of one process (job i for i = first, first + stride, ...).
void runShare(std::size_t count, std::size_t first, std::size_t stride,
              const std::function<void(std::size_t)>& job) {
  for (std::size_t i = first; i < count; i += stride) job(i);
}

/// In the child: its share, the error (if any) to fd, then _exit (no
/// atexit handlers, no flush of the buffers copied from the parent).
[[noreturn]] void childMain(std::size_t count, std::size_t first, std::size_t stride,
                            const std::function<void(std::size_t)>& job, int fd) {
  std::string error;
  try {
    runShare(count, first, stride, job);
  } catch (const std::exception& e) {
    error = e.what();
    if (error.empty()) error = "a job failed";
  } catch (...) {
    error = "a job failed (an exception that is not std::exception)";
  }
  for (std::size_t at = 0; at < error.size();) {
    const ssize_t n = ::write(fd, error.data() + at, error.size() - at);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    at += static_cast<std::size_t>(n);
  }
  ::close(fd);
  ::_exit(error.empty() ? 0 : 1);
}

/// Fork a child for the share starting at first; pid -1 when it cannot be.
Child forkChild(std::size_t count, std::size_t first, std::size_t stride,
                const std::function<void(std::size_t)>& job) {
  int fds[2];
  if (::pipe(fds) != 0) return {};
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(fds[0]);
    childMain(count, first, stride, job, fds[1]);
  }
  ::close(fds[1]);
  if (pid < 0) {
    ::close(fds[0]);
    return {};
  }
  return {pid, fds[0]};
}

/// Wait for a child; its failure as a message ("" when it succeeded).
std::string waitFor(const Child& c) {
  std::string message;
  char buffer[512];
  for (;;) {
    const ssize_t n = ::read(c.error_fd, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    message.append(buffer, static_cast<std::size_t>(n));
  }
  ::close(c.error_fd);
  int status = 0;
  while (::waitpid(c.pid, &status, 0) < 0) {
    // (SIGCHLD ignored by the program: the child was reaped unseen, and
    // only its message, if any, tells how it ended)
    if (errno == ECHILD) return message;
    if (errno != EINTR) return "the forked worker process " + std::to_string(c.pid) + " was lost";
  }
  if (WIFSIGNALED(status))
    return "a forked worker process ended by signal " + std::to_string(WTERMSIG(status)) + " (" +
           strsignal(WTERMSIG(status)) + ")";
  if (WIFEXITED(status) && WEXITSTATUS(status) != 0 && message.empty())
    return "a forked worker process exited with status " + std::to_string(WEXITSTATUS(status));
  return message;
}

}  // namespace

int threadsOfThisProcess() {
  std::error_code ec;
  int n = 0;
  for (std::filesystem::directory_iterator it("/proc/self/task", ec), end; !ec && it != end;
       it.increment(ec))
    ++n;
  return ec ? 0 : n;
}

void runSplitAcrossProcesses(std::size_t count, int processes,
                             const std::function<void(std::size_t)>& job) {
  if (processes < 1 || processes > 16)
    throw std::invalid_argument("processes must be 1..16, not " + std::to_string(processes));
  const std::size_t wanted = std::min<std::size_t>(static_cast<std::size_t>(processes), count);
  if (wanted <= 1 || threadsOfThisProcess() != 1) return runShare(count, 0, 1, job);
  std::vector<Child> children;  // children[k] runs the jobs i with i % wanted == k + 1
  for (std::size_t p = 1; p < wanted; ++p) {
    const Child c = forkChild(count, p, wanted, job);
    if (c.pid < 0) break;
    children.push_back(c);
  }
  // here: the share of process 0 and of every child that could not be forked
  std::exception_ptr own_error;
  try {
    for (std::size_t i = 0; i < count; ++i)
      if (i % wanted == 0 || i % wanted > children.size()) job(i);
  } catch (...) {
    own_error = std::current_exception();
  }
  std::string first_child_error;
  for (const Child& c : children) {
    const std::string m = waitFor(c);
    if (first_child_error.empty()) first_child_error = m;
  }
  if (own_error) std::rethrow_exception(own_error);
  if (!first_child_error.empty()) throw std::runtime_error(first_child_error);
}

}  // namespace compasscal
