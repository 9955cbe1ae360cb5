#include "athletes/progress.hpp"

#include <spdlog/spdlog.h>

#include <atomic>

#include "athletes/log.hpp"

namespace athletes {
namespace {
std::atomic<double> g_interval{10.0};
}  // namespace

void set_progress_interval(double seconds) { g_interval.store(seconds); }
double progress_interval() { return g_interval.load(); }

Progress::Progress(std::string what, std::int64_t total, std::string unit)
    : what_(std::move(what)), unit_(std::move(unit)), total_(total), start_(Clock::now()), last_(start_) {}

void Progress::advance(std::int64_t done) {
  const Clock::time_point now = Clock::now();
  if (std::chrono::duration<double>(now - last_).count() < progress_interval()) return;
  last_ = now;
  logger()->info("{}: {} of {} {}, {:.1f} s", what_, done, total_, unit_, std::chrono::duration<double>(now - start_).count());
}

}  // namespace athletes
