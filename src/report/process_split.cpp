// compasscal: jobs split between this process and forked children (see
// process_split.h).
#include "compasscal/report/process_split.h"

#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdint>
#include <cstring>
#include <exception>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace compasscal {

namespace {

/// A forked child: its pid and the read end of the pipe it writes to.
struct Child {
  pid_t pid = -1;
  int fd = -1;
};

/// What a child wrote to its pipe, and how it ended: failure "" when it
/// exited with status 0.
struct ChildEnd {
  std::string bytes;
  std::string failure;
};

void writeAll(int fd, const std::string& s) {
  for (std::size_t at = 0; at < s.size();) {
    const ssize_t n = ::write(fd, s.data() + at, s.size() - at);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;
    at += static_cast<std::size_t>(n);
  }
}

/// Fork a child that runs body(fd), fd the write end of a pipe to this
/// process, and _exits with its status (no atexit handlers, no flush of the
/// buffers copied from this process); pid -1 when it cannot be forked.
Child forkChild(const std::function<int(int fd)>& body) {
  int fds[2];
  if (::pipe(fds) != 0) return {};
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(fds[0]);
    int status = 1;
    try {
      status = body(fds[1]);
    } catch (...) {
    }
    ::close(fds[1]);
    ::_exit(status);
  }
  ::close(fds[1]);
  if (pid < 0) {
    ::close(fds[0]);
    return {};
  }
  return {pid, fds[0]};
}

/// Read a child's pipe to its end, then wait for it.
ChildEnd waitFor(const Child& c) {
  ChildEnd end;
  char buffer[4096];
  for (;;) {
    const ssize_t n = ::read(c.fd, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    end.bytes.append(buffer, static_cast<std::size_t>(n));
  }
  ::close(c.fd);
  int status = 0;
  while (::waitpid(c.pid, &status, 0) < 0) {
    // (SIGCHLD ignored by the program: the child was reaped unseen, and
    // only what it wrote tells how it ended)
    if (errno == ECHILD) return end;
    if (errno != EINTR) {
      end.failure = "the forked worker process " + std::to_string(c.pid) + " was lost";
      return end;
    }
  }
  if (WIFSIGNALED(status))
    end.failure = "a forked worker process ended by signal " + std::to_string(WTERMSIG(status)) +
                  " (" + strsignal(WTERMSIG(status)) + ")";
  else if (WIFEXITED(status) && WEXITSTATUS(status) != 0)
    end.failure = "a forked worker process exited with status " +
                  std::to_string(WEXITSTATUS(status));
  return end;
}

/// The number of processes to use, 1 when the jobs stay here (one job or
/// process, or other threads in this one).
std::size_t processesFor(std::size_t count, int processes) {
  if (processes < 1 || processes > 16)
    throw std::invalid_argument("processes must be 1..16, not " + std::to_string(processes));
  const std::size_t wanted = std::min<std::size_t>(static_cast<std::size_t>(processes), count);
  return wanted <= 1 || threadsOfThisProcess() != 1 ? 1 : wanted;
}

/// Fork the children for processes 1 .. wanted - 1, each running body(p,
/// fd); fewer when a fork fails (their shares then stay here).
std::vector<Child> forkChildren(std::size_t wanted,
                                const std::function<int(std::size_t p, int fd)>& body) {
  std::vector<Child> children;  // children[k] is process k + 1
  for (std::size_t p = 1; p < wanted; ++p) {
    const Child c = forkChild([&, p](int fd) { return body(p, fd); });
    if (c.pid < 0) break;
    children.push_back(c);
  }
  return children;
}

/// Is job i this process's, with `forked` children of `wanted` processes?
bool runsHere(std::size_t i, std::size_t wanted, std::size_t forked) {
  return i % wanted == 0 || i % wanted > forked;
}

/// One job's result through a child's pipe: index, kind (0 result, 1
/// error), length, text.
void putRecord(int fd, std::uint64_t index, char kind, const std::string& text) {
  std::string r(17, '\0');
  const std::uint64_t n = text.size();
  std::memcpy(&r[0], &index, 8);
  r[8] = kind;
  std::memcpy(&r[9], &n, 8);
  writeAll(fd, r + text);
}

/// The records of a child's pipe into results / errors (unknown indices and
/// a torn last record ignored); which jobs it reported.
std::vector<std::size_t> takeRecords(const std::string& bytes, std::vector<std::string>* results,
                                     std::vector<std::string>* errors) {
  std::vector<std::size_t> seen;
  for (std::size_t at = 0; at + 17 <= bytes.size();) {
    std::uint64_t index = 0, n = 0;
    std::memcpy(&index, &bytes[at], 8);
    std::memcpy(&n, &bytes[at + 9], 8);
    if (n > bytes.size() - at - 17) break;
    if (index < results->size()) {
      ((bytes[at + 8] == 0) ? (*results)[index] : (*errors)[index]) = bytes.substr(at + 17, n);
      seen.push_back(index);
    }
    at += 17 + n;
  }
  return seen;
}

/// Run f; the message of what it threw ("" when it returned).
std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return *e.what() ? e.what() : "a job failed";
  } catch (...) {
    return "a job failed (an exception that is not std::exception)";
  }
  return "";
}

