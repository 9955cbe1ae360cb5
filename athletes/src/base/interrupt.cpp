#include "athletes/interrupt.hpp"

namespace athletes {
namespace {
thread_local const std::atomic<bool>* watched = nullptr;
}

InterruptibleScope::InterruptibleScope(const std::atomic<bool>* stop) : previous_(watched) { watched = stop; }
InterruptibleScope::~InterruptibleScope() { watched = previous_; }

void throw_if_interrupted() {
  if (watched && watched->load(std::memory_order_relaxed)) throw Interrupted();
}

}  // namespace athletes
