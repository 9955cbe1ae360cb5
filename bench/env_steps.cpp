// Environment steps per second (median of 5 runs) for num_envs 1, 32 and 1024.
//   Classic control: one thread.
//   MuJoCo: one thread and all cores (`threads`), beside a bare loop over the same model with one
//   mjData per sub-environment (ctrl, frame_skip × mj_step, and a reset at the environment's
//   measured mean episode length): the physical limit of this design, which the environment adds
//   observations, rewards, health rules, time limits and auto-resets to.
// Usage: env_steps [seconds_per_run] [--mujoco-only]
#include <ATen/ATen.h>
#include <ATen/CPUGeneratorImpl.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "athletes/build_context.hpp"
#include "athletes/config/yaml.hpp"
#include "athletes/environment.hpp"
#include "athletes/run_config.hpp"
#include "athletes/spec.hpp"
#include "athletes/worker_pool.hpp"
#include "environments/mujoco/mujoco_model.hpp"

using namespace athletes;

namespace {

using Clock = std::chrono::steady_clock;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Steps per second: the median of 5 runs of at least `seconds` each, `batch(run)` doing
// `steps_per_batch` steps at a time.
template <class Batch>
double median_rate(double seconds, std::int64_t steps_per_batch, Batch&& batch) {
  std::vector<double> rates;
  for (int run = 0; run < 5; ++run) {
    std::int64_t steps = 0;
    const auto start = Clock::now();
    double elapsed = 0;
    while (elapsed < seconds) {
      batch(run);
      steps += steps_per_batch;
      elapsed = std::chrono::duration<double>(Clock::now() - start).count();
    }
    rates.push_back(static_cast<double>(steps) / elapsed);
  }
  return median(rates);
}

std::vector<at::Tensor> action_pool(const EnvironmentSpec& spec, std::int64_t B) {
  // Pre-drawn actions: the loop measures the environment, not the action sampler.
  auto g = at::make_generator<at::CPUGeneratorImpl>(0);
  std::vector<at::Tensor> pool;
  for (int k = 0; k < 64; ++k) {
    if (spec.action_space.is_discrete()) {
      pool.push_back(at::randint(spec.action_space.n, {B}, g, at::kLong));
    } else {
      const auto U = spec.action_space.flat_size();
      at::Tensor low = at::tensor(spec.action_space.low, at::kDouble), high = at::tensor(spec.action_space.high, at::kDouble);
      pool.push_back((at::rand({B, U}, g, at::kDouble) * (high - low) + low).to(at::kFloat));
    }
  }
  return pool;
}

struct EnvRate {
  double steps_per_second;
  double mean_episode_length;
};

EnvRate measure_env(const std::string& yaml, std::int64_t B, double seconds) {
  auto spec = Spec<Environment>::from_node(config::parse_yaml(yaml, "<bench>"), "env");
  BuildContext ctx;
  auto env = spec.build(ctx);
  env->reset(0);
  const auto pool = action_pool(env->spec(), B);
  std::int64_t episodes = 0, episode_steps = 0;
  const double rate = median_rate(seconds, 64 * B, [&](int run) {
    for (int k = 0; k < 64; ++k) {
      StepResult r = env->step(pool[k]);
      if (run == 0) {
        const at::Tensor done = at::logical_or(r.terminated, r.truncated);
        episodes += done.sum().item<std::int64_t>();
        episode_steps += r.episode_length.sum().item<std::int64_t>();
      }
    }
  });
  return {rate, episodes > 0 ? static_cast<double>(episode_steps) / episodes : 1000.0};
}

/// The bare loop: B mjData, ctrl from the same action pool, frame_skip × mj_step, each data reset
/// (mj_resetData, mj_forward) every `episode_length` steps, staggered; on `threads` threads.
double measure_bare(const std::string& asset, int frame_skip, std::int64_t B, int threads, double episode_length,
                    double seconds) {
  auto model = mujoco::load_model(asset);
  const mjModel* m = model.get();
  std::vector<mujoco::DataPtr> data;
  for (std::int64_t i = 0; i < B; ++i) {
    data.push_back(mujoco::make_data(*m));
    mj_forward(m, data.back().get());
  }
  EnvironmentSpec spec;
  std::vector<double> low(m->nu), high(m->nu);
  for (int a = 0; a < m->nu; ++a) low[a] = m->actuator_ctrlrange[2 * a], high[a] = m->actuator_ctrlrange[2 * a + 1];
  spec.action_space = Space::box(low, high);
  const auto pool = action_pool(spec, B);
  const auto period = std::max<std::int64_t>(1, static_cast<std::int64_t>(episode_length + 0.5));
  std::vector<std::int64_t> age(B);
  for (std::int64_t i = 0; i < B; ++i) age[i] = i % period;
  WorkerPool workers(threads);
  return median_rate(seconds, 64 * B, [&](int) {
    for (int k = 0; k < 64; ++k) {
      const float* a = pool[k].data_ptr<float>();
      workers.parallel_for(B, [&](std::int64_t begin, std::int64_t end) {
        for (std::int64_t i = begin; i < end; ++i) {
          mjData* d = data[i].get();
          for (int u = 0; u < m->nu; ++u) d->ctrl[u] = a[i * m->nu + u];
          for (int s = 0; s < frame_skip; ++s) mj_step(m, d);
          if (++age[i] >= period) {
            age[i] = 0;
            mj_resetData(m, d);
            mj_forward(m, d);
          }
        }
      });
    }
  });
}

}  // namespace