/// job(i) here, its exception's message into *error.
std::string resultOf(const std::function<std::string(std::size_t)>& job, std::size_t i,
                     std::string* error) {
  std::string r;
  *error = errorOf([&] { r = job(i); });
  return r;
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
  const std::size_t wanted = processesFor(count, processes);
  const std::vector<Child> children = forkChildren(wanted, [&](std::size_t p, int fd) {
    const std::string error = errorOf([&] {
      for (std::size_t i = p; i < count; i += wanted) job(i);
    });
    writeAll(fd, error);
    return error.empty() ? 0 : 1;
  });
  std::exception_ptr own_error;
  try {
    for (std::size_t i = 0; i < count; ++i)
      if (runsHere(i, wanted, children.size())) job(i);
  } catch (...) {
    own_error = std::current_exception();
  }
  std::string first_child_error;
  for (const Child& c : children) {
    const ChildEnd e = waitFor(c);
    const std::string m = !e.bytes.empty() ? e.bytes : e.failure;
    if (first_child_error.empty()) first_child_error = m;
  }
  if (own_error) std::rethrow_exception(own_error);
  if (!first_child_error.empty()) throw std::runtime_error(first_child_error);
}

std::vector<std::string> collectAcrossProcesses(std::size_t count, int processes,
                                                const std::function<std::string(std::size_t)>& job,
                                                std::vector<std::string>* errors) {
  std::vector<std::string> results(count);
  errors->assign(count, "");
  const std::size_t wanted = processesFor(count, processes);
  const std::vector<Child> children = forkChildren(wanted, [&](std::size_t p, int fd) {
    for (std::size_t i = p; i < count; i += wanted) {
      std::string error;
      const std::string r = resultOf(job, i, &error);
      putRecord(fd, i, error.empty() ? 0 : 1, error.empty() ? r : error);
    }
    return 0;
  });
  for (std::size_t i = 0; i < count; ++i)
    if (runsHere(i, wanted, children.size())) results[i] = resultOf(job, i, &(*errors)[i]);
  for (std::size_t k = 0; k < children.size(); ++k) {
    const ChildEnd e = waitFor(children[k]);
    const std::vector<std::size_t> seen = takeRecords(e.bytes, &results, errors);
    for (std::size_t i = k + 1; i < count; i += wanted)
      if (std::find(seen.begin(), seen.end(), i) == seen.end())
        (*errors)[i] = e.failure.empty() ? "a forked worker process gave no result" : e.failure;
  }
  return results;
}

}  // namespace compasscal
