// plan_experiment: an experiment file read strictly (the config layer's reflected decoding) and
// laid out as runs; run_state: what a run directory says about a run.
#include <algorithm>
#include <fstream>
#include <set>
#include <sstream>

#include "athletes/config/codec.hpp"
#include "athletes/config/error.hpp"
#include "athletes/config/yaml.hpp"
#include "athletes/tools/experiment.hpp"

namespace athletes {
namespace {

std::string substitute(std::string text, const std::string& environment) {
  for (std::size_t at = text.find("{env}"); at != std::string::npos; at = text.find("{env}", at + environment.size()))
    text.replace(at, 5, environment);
  return text;
}

// Arm and environment names become folder names.
bool is_folder_name(const std::string& s) {
  if (s.empty() || s == "." || s == "..") return false;
  return std::all_of(s.begin(), s.end(), [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.' || c == '+'; });
}

const config::Node& item_of(const config::Node& root, const char* list, std::size_t i) {
  const config::Node* n = root.find(list);
  return n && n->is_sequence() && i < n->items().size() ? n->items()[i] : root;
}

// "lbpo/pendulum" -> the file in the configs folder nearest above the experiment file (or
// beside it) when there is one; otherwise the name as given, for `athletes train` to look up.
std::string resolve_recipe(const std::string& recipe, const std::filesystem::path& file) {
  const std::filesystem::path here = std::filesystem::absolute(file).parent_path();
  auto with_yaml = [](std::filesystem::path p) { return p.extension() == ".yaml" ? p : p.replace_extension(p.extension().string() + ".yaml"); };
  if (std::filesystem::is_regular_file(here / with_yaml(recipe))) return (here / with_yaml(recipe)).lexically_normal().string();
  for (std::filesystem::path dir = here; !dir.empty(); dir = dir.parent_path()) {
    if (dir.filename() == "configs" && std::filesystem::is_regular_file(dir / with_yaml(recipe)))
      return (dir / with_yaml(recipe)).lexically_normal().string();
    if (dir == dir.parent_path()) break;
  }
  return recipe;
}

}  // namespace

ExperimentPlan plan_experiment(const std::filesystem::path& file, const std::string& size, const std::filesystem::path& output) {
  const config::Node root = config::parse_yaml_file(file);
  ExperimentPlan plan;
  config::decode(root, plan.config, "", "an experiment");
  plan.file = file;
  plan.output = output;
  plan.size = size;
  const ExperimentConfig& c = plan.config;
  auto fail = [&](const char* list, std::size_t i, const std::string& key, const std::string& problem) {
    const config::Node& n = item_of(root, list, i);
    const config::Node* k = n.find(key);
    throw config::ConfigError((k ? *k : n).mark(), std::string(list) + "." + std::to_string(i) + "." + key, problem);
  };
  if (c.arms.empty()) throw config::ConfigError(root.mark(), "arms", "an experiment needs at least one arm");
  if (c.environments.empty()) throw config::ConfigError(root.mark(), "environments", "an experiment needs at least one environment");
  std::set<std::string> arms, environments, sizes;
  for (std::size_t i = 0; i < c.arms.size(); ++i) {
    if (!is_folder_name(c.arms[i].name)) fail("arms", i, "name", "expected a name of letters, digits and - _ . +");
    if (!arms.insert(c.arms[i].name).second) fail("arms", i, "name", "a second arm named '" + c.arms[i].name + "'");
    if (c.arms[i].recipe.empty() == c.arms[i].program.empty())
      fail("arms", i, c.arms[i].recipe.empty() ? "recipe" : "program", "expected either a recipe (e.g. ppo/{env}) or a program, not both");
    if (!c.arms[i].program.empty() && !c.arms[i].overrides.empty()) fail("arms", i, "overrides", "a program takes args, not overrides");
    if (!c.arms[i].program.empty() && !is_folder_name(c.arms[i].program)) fail("arms", i, "program", "expected a program's file name");
  }
  for (std::size_t i = 0; i < c.environments.size(); ++i) {
    if (!is_folder_name(c.environments[i].name)) fail("environments", i, "name", "expected a name of letters, digits and - _ . +");
    if (!environments.insert(c.environments[i].name).second)
      fail("environments", i, "name", "a second environment named '" + c.environments[i].name + "'");
  }
  for (std::size_t i = 0; i < c.claims.size(); ++i) {
    const auto& claim = c.claims[i];
    if (!arms.count(claim.arm)) fail("claims", i, "arm", "no arm named '" + claim.arm + "'");
    if (claim.against.empty()) fail("claims", i, "against", "a claim compares its arm against at least one other");
    for (const auto& a : claim.against)
      if (!arms.count(a)) fail("claims", i, "against", "no arm named '" + a + "'");
    for (const auto& e : claim.environments)
      if (!environments.count(e)) fail("claims", i, "environments", "no environment named '" + e + "'");
  }
  const ExperimentSize* chosen = nullptr;
  for (std::size_t i = 0; i < c.sizes.size(); ++i) {
    if (!sizes.insert(c.sizes[i].name).second) fail("sizes", i, "name", "a second size named '" + c.sizes[i].name + "'");
    if (c.sizes[i].name == size) chosen = &c.sizes[i];
    for (const auto& e : c.sizes[i].environments.value_or(std::vector<std::string>{}))
      if (!environments.count(e)) fail("sizes", i, "environments", "no environment named '" + e + "'");
    for (const auto& a : c.sizes[i].arms)
      if (!arms.count(a.name)) fail("sizes", i, "arms", "no arm named '" + a.name + "'");
  }
  if (!size.empty() && size != "full" && !chosen) {
    std::string known = "full";
    for (const auto& s : c.sizes) known += ", " + s.name;
    throw config::ConfigError(root.mark(), "sizes", "no size named '" + size + "' (known: " + known + ")");
  }
  if (size == "full") plan.size.clear();

  const std::vector<std::int64_t> seeds = chosen && chosen->seeds ? *chosen->seeds : c.seeds;
  std::string seed_list;
  for (const auto s : seeds) seed_list += (seed_list.empty() ? "" : ",") + std::to_string(s);
  for (std::size_t si = 0; si < seeds.size(); ++si) {
    const std::int64_t seed = seeds[si];
    for (const auto& env : c.environments) {
      if (chosen && chosen->environments &&
          std::find(chosen->environments->begin(), chosen->environments->end(), env.name) == chosen->environments->end())
        continue;
      for (std::size_t a = 0; a < c.arms.size(); ++a) {
        const ExperimentArm& arm = c.arms[a];
        if (!arm.program.empty() && si > 0) continue;  // a program runs once, over all the seeds
        PlannedRun run;
        run.origin = item_of(root, "arms", a).mark();
        run.origin_path = "arms." + std::to_string(a);
        run.arm = arm.name;
        run.environment = env.name;
        run.seed = seed;
        if (!arm.program.empty()) {
          run.program = arm.program;
          run.seed = seeds.front();
          run.dir = output / "runs" / arm.name / env.name;
          for (const auto& a : arm.args) {
            std::string arg = substitute(a, env.name);
            for (std::size_t at = arg.find("{seeds}"); at != std::string::npos; at = arg.find("{seeds}")) arg.replace(at, 7, seed_list);
            for (std::size_t at = arg.find("{dir}"); at != std::string::npos; at = arg.find("{dir}")) arg.replace(at, 5, run.dir.string());
            run.overrides.push_back(arg);
          }
          if (chosen)  // a size's extras for this arm are more arguments
            for (const auto& extra : chosen->arms)
              if (extra.name == arm.name)
                for (const auto& o : extra.overrides) run.overrides.push_back(substitute(o, env.name));
          plan.runs.push_back(std::move(run));
          continue;
        }
        run.recipe = resolve_recipe(substitute(arm.recipe, env.name), file);
        for (const auto* list : {&c.overrides, &env.overrides, &arm.overrides})
          for (const auto& o : *list) run.overrides.push_back(substitute(o, env.name));
        if (chosen) {
          for (const auto& o : chosen->overrides) run.overrides.push_back(substitute(o, env.name));
          for (const auto& extra : chosen->arms)
            if (extra.name == arm.name)
              for (const auto& o : extra.overrides) run.overrides.push_back(substitute(o, env.name));
        }
        run.overrides.push_back("seed=" + std::to_string(seed));
        run.dir = output / "runs" / arm.name / env.name / ("seed-" + std::to_string(seed));
        plan.runs.push_back(std::move(run));
      }
    }
  }
  return plan;
}

void mark_program_finished(const std::filesystem::path& dir) {
  std::ofstream(dir / "finished") << "0\n";
}

ExperimentPlan select_runs(const ExperimentPlan& plan, const RunSelection& selection) {
  auto check = [](const auto& wanted, const auto& known, const char* what) {
    for (const auto& w : wanted)
      if (std::find(known.begin(), known.end(), w) == known.end()) {
        std::ostringstream names;
        for (const auto& k : known) names << (names.tellp() > 0 ? ", " : "") << k;
        std::ostringstream name;
        name << w;
        throw std::invalid_argument(std::string("the experiment has no ") + what + " '" + name.str() + "' (it has " + names.str() + ")");
      }
  };
  std::vector<std::string> arms, environments;
  std::vector<std::int64_t> seeds;
  for (const auto& run : plan.runs) {
    if (std::find(arms.begin(), arms.end(), run.arm) == arms.end()) arms.push_back(run.arm);
    if (std::find(environments.begin(), environments.end(), run.environment) == environments.end()) environments.push_back(run.environment);
    if (std::find(seeds.begin(), seeds.end(), run.seed) == seeds.end()) seeds.push_back(run.seed);
  }
  check(selection.arms, arms, "arm");
  check(selection.environments, environments, "environment");
  check(selection.seeds, seeds, "seed");
  auto selected = [](const auto& list, const auto& value) { return list.empty() || std::find(list.begin(), list.end(), value) != list.end(); };
  ExperimentPlan slice = plan;
  slice.runs.clear();
  for (const auto& run : plan.runs)
    if (selected(selection.arms, run.arm) && selected(selection.environments, run.environment) && selected(selection.seeds, run.seed))
      slice.runs.push_back(run);
  return slice;
}

RunState run_state(const std::filesystem::path& dir) {
  if (std::filesystem::is_regular_file(dir / "finished")) return RunState::finished;
  std::ifstream summary(dir / "summary.json");
  if (summary) {
    std::stringstream text;
    text << summary.rdbuf();
    const std::string s = text.str();
    const auto at = s.find("\"interrupted\":");
    const bool interrupted = at != std::string::npos && s.find_first_not_of(" ", at + 14) != std::string::npos &&
                             s[s.find_first_not_of(" ", at + 14)] != '0';
    if (!interrupted) return RunState::finished;
  }
  const auto checkpoints = dir / "checkpoints";
  if (std::filesystem::is_regular_file(dir / "config.yaml") && std::filesystem::is_directory(checkpoints))
    for (const auto& e : std::filesystem::directory_iterator(checkpoints))
      if (e.path().extension() == ".ckpt") return RunState::resumable;
  return RunState::fresh;
}

}  // namespace athletes
