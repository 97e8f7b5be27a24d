// compasscal: a small pool of threads over independent tasks.
#pragma once

#include <cstddef>
#include <functional>

namespace compasscal {

/// The number of threads a run uses for `requested` (0: the hardware's
/// concurrency, at least 1).
int resolveThreads(int requested);

/// Run task(i) for every i in [0, count), each exactly once, on up to
/// `threads` threads (0: the hardware's; 1: in the calling thread, in index
/// order).  Tasks must be independent; each writes its own result slot, so
/// results do not depend on the number of threads.  Returns when all are
/// done; if tasks threw, rethrows the exception of the lowest index.
void parallelFor(std::size_t count, int threads, const std::function<void(std::size_t)>& task);

}  // namespace compasscal
