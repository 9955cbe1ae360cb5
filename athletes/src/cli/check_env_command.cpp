// athletes check-env --env NAME --cases FILE.csv... [--tolerance T] [--abs-tolerance A] [--ulps U]
#include <iostream>
#include <optional>

#include "athletes/check_env.hpp"
#include "commands.hpp"

namespace athletes::cli {

Command add_check_env(CLI::App& app, GlobalOptions&) {
  auto* sub = app.add_subcommand("check-env", "Replay recorded transitions (setstate_*/traj_*/resets_* CSV) through an environment");
  struct Options {
    std::string env;
    std::vector<std::string> cases;
    double tolerance = 1e-12;
    double ulps = 1;
    std::optional<double> abs_tolerance;
  };
  auto o = std::make_shared<Options>();
  sub->add_option("--env", o->env, "Registered environment name, e.g. CartPole-v1")->required();
  sub->add_option("--cases", o->cases, "Golden CSV file(s)")->required()->check(CLI::ExistingFile);
  sub->add_option("--tolerance", o->tolerance, "Relative tolerance for float64 columns")->capture_default_str();
  sub->add_option("--abs-tolerance", o->abs_tolerance,
                  "Absolute tolerance for float64 columns (default: the environment's stated one, e.g. 1e-9 for MuJoCo)");
  sub->add_option("--ulps", o->ulps, "Tolerance in ulps for float32 columns")->capture_default_str();
  return {sub, [o] {
            bool ok = true;
            for (const auto& file : o->cases) {
              auto report = check_environment(o->env, file, {o->tolerance, o->abs_tolerance, o->ulps});
              std::cout << file << "\n" << report.table() << (report.passed() ? "PASS" : "FAIL") << "\n\n";
              ok = ok && report.passed();
            }
            return int(ok ? kOk : kCheckFailed);
          }};
}

}  // namespace athletes::cli
