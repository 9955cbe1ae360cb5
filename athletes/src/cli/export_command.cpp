// athletes export RUN_DIR -o DIR [--name NAME]: the run's deterministic policy as a self-contained
// C++17 header (DIR/NAME.hpp) with a README on how to call it.
#include <cctype>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "athletes/agent.hpp"
#include "athletes/tools/policy_export.hpp"
#include "athletes/training.hpp"
#include "commands.hpp"

namespace athletes::cli {
namespace {

bool is_identifier(const std::string& s) {
  if (s.empty() || std::isdigit(static_cast<unsigned char>(s[0]))) return false;
  for (char c : s)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') return false;
  return true;
}

/// "CartPole-v1" -> "cartpole_v1_policy".
std::string default_name(const std::string& environment) {
  std::string name;
  for (char c : environment) name += std::isalnum(static_cast<unsigned char>(c)) ? static_cast<char>(std::tolower(c)) : '_';
  if (name.empty() || std::isdigit(static_cast<unsigned char>(name[0]))) name = "p_" + name;
  return name + "_policy";
}

void write_file(const std::filesystem::path& path, const std::string& text) {
  // Written beside, then renamed: an interrupted export never leaves half a header.
  const auto partial = path.string() + ".partial";
  {
    std::ofstream out(partial, std::ios::binary);
    out << text;
    if (!out) throw std::runtime_error("cannot write " + partial);
  }
  std::filesystem::rename(partial, path);
}

}  // namespace

Command add_export(CLI::App& app, GlobalOptions& global) {
  auto* sub = app.add_subcommand("export", "Write a run's policy as a self-contained C++17 header (no libtorch)");
  struct Options {
    std::string run_dir, out, name;
    std::string checkpoint = "last";
  };
  auto o = std::make_shared<Options>();
  sub->add_option("run_dir", o->run_dir, "Run directory")->required()->check(CLI::ExistingDirectory);
  sub->add_option("-o,--output", o->out, "Folder to write NAME.hpp and README.md into")->required();
  sub->add_option("--name", o->name, "C++ namespace and file name (default: from the environment, e.g. cartpole_v1_policy)");
  add_checkpoint_option(*sub, o->checkpoint);
  auto* g = &global;
  return {sub, [o, g] {
            const std::filesystem::path dir = o->run_dir;
            const TrainedRun trained = load_trained_run(dir, g->plugins, o->checkpoint);
            const auto& ckpt = trained.checkpoint;
            const DensePolicy policy = trained.session->agent().dense_policy();
            const std::string name = o->name.empty() ? default_name(policy.environment) : o->name;
            if (!is_identifier(name)) throw std::invalid_argument("--name '" + name + "' is not a C++ identifier");
            const std::string source = (dir / ckpt.filename()).string();
            std::filesystem::create_directories(o->out);
            const auto header = std::filesystem::path(o->out) / (name + ".hpp");
            write_file(header, policy_header(policy, name, source));
            write_file(std::filesystem::path(o->out) / "README.md", policy_readme(policy, name, source));
            std::cout << "wrote " << header.string() << " (" << policy.observation_size() << " observations -> "
                      << policy.output_size() << (policy.output == DensePolicy::Output::argmax ? " discrete actions" : " actions")
                      << ", from " << ckpt.filename().string() << ")\n";
            return int(kOk);
          }};
}

}  // namespace athletes::cli
