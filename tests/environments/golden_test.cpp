// Every golden file recorded from the real Gymnasium, replayed through our environments.
#include <catch2/catch.hpp>

#include <ATen/ATen.h>

#include <fstream>
#include <sstream>

#include "athletes/check_env.hpp"
#include "support/environments.hpp"
#include "support/helpers.hpp"

using namespace athletes;
using namespace athletes::testing;

TEST_CASE("golden one-step cases and trajectories match Gymnasium", "[env][golden]") {
  for (const auto& e : classic_envs()) {
    for (const std::string kind : {"setstate", "traj"}) {
      CAPTURE(e.id, kind);
      // The tolerances: 1e-12 relative (float64), 1 ulp (float32), every flag equal.
      auto report = check_environment(e.id, golden(kind + "_" + e.tag + ".csv"), {1e-12, 1});
      INFO(report.table());
      CHECK(report.passed());
      CHECK(report.rows >= 440);
      // What we measured: bit for bit with glibc sin/cos. Keep it that way.
      for (const auto& c : report.columns) {
        CAPTURE(c.column);
        CHECK(c.max_abs_error == 0.0);
      }
    }
  }
}

TEST_CASE("reset(seed) reproduces NumPy's PCG64 initial states bit for bit", "[env][golden][seeding]") {
  for (const auto& e : classic_envs()) {
    CAPTURE(e.id);
    auto env = make_env("{type: " + e.id + ", num_envs: 1}");
    std::ifstream in(golden("resets_" + e.tag + ".csv"));
    std::string line;
    std::getline(in, line);
    int rows = 0;
    while (std::getline(in, line)) {
      std::vector<std::string> cells;
      std::stringstream ss(line);
      std::string c;
      while (std::getline(ss, c, ',')) cells.push_back(c);
      const auto seed = std::stoull(cells[1]);
      StepResult r = env->reset(seed);
      at::Tensor x = physical(*env).state();
      const auto& names = env->spec().state_names;
      // Columns: episode, seed, dtype, s0_<gymnasium state order>, obs0_<observation>.
      const std::size_t n = names.size();
      std::vector<double> gym_state(n);
      if (e.tag == "cartpole") {  // gymnasium order x, x_dot, theta, theta_dot -> generalised x, theta, x_dot, theta_dot
        gym_state = {std::stod(cells[3]), std::stod(cells[5]), std::stod(cells[4]), std::stod(cells[6])};
      } else {
        for (std::size_t k = 0; k < n; ++k) gym_state[k] = std::stod(cells[3 + k]);
      }
      for (std::size_t k = 0; k < n; ++k) CHECK(x[0][static_cast<long>(k)].item<double>() == gym_state[k]);
      const auto obs = r.observation[0];
      for (std::int64_t k = 0; k < obs.size(0); ++k)
        CHECK(obs[k].item<float>() == static_cast<float>(std::stod(cells[3 + n + static_cast<std::size_t>(k)])));
      ++rows;
    }
    CHECK(rows == 20);
  }
}

TEST_CASE("check-env reports per column and fails beyond tolerance", "[env][golden][cli]") {
  auto ok = run_command(cli() + " check-env --env Pendulum-v1 --cases " + golden("setstate_pendulum.csv"));
  CHECK(ok.exit_code == 0);
  CHECK_THAT(ok.output, Catch::Matchers::Contains("ns_thdot") && Catch::Matchers::Contains("PASS"));
  // Corrupt one next-state value by 1e-9: beyond 1e-12, so it must fail with exit code 3.
  auto dir = scratch_dir("check-env");
  std::ifstream in(golden("setstate_pendulum.csv"));
  std::stringstream all;
  all << in.rdbuf();
  std::string text = all.str();
  auto first_row = text.find('\n') + 1;
  auto row_end = text.find('\n', first_row);
  std::string row = text.substr(first_row, row_end - first_row);
  std::vector<std::string> cells;
  std::stringstream ss(row);
  std::string c;
  while (std::getline(ss, c, ',')) cells.push_back(c);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", std::stod(cells[6]) + 1e-9);  // ns_thdot
  cells[6] = buf;
  std::string bad_row;
  for (std::size_t i = 0; i < cells.size(); ++i) bad_row += (i ? "," : "") + cells[i];
  write_text(dir / "bad.csv", text.substr(0, first_row) + bad_row + text.substr(row_end));
  auto bad = run_command(cli() + " check-env --env Pendulum-v1 --cases " + (dir / "bad.csv").string());
  CHECK(bad.exit_code == 3);
  CHECK_THAT(bad.output, Catch::Matchers::Contains("FAIL"));
  auto loose = run_command(cli() + " check-env --env Pendulum-v1 --tolerance 1e-6 --cases " + (dir / "bad.csv").string());
  CHECK(loose.exit_code == 0);
}