int main(int argc, char** argv) {
  const double seconds = argc > 1 && argv[1][0] != '-' ? std::stod(argv[1]) : 0.4;
  bool mujoco_only = false;
  for (int i = 1; i < argc; ++i) mujoco_only = mujoco_only || std::strcmp(argv[i], "--mujoco-only") == 0;
  apply_thread_count(1);
  const std::vector<std::int64_t> sizes = {1, 32, 1024};
  if (!mujoco_only) {
    std::printf("%-26s %10s %16s %16s\n", "environment (1 thread)", "num_envs", "steps/s (median)", "ns per env step");
    for (const std::string id : {"CartPole-v1", "Pendulum-v1", "Acrobot-v1", "MountainCarContinuous-v0"}) {
      for (auto B : sizes) {
        const auto r = measure_env("{type: " + id + ", num_envs: " + std::to_string(B) + "}", B, seconds);
        std::printf("%-26s %10lld %16.3g %16.1f\n", id.c_str(), static_cast<long long>(B), r.steps_per_second,
                    1e9 / r.steps_per_second);
      }
    }
    std::printf("\n");
  }
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::printf("MuJoCo (libmujoco %d), %d cores; bare = ctrl + frame_skip x mj_step (+ a reset per mean episode)\n",
              mj_version(), cores);
  std::printf("%-20s %8s %8s %14s %14s %10s\n", "environment", "num_envs", "threads", "env steps/s", "bare steps/s",
              "env/bare");
  struct MujocoCase {
    std::string id, asset;
    int frame_skip;
  };
  for (const auto& c : {MujocoCase{"InvertedPendulum-v4", "inverted_pendulum.xml", 2}, MujocoCase{"Hopper-v4", "hopper.xml", 4}}) {
    for (auto B : sizes) {
      double bare_one_thread = 0;
      for (int threads : {1, cores}) {
        if (threads > 1 && B == 1) continue;
        if (threads == cores && cores == 1) continue;
        const auto env = measure_env("{type: " + c.id + ", num_envs: " + std::to_string(B) + ", threads: " +
                                         std::to_string(threads) + "}",
                                     B, seconds);
        const double bare = measure_bare(c.asset, c.frame_skip, B, threads, env.mean_episode_length, seconds);
        if (threads == 1) bare_one_thread = bare;
        std::printf("%-20s %8lld %8d %14.4g %14.4g %10.3f", c.id.c_str(), static_cast<long long>(B), threads,
                    env.steps_per_second, bare, env.steps_per_second / bare);
        if (threads > 1) std::printf("   (env / bare on 1 thread: %.2fx)", env.steps_per_second / bare_one_thread);
        std::printf("   mean episode %.1f steps\n", env.mean_episode_length);
      }
    }
  }
}
