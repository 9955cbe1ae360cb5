// Runs an exported policy (`athletes export`) in the torch-free environment models for N episodes
// and prints every action and the returns, as `athletes eval --actions` does: episode i starts
// from reset(seed + i), the registered time limit ends it.
//   deploy EPISODES SEED [ACTIONS.csv]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include POLICY_HEADER
#include "environments/classic/acrobot_dynamics.hpp"
#include "environments/classic/cartpole_dynamics.hpp"
#include "environments/classic/mountain_car_continuous_dynamics.hpp"
#include "environments/classic/pendulum_dynamics.hpp"

namespace policy = POLICY;
using athletes::classic::Pcg64;

namespace {

std::FILE* actions_out = nullptr;

constexpr bool same(const char* a, const char* b) {
  for (; *a && *a == *b; ++a, ++b) {
  }
  return *a == *b;
}

template <class Model>
double episode(std::uint64_t seed, int index) {
  static_assert(Model::kObsSize == policy::kObservationSize, "the policy was trained on another observation");
  Pcg64 rng(seed);
  typename Model::State state;
  Model::reset(rng, state);
  double ret = 0;
  float observation[Model::kObsSize];
  for (std::int64_t t = 0; t < Model::kDefaultMaxSteps; ++t) {
    Model::observe(state, observation);
    athletes::classic::Outcome outcome;
    if constexpr (Model::kDiscrete) {
      const int a = policy::act(observation);
      if (actions_out) std::fprintf(actions_out, "%d,%lld,%d\n", index, static_cast<long long>(t), a);
      outcome = Model::step(state, static_cast<std::int64_t>(a));
    } else {
      float a[policy::kActionSize];
      policy::act(observation, a);
      if (actions_out) std::fprintf(actions_out, "%d,%lld,%.9g\n", index, static_cast<long long>(t), static_cast<double>(a[0]));
      outcome = Model::step(state, a[0]);
    }
    ret += outcome.reward;
    if (outcome.terminated) break;
  }
  return ret;
}

template <class Model>
int run(int episodes, std::uint64_t seed) {
  std::vector<double> returns;
  for (int i = 0; i < episodes; ++i) returns.push_back(episode<Model>(seed + static_cast<std::uint64_t>(i), i));
  double m = 0, v = 0;
  for (double r : returns) m += r;
  m /= episodes;
  for (double r : returns) v += (r - m) * (r - m);
  for (int i = 0; i < episodes; ++i) std::printf("episode %d return %.17g\n", i, returns[i]);
  std::printf("return %g ± %g over %d episodes\n", m, std::sqrt(v / episodes), episodes);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s EPISODES SEED [ACTIONS.csv]\n", argv[0]);
    return 2;
  }
  const int episodes = std::atoi(argv[1]);
  const auto seed = std::strtoull(argv[2], nullptr, 10);
  if (argc > 3) {
    actions_out = std::fopen(argv[3], "w");
    if (!actions_out) return 1;
    std::fprintf(actions_out, "episode,step,action_0\n");
  }
  // The model is chosen when compiling: the header names its environment.
  int status;
  if constexpr (same(policy::kEnvironment, "CartPole-v1")) status = run<athletes::classic::cartpole::Dynamics>(episodes, seed);
  else if constexpr (same(policy::kEnvironment, "Pendulum-v1")) status = run<athletes::classic::pendulum::Dynamics>(episodes, seed);
  else if constexpr (same(policy::kEnvironment, "Acrobot-v1")) status = run<athletes::classic::acrobot::Dynamics>(episodes, seed);
  else if constexpr (same(policy::kEnvironment, "MountainCarContinuous-v0"))
    status = run<athletes::classic::mountain_car_continuous::Dynamics>(episodes, seed);
  else {
    std::fprintf(stderr, "deploy: no torch-free model of %s here (classic control only)\n", policy::kEnvironment);
    status = 2;
  }
  if (actions_out) std::fclose(actions_out);
  return status;
}
