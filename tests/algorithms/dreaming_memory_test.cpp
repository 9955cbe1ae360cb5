// The dreaming update's memory is bounded by its chunks, not by its batch: through the ATen
// stages LBPO's Hopper model (the generalised-force LNNc, second-order jets in 12 directions)
// holds ~10–15 MB of graph a dreamed row, so 1,024 rows at once passed 15 GB (docs/results); in
// chunks the peak is a chunk's graph. On the host stages (the default) a row's graph is a few
// tensors. Measured here with the kernel's high-water mark of the resident size.
#include <catch2/catch.hpp>

#include <fstream>
#include <string>

#include "athletes/numerics/allocator.hpp"
#include "athletes/run_config.hpp"
#include "athletes/training.hpp"
#include "support/training.hpp"

using namespace athletes;
using namespace athletes::testing;

namespace {
std::string config_path(const std::string& name) { return std::string(ATHLETES_SOURCE_DIR) + "/configs/" + name; }

// VmHWM or VmRSS of this process, in MB (-1 where /proc does not say).
double status_mb(const std::string& field) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(field + ":", 0) == 0) return std::stod(line.substr(field.size() + 1)) / 1024.0;
  return -1;
}

// Resets the high-water mark to the current resident size (Linux ≥ 4.0); false where refused.
bool reset_peak() {
  std::ofstream out("/proc/self/clear_refs");
  out << "5";
  return static_cast<bool>(out.flush());
}
// The peak resident size one update of LBPO's Hopper recipe adds, in MB, with dreaming's chunks of
// `chunk` rows: 256 real rows (8 environments × 32 steps) dreamed once, the fit (one SGD step on
// 16 rows) and planning (one step) cut down so that the dreaming graph is what peaks, the model
// integrating with MuJoCo's RK4 (the recipe's one-stage integrator holds a quarter of it); `host`:
// dreaming's predictions on the host stages, else on ATen's.
double update_peak_mb(std::int64_t chunk, bool host) {
  auto run = load_run(config_path("lbpo/hopper.yaml"),
                      {"runner.rollout_steps=32", std::string("agent.world_model.training.host_predictions=") + (host ? "true" : "false"),
                       "agent.world_model.integrator=rk4",  // the simulator's: four stages a step, the heaviest graph "agent.world_model.training.num_sgd_iters=1", "agent.world_model.training.batch_size=16",
                       "agent.num_planning_steps=1", "agent.planning_batch_size=8", "agent.model_free_agent.updaters.1.num_sgd_iters=1",
                       "agent.model_free_agent.updaters.1.batch_size=256",
                       "agent.model_free_agent.updaters.1.chunk_size=" + std::to_string(chunk)});
  Session session(run);
  release_free_memory(0);
  const double before = status_mb("VmRSS");
  if (before < 0 || !reset_peak()) return -1;
  const auto updates = train_updates(session, run, 1);
  REQUIRE(std::isfinite(updates[0].at("model_free_agent.Dreaming.loss")));
  return status_mb("VmHWM") - before;
}
}  // namespace

TEST_CASE("dreaming through LBPO's Hopper model stays within its chunks' memory", "[dreaming][memory][mujoco]") {
  const double small = update_peak_mb(16, false), large = update_peak_mb(64, false), host = update_peak_mb(256, true);
  if (small < 0 || large < 0 || host < 0) {
    WARN("no /proc/self/clear_refs here: the peak cannot be measured");
    return;
  }
  INFO("peaks above the resident size before the update: " << small << " MB in chunks of 16, " << large << " MB in chunks of 64 (ATen stages); "
                                                           << host << " MB in one chunk of 256 (host stages)");
  // The stated budget: in chunks of 16 rows the update peaks within 1 GB of what it began with
  // (measured: ~0.6 GB; the 256 rows at once: ~3 GB).
  CHECK(small < 1024.0);
  // The graph grows with the chunk, not with the batch: 48 more rows a chunk, ~10 MB each (measured:
  // 1.1 GB in chunks of 64); were the chunks ignored, both peaks would be the whole batch's.
  CHECK(large > small + 200.0);
  // On the host stages all 256 rows at once stay within the same budget, below ATen's chunks of
  // 64 (measured 2026-12-22: 0.53 GB, against 0.61 and 1.12 GB).
  CHECK(host < 1024.0);
  CHECK(host < large - 200.0);
}
