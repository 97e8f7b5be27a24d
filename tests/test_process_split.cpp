// runSplitAcrossProcesses: every job once, in the process its index names;
// a child's failure said here after every process has finished; the jobs
// kept in this process when it has other threads.  The children share no
// memory with the test, so each job leaves a file naming the process it
// ran in.
#include <gtest/gtest.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <future>
#include <stdexcept>
#include <string>
#include <thread>

#include "compasscal/report/process_split.h"
#include "fixtures.h"

using namespace compasscal;

namespace {

/// The job that leaves dir/job_I holding the pid it ran in.
std::function<void(std::size_t)> markingJob(const std::string& dir) {
  return [dir](std::size_t i) { std::ofstream(dir + "/job_" + std::to_string(i)) << ::getpid(); };
}

/// The pid job i ran in; -1 when it did not run.
long pidOfJob(const std::string& dir, std::size_t i) {
  std::ifstream in(dir + "/job_" + std::to_string(i));
  long pid = -1;
  in >> pid;
  return in ? pid : -1;
}

}  // namespace

TEST(ProcessSplit, EveryJobRunsOnceInTheProcessItsIndexNames) {
  const std::string dir = compasscal_test::tempFolder("split_once");
  runSplitAcrossProcesses(7, 2, markingJob(dir));
  const long here = ::getpid();
  const long child = pidOfJob(dir, 1);
  EXPECT_NE(child, here);
  EXPECT_GT(child, 0);
  for (std::size_t i = 0; i < 7; ++i) EXPECT_EQ(pidOfJob(dir, i), i % 2 == 0 ? here : child) << i;
}

TEST(ProcessSplit, ThreeProcessesEachTakeEveryThirdJob) {
  const std::string dir = compasscal_test::tempFolder("split_three");
  runSplitAcrossProcesses(8, 3, markingJob(dir));
  const long pid[3] = {pidOfJob(dir, 0), pidOfJob(dir, 1), pidOfJob(dir, 2)};
  EXPECT_EQ(pid[0], ::getpid());
  EXPECT_NE(pid[1], pid[2]);
  for (std::size_t i = 0; i < 8; ++i) EXPECT_EQ(pidOfJob(dir, i), pid[i % 3]) << i;
}

TEST(ProcessSplit, AChildsFailureIsThrownHereAfterTheOtherJobs) {
  const std::string dir = compasscal_test::tempFolder("split_child_throws");
  const auto mark = markingJob(dir);
  std::string message = "(no error)";
  try {
    runSplitAcrossProcesses(6, 2, [&](std::size_t i) {
      if (i == 3) throw std::runtime_error("figures/x.png: job 3 failed");
      mark(i);
    });
  } catch (const std::runtime_error& e) {
    message = e.what();
  }
  EXPECT_EQ(message, "figures/x.png: job 3 failed");
  for (std::size_t i : {0, 1, 2, 4}) EXPECT_GT(pidOfJob(dir, i), 0) << i;
  EXPECT_EQ(pidOfJob(dir, 5), -1);  // the child stopped at its failure
}

TEST(ProcessSplit, AChildEndedByASignalIsSaid) {
  std::string message = "(no error)";
  try {
    runSplitAcrossProcesses(2, 2, [](std::size_t i) {
      if (i == 1) ::raise(SIGTERM);
    });
  } catch (const std::runtime_error& e) {
    message = e.what();
  }
  EXPECT_NE(message.find("ended by signal " + std::to_string(SIGTERM)), std::string::npos)
      << message;
}

TEST(ProcessSplit, ThisProcesssOwnExceptionComesFirstAsThrown) {
  EXPECT_THROW(runSplitAcrossProcesses(4, 2,
                                       [](std::size_t i) {
                                         if (i == 0) throw std::logic_error("here");
                                         if (i == 1) throw std::runtime_error("there");
                                       }),
               std::logic_error);
}

TEST(ProcessSplit, WithAnotherThreadOrOneProcessEveryJobRunsHere) {
  const long here = ::getpid();
  {
    const std::string dir = compasscal_test::tempFolder("split_threaded");
    std::promise<void> stop;
    std::thread other([f = stop.get_future()]() mutable { f.wait(); });
    runSplitAcrossProcesses(4, 2, markingJob(dir));
    stop.set_value();
    other.join();
    for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(pidOfJob(dir, i), here) << i;
  }
  const std::string dir = compasscal_test::tempFolder("split_one");
  runSplitAcrossProcesses(3, 1, markingJob(dir));
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(pidOfJob(dir, i), here) << i;
  EXPECT_THROW(runSplitAcrossProcesses(3, 0, markingJob(dir)), std::invalid_argument);
  EXPECT_THROW(runSplitAcrossProcesses(3, 17, markingJob(dir)), std::invalid_argument);
}

TEST(ProcessSplit, CollectedResultsComeBackInOrderAndAFailedJobStopsNoOther) {
  std::vector<std::string> errors;
  const std::vector<std::string> r = collectAcrossProcesses(7, 2, [](std::size_t i) {
    if (i == 3) throw std::runtime_error("job 3 failed");
    return "job " + std::to_string(i) + " in " + std::to_string(::getpid());
  }, &errors);
  ASSERT_EQ(r.size(), 7u);
  ASSERT_EQ(errors.size(), 7u);
  const std::string here = std::to_string(::getpid());
  for (std::size_t i = 0; i < 7; ++i) {
    if (i == 3) {
      EXPECT_EQ(r[i], "");
      EXPECT_EQ(errors[i], "job 3 failed");
      continue;
    }
    EXPECT_EQ(errors[i], "") << i;
    EXPECT_EQ(r[i].rfind("job " + std::to_string(i) + " in ", 0), 0u) << r[i];
    // the even jobs here, the odd ones (5 after the failed 3 too) in the child
    EXPECT_EQ(r[i].substr(r[i].rfind(' ') + 1) == here, i % 2 == 0) << r[i];
  }
}

TEST(ProcessSplit, JobsOfAChildThatDiedAreSaidAndTheEarlierKept) {
  std::vector<std::string> errors;
  const std::vector<std::string> r = collectAcrossProcesses(6, 2, [](std::size_t i) {
    if (i == 3) ::raise(SIGTERM);
    return std::string(1000 * i, 'x');  // (more than a pipe's atomic write)
  }, &errors);
  EXPECT_EQ(r[1], std::string(1000, 'x'));
  EXPECT_EQ(errors[1], "");
  for (std::size_t i : {3, 5})
    EXPECT_NE(errors[i].find("ended by signal " + std::to_string(SIGTERM)), std::string::npos)
        << i << ": " << errors[i];
  for (std::size_t i : {0, 2, 4}) EXPECT_EQ(r[i], std::string(1000 * i, 'x')) << i;
  std::vector<std::string> none;
  EXPECT_TRUE(collectAcrossProcesses(0, 2, [](std::size_t) { return std::string("x"); }, &none)
                  .empty());
  EXPECT_THROW(collectAcrossProcesses(2, 0, [](std::size_t) { return std::string(); }, &none),
               std::invalid_argument);
}
