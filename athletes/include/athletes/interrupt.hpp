#pragma once
// Cooperative interruption (SIGINT/SIGTERM). Long loops — world-model fitting, planning, SGD
// iterations — call throw_if_interrupted() at their cancellation points. It throws only inside
// an InterruptibleScope, which the runner opens around an update whose starting state it has
// kept: the interrupted update is then dropped whole and redone on resume, never half-applied.
// Outside a scope (tests, benchmarks, evaluation) nothing is ever thrown.
#include <atomic>
#include <stdexcept>

namespace athletes {

class Interrupted : public std::runtime_error {
 public:
  Interrupted() : std::runtime_error("interrupted") {}
};

class InterruptibleScope {
 public:
  /// Watches `stop` (null: nothing to watch) until the scope ends.
  explicit InterruptibleScope(const std::atomic<bool>* stop);
  ~InterruptibleScope();
  InterruptibleScope(const InterruptibleScope&) = delete;
  InterruptibleScope& operator=(const InterruptibleScope&) = delete;

 private:
  const std::atomic<bool>* previous_;
};

/// Throws Interrupted when the innermost scope's flag is set.
void throw_if_interrupted();

}  // namespace athletes
