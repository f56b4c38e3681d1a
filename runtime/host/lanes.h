// The host's pool of lanes (internal): runs one piece of work per vehicle of a tick on a fixed
// set of threads. Lane 0 is the calling thread (the control thread); lanes 1..n-1 are threads
// of the pool, started once and parked between ticks. Vehicle i always runs on lane i % n, so a
// vehicle's tracker, and the copy of the sparse solver its solves use (solver_guard.h), stay on
// one thread from tick to tick; which lane ran it changes nothing in what it computes.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace fms::host::detail {

class Lanes {
 public:
  // lanes >= 1; lanes - 1 threads are started, each marked as solving for its lane.
  explicit Lanes(unsigned lanes);
  ~Lanes();  // stops and joins the threads
  Lanes(const Lanes&) = delete;
  Lanes& operator=(const Lanes&) = delete;

  unsigned size() const { return static_cast<unsigned>(threads_.size()) + 1; }

  // Calls work(i) for every i in [0, count), i on lane i % size(), and returns when all have
  // returned. If any threw, the exception of the lowest i is rethrown here (the others' work
  // still ran to its end).
  void run(std::size_t count, const std::function<void(std::size_t)>& work);

 private:
  void lane_loop(const std::stop_token& stop, unsigned lane);
  // Runs lane `lane`'s share of the current job; returns the exception of its lowest index.
  std::exception_ptr run_share(unsigned lane, std::size_t* failed_index);

  std::mutex mutex_;
  std::condition_variable_any start_;
  std::condition_variable done_;
  std::uint64_t generation_ = 0;  // bumped for each job
  unsigned busy_ = 0;             // pool threads still working on the current job
  std::size_t count_ = 0;
  const std::function<void(std::size_t)>* work_ = nullptr;
  std::exception_ptr error_;  // the lowest-index exception of the pool threads' shares
  std::size_t error_index_ = 0;
  std::vector<std::jthread> threads_;
};

}  // namespace fms::host::detail
