#include "host/lanes.h"

#include <limits>
#include <utility>

#include "host/solver_guard.h"

namespace fms::host::detail {

Lanes::Lanes(unsigned lanes) {
  prepare_solver_copies(lanes);
  threads_.reserve(lanes > 1 ? lanes - 1 : 0);
  for (unsigned lane = 1; lane < lanes; ++lane) {
    threads_.emplace_back([this, lane](std::stop_token stop) { lane_loop(stop, lane); });
  }
}

Lanes::~Lanes() {
  for (std::jthread& t : threads_) t.request_stop();
  start_.notify_all();
  threads_.clear();  // joins
}

std::exception_ptr Lanes::run_share(unsigned lane, std::size_t* failed_index) {
  std::exception_ptr first;
  for (std::size_t i = lane; i < count_; i += size()) {
    try {
      (*work_)(i);
    } catch (...) {
      if (!first) {
        first = std::current_exception();
        *failed_index = i;
      }
    }
  }
  return first;
}

void Lanes::lane_loop(const std::stop_token& stop, unsigned lane) {
  set_solver_lane(lane);
  std::uint64_t seen = 0;
  for (;;) {
    {
      std::unique_lock lock(mutex_);
      if (!start_.wait(lock, stop, [&] { return generation_ != seen; })) return;
      seen = generation_;
    }
    std::size_t failed = 0;
    std::exception_ptr e = run_share(lane, &failed);
    std::lock_guard lock(mutex_);
    if (e && (!error_ || failed < error_index_)) {
      error_ = e;
      error_index_ = failed;
    }
    if (--busy_ == 0) done_.notify_one();
  }
}

void Lanes::run(std::size_t count, const std::function<void(std::size_t)>& work) {
  if (count <= 1 || threads_.empty()) {
    for (std::size_t i = 0; i < count; ++i) work(i);
    return;
  }
  {
    std::lock_guard lock(mutex_);
    count_ = count;
    work_ = &work;
    error_ = nullptr;
    error_index_ = std::numeric_limits<std::size_t>::max();
    busy_ = static_cast<unsigned>(threads_.size());
    ++generation_;
  }
  start_.notify_all();
  std::size_t failed = 0;
  std::exception_ptr mine = run_share(0, &failed);
  std::unique_lock lock(mutex_);
  done_.wait(lock, [&] { return busy_ == 0; });
  work_ = nullptr;
  if (mine && (!error_ || failed < error_index_)) std::rethrow_exception(mine);
  if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
}

}  // namespace fms::host::detail
