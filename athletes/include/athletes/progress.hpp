#pragma once
// Progress of a long piece of work inside an update — a world model's fit, a planning rollout, the
// dreaming update — logged at most every progress_interval() seconds, so that a user of a long run
// (MuJoCo's first LBPO update takes minutes) sees it move: "dreaming: 3 of 10 iterations, 52 s".
// Work that ends within the interval logs nothing.
#include <chrono>
#include <cstdint>
#include <string>

namespace athletes {

/// Seconds between progress lines (10 by default; the runner's `progress_interval`; 0: every step).
void set_progress_interval(double seconds);
double progress_interval();

class Progress {
 public:
  /// `what` ("dreaming"), how many `unit`s ("iterations") the work has.
  Progress(std::string what, std::int64_t total, std::string unit);
  /// `done` of them finished: a line when the interval has passed since the start or the last line.
  void advance(std::int64_t done);

 private:
  using Clock = std::chrono::steady_clock;
  std::string what_, unit_;
  std::int64_t total_;
  Clock::time_point start_, last_;
};

}  // namespace athletes
