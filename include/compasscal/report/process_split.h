// compasscal: work split between this process and forked children, for a
// library whose state is global and not thread-safe (PLplot draws the
// figures): the figures of a run drawn on both cores (docs/design.md §9).
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace compasscal {

/// Run job(i) for every i in [0, count).  With processes >= 2 (POSIX
/// fork), job i runs in process i % processes, process 0 being the caller;
/// the children share nothing with the caller but the files they write.
/// Every process is waited for before this returns or throws.  A failure
/// is thrown here: the caller's own exception first (as thrown), else the
/// first child's message as std::runtime_error (or the signal or exit
/// status that ended it).  Every job runs here, in order, when processes <= 1,
/// when this process has other threads (a child would have only this
/// one), or when a child cannot be forked.  processes: 1..16, else
/// std::invalid_argument.
void runSplitAcrossProcesses(std::size_t count, int processes,
                             const std::function<void(std::size_t)>& job);

/// Run job(i) for every i in [0, count), split as runSplitAcrossProcesses
/// splits them, and return each job's text in index order: every job runs,
/// whatever the others do.  A job that throws leaves "" there and its
/// exception's message in (*errors)[i] (errors resized to count, "" for the
/// jobs that returned); so does a job whose child ended before giving its
/// result (the signal or status that ended it).  processes: 1..16, else
/// std::invalid_argument.
std::vector<std::string> collectAcrossProcesses(std::size_t count, int processes,
                                                const std::function<std::string(std::size_t)>& job,
                                                std::vector<std::string>* errors);

/// Threads of this process (Linux /proc/self/task); 0 when unknown.
int threadsOfThisProcess();

}  // namespace compasscal
