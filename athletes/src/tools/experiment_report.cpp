// What an experiment measured: each run's steps to threshold and final return read back from its
// metrics.csv, summarised per arm and environment (median, range, how many seeds reached it),
// drawn as mean ± std curves, and written up with a verdict on each claim.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include "athletes/csv.hpp"
#include "athletes/tools/experiment.hpp"
#include <spdlog/spdlog.h>

#include "athletes/log.hpp"
#include "athletes/tools/plot.hpp"

namespace athletes {
namespace {

double json_number(const std::string& json, const std::string& key) {
  const auto at = json.find("\"" + key + "\":");
  if (at == std::string::npos) return 0;
  return std::strtod(json.c_str() + at + key.size() + 3, nullptr);
}

std::string format_steps(std::optional<double> s) {
  if (!s) return "never";
  std::ostringstream out;
  out << static_cast<std::int64_t>(std::llround(*s));
  return out.str();
}

std::string format_number(double x, int precision = 1) {
  std::ostringstream out;
  out.setf(std::ios::fixed);
  out.precision(precision);
  out << x;
  return out.str();
}

const ExperimentEnvironment* environment_of(const ExperimentPlan& plan, const std::string& name) {
  for (const auto& e : plan.config.environments)
    if (e.name == name) return &e;
  return nullptr;
}

const ArmSummary* find_summary(const std::vector<ArmSummary>& all, const std::string& arm, const std::string& env) {
  for (const auto& s : all)
    if (s.arm == arm && s.environment == env) return &s;
  return nullptr;
}

std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}


// Like for like: a claim compares two arms on the seeds both have finished (an experiment run in
// slices may have more seeds of the cheap arms). The medians of each arm over those seeds.
struct PairedSummary {
  std::vector<std::int64_t> seeds;
  int reached_a = 0, reached_b = 0;
  int held_a = 0, held_b = 0;  // last evaluations at the threshold or above
  std::optional<double> steps_a, steps_b, final_a, final_b;  // steps: nullopt is "never"
};

double median_value(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : (std::isinf(v[n / 2]) ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]));
}

PairedSummary pair_up(const ArmSummary& a, const ArmSummary& b, std::optional<double> threshold) {
  PairedSummary p;
  std::vector<double> steps_a, steps_b, finals_a, finals_b;
  const double never = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < a.seeds.size(); ++i)
    for (std::size_t j = 0; j < b.seeds.size(); ++j) {
      if (a.seeds[i] != b.seeds[j]) continue;
      p.seeds.push_back(a.seeds[i]);
      const RunResult &ra = a.runs[i], &rb = b.runs[j];
      steps_a.push_back(ra.steps_to_threshold ? static_cast<double>(*ra.steps_to_threshold) : never);
      steps_b.push_back(rb.steps_to_threshold ? static_cast<double>(*rb.steps_to_threshold) : never);
      p.reached_a += ra.steps_to_threshold.has_value();
      p.reached_b += rb.steps_to_threshold.has_value();
      p.held_a += threshold && ra.final_return && *ra.final_return >= *threshold;
      p.held_b += threshold && rb.final_return && *rb.final_return >= *threshold;
      if (ra.final_return && rb.final_return) {
        finals_a.push_back(*ra.final_return);
        finals_b.push_back(*rb.final_return);
      }
    }
  if (p.seeds.empty()) return p;
  if (const double m = median_value(steps_a); !std::isinf(m)) p.steps_a = m;
  if (const double m = median_value(steps_b); !std::isinf(m)) p.steps_b = m;
  if (!finals_a.empty()) {
    p.final_a = median_value(finals_a);
    p.final_b = median_value(finals_b);
  }
  return p;
}

std::string seed_list(const std::vector<std::int64_t>& seeds) {
  std::string out;
  for (auto s : seeds) out += (out.empty() ? "" : ", ") + std::to_string(s);
  return out;
}

}  // namespace

RunResult read_run_result(const std::filesystem::path& dir, std::optional<double> threshold) {
  RunResult r;
  r.finished = run_state(dir) == RunState::finished;
  if (!r.finished) return r;
  std::ifstream csv(dir / "metrics.csv");
  std::string line;
  if (std::getline(csv, line)) {
    const auto header = split_csv_line(line);
    const auto column = [&](const char* name) -> std::ptrdiff_t {
      const auto it = std::find(header.begin(), header.end(), name);
      return it == header.end() ? -1 : it - header.begin();
    };
    const auto steps = column("env_steps"), eval = column("eval_return_mean");
    while (steps >= 0 && eval >= 0 && std::getline(csv, line)) {
      const auto cells = split_csv_line(line);
      if (static_cast<std::ptrdiff_t>(cells.size()) <= std::max(steps, eval) || cells[eval].empty() || cells[eval] == "nan") continue;
      const double value = std::stod(cells[eval]);
      r.final_return = value;
      if (threshold && !r.steps_to_threshold && value >= *threshold) r.steps_to_threshold = std::stoll(cells[steps]);
    }
  }
  std::ifstream summary(dir / "summary.json");
  std::stringstream text;
  text << summary.rdbuf();
  r.wall_seconds = json_number(text.str(), "wall_seconds");
  r.cpu_seconds = json_number(text.str(), "cpu_seconds");
  return r;
}

std::vector<ArmSummary> summarize_experiment(const ExperimentPlan& plan) {
  std::vector<ArmSummary> out;
  for (const auto& env : plan.config.environments)
    for (const auto& arm : plan.config.arms) {
      if (!arm.program.empty()) continue;  // measurements, not training runs
      ArmSummary s;
      s.arm = arm.name;
      s.environment = env.name;
      for (const auto& run : plan.runs) {
        if (run.arm != arm.name || run.environment != env.name) continue;
        RunResult r = read_run_result(run.dir, env.threshold);
        if (!r.finished) continue;
        s.seeds.push_back(run.seed);
        s.runs.push_back(r);
      }
      if (s.runs.empty()) continue;
      const double never = std::numeric_limits<double>::infinity();
      std::vector<double> steps, finals, cpu, wall;
      for (const auto& r : s.runs) {
        steps.push_back(r.steps_to_threshold ? static_cast<double>(*r.steps_to_threshold) : never);
        if (r.steps_to_threshold) {
          ++s.reached;
          s.min_steps = std::min(s.min_steps.value_or(*r.steps_to_threshold), *r.steps_to_threshold);
          s.max_steps = std::max(s.max_steps.value_or(*r.steps_to_threshold), *r.steps_to_threshold);
        }
        if (r.final_return) finals.push_back(*r.final_return);
        if (env.threshold && r.final_return && *r.final_return >= *env.threshold) ++s.held;
        cpu.push_back(r.cpu_seconds);
        wall.push_back(r.wall_seconds);
      }
      if (env.threshold) {
        const double m = median_value(steps);
        if (!std::isinf(m)) s.median_steps = m;
      }
      if (!finals.empty()) {
        s.median_final = median_value(finals);
        double sum = 0, sq = 0;
        for (double f : finals) sum += f;
        s.mean_final = sum / static_cast<double>(finals.size());
        for (double f : finals) sq += (f - *s.mean_final) * (f - *s.mean_final);
        s.std_final = std::sqrt(sq / static_cast<double>(finals.size()));
      }
      s.median_cpu_seconds = median_value(cpu);
      s.median_wall_seconds = median_value(wall);
      out.push_back(std::move(s));
    }
  return out;
}

namespace {

// summary.csv: the tables' numbers, for scripts (and the tests that recompute them).
void write_summary_csv(const ExperimentPlan& plan, const std::vector<ArmSummary>& summaries) {
  {
    std::ofstream csv(plan.output / "summary.csv.partial");
    csv << "environment,arm,seeds,reached,median_steps,min_steps,max_steps,median_final,mean_final,std_final,final_at_threshold,"
           "median_cpu_seconds,median_wall_seconds\n";
    csv.precision(10);
    for (const auto& s : summaries) {
      csv << s.environment << "," << s.arm << "," << s.runs.size() << "," << s.reached << "," << format_steps(s.median_steps) << ","
          << (s.min_steps ? std::to_string(*s.min_steps) : "") << "," << (s.max_steps ? std::to_string(*s.max_steps) : "") << ",";
      if (s.median_final) csv << *s.median_final << "," << *s.mean_final << "," << *s.std_final;
      else csv << ",,";
      csv << "," << s.held << "," << s.median_cpu_seconds << "," << s.median_wall_seconds << "\n";
    }
  }
  std::filesystem::rename(plan.output / "summary.csv.partial", plan.output / "summary.csv");
}

// A claim's comparisons on each environment and its verdict.
std::string claim_section(const ExperimentPlan& plan, const ExperimentClaim& claim, const std::vector<ArmSummary>& summaries,
                          const std::vector<std::string>& environments) {
  std::ostringstream md;
  md << "### " << claim.id << " — " << claim.statement << "\n\n";
  int comparisons = 0, wins = 0, undecided = 0;  // comparisons: the decided ones
  std::size_t fewest_seeds = std::numeric_limits<std::size_t>::max();  // over the comparisons made
  std::vector<std::string> lines, losses;
  const std::vector<std::string>& envs = claim.environments.empty() ? environments : claim.environments;
  for (const auto& env_name : envs) {
    const ArmSummary* mine = find_summary(summaries, claim.arm, env_name);
    for (const auto& rival_name : claim.against) {
      const ArmSummary* rival = find_summary(summaries, rival_name, env_name);
      if (!mine || !rival) {
        lines.push_back("- " + env_name + ": " + claim.arm + " vs " + rival_name + ": not measured yet");
        continue;
      }
      std::optional<double> threshold;
      if (const ExperimentEnvironment* env = environment_of(plan, env_name)) threshold = env->threshold;
      const PairedSummary p = pair_up(*mine, *rival, threshold);
      if (p.seeds.empty()) {
        lines.push_back("- " + env_name + ": " + claim.arm + " vs " + rival_name + ": no seed finished by both yet");
        continue;
      }
      fewest_seeds = std::min(fewest_seeds, p.seeds.size());
      const bool all_seeds = p.seeds.size() == mine->runs.size() && p.seeds.size() == rival->runs.size();
      const std::string n = std::to_string(p.seeds.size());
      std::string line = "- " + env_name + ": " + claim.arm + " vs " + rival_name + ": ";
      bool win = false, decided = true;
      if (claim.metric == ClaimMetric::steps_to_threshold) {
        const double inf = std::numeric_limits<double>::infinity();
        const double a = p.steps_a.value_or(inf), b = p.steps_b.value_or(inf);
        decided = !(std::isinf(a) && std::isinf(b));
        win = a < b;
        line += "median steps to threshold " + format_steps(p.steps_a) + " (" + std::to_string(p.reached_a) + "/" + n +
                " reached) vs " + format_steps(p.steps_b) + " (" + std::to_string(p.reached_b) + "/" + n + ")";
        // Beside it, whether the runs stayed solved: a run that crossed and collapsed counts above.
        if (threshold)
          line += ", last evaluation at the threshold " + std::to_string(p.held_a) + "/" + n + " vs " + std::to_string(p.held_b) + "/" + n;
      } else {
        decided = p.final_a && p.final_b;
        win = decided && *p.final_a > *p.final_b;
        line += "median final return " + (p.final_a ? format_number(*p.final_a) : "–") + " vs " +
                (p.final_b ? format_number(*p.final_b) : "–") + " (" + n + " seeds)";
      }
      if (!all_seeds) line += " on the seeds both finished (" + seed_list(p.seeds) + ")";
      if (!decided) {  // no evidence either way
        lines.push_back(line + ": undecided (neither reached it)");
        ++undecided;
        continue;
      }
      ++comparisons;
      wins += win;
      if (!win) losses.push_back(env_name + " vs " + rival_name);
      lines.push_back(line + (win ? ": better" : ": not better"));
    }
  }
  for (const auto& l : lines) md << l << "\n";
  std::string verdict, why;
  const std::string open = undecided ? " (" + std::to_string(undecided) + " more undecided: neither arm reached the threshold)" : "";
  if (comparisons == 0) {
    verdict = "not measured";
    why = undecided ? "no comparison is decided: neither arm reached the threshold" : "no finished runs to compare";
  } else if (wins == comparisons && undecided == 0) {
    verdict = "reproduced";
    why = claim.arm + " is better in all " + std::to_string(comparisons) + " comparisons";
  } else if (wins == 0) {
    verdict = "refuted";
    why = claim.arm + " is better in none of the " + std::to_string(comparisons) + " decided comparisons" + open;
  } else {
    verdict = "partly";
    why = claim.arm + " is better in " + std::to_string(wins) + " of " + std::to_string(comparisons) + " decided comparisons" + open;
    if (!losses.empty()) {
      why += "; not in: ";
      for (std::size_t k = 0; k < losses.size(); ++k) why += (k ? ", " : "") + losses[k];
    }
  }
  md << "\n**Verdict: " << verdict << "** — " << why << ".";
  // The project's rule: a claim rests on at least 5 seeds.
  if (comparisons > 0 && fewest_seeds < 5)
    md << " (Compared on as few as " << fewest_seeds << " seed" << (fewest_seeds == 1 ? "" : "s") << ": fewer than 5, not a claim.)";
  if (!plan.size.empty()) md << " (A size-" << plan.size << " run: too small to support a claim.)";
  md << "\n\n";
    return md.str();
}

}  // namespace

void write_experiment_report(const ExperimentPlan& plan, const std::string& command) {
  const auto summaries = summarize_experiment(plan);
  std::filesystem::create_directories(plan.output);
  const ExperimentConfig& c = plan.config;

  write_summary_csv(plan, summaries);

  std::ostringstream md;
  md << "# " << (c.title.empty() ? plan.file.stem().string() : c.title) << (plan.size.empty() ? "" : " (size " + plan.size + ")")
     << "\n\n";
  if (!c.description.empty()) md << c.description << "\n\n";
  std::size_t finished = 0;
  for (const auto& run : plan.runs) finished += run_state(run.dir) == RunState::finished;
  md << "Made by `" << command << "` from `" << plan.file.filename().string() << "`: " << plan.runs.size() << " runs planned ("
     << c.arms.size() << " arms × environments × seeds; a measuring program runs once per environment), " << finished << " finished. Each run's directory is under `runs/ARM/ENV/seed-S/`; "
     << "the numbers below are also in `summary.csv`.\n\n";

  std::vector<std::string> environments;  // those with training runs
  for (const auto& run : plan.runs)
    if (run.program.empty() && std::find(environments.begin(), environments.end(), run.environment) == environments.end())
      environments.push_back(run.environment);
  for (const auto& env_name : environments) {
    const ExperimentEnvironment& env = *environment_of(plan, env_name);
    md << "## " << env_name;
    if (env.threshold) md << " (threshold " << env.threshold.value() << ")";
    md << "\n\n| arm | seeds | reached | steps to threshold per seed | median | min–max | final return per seed | final at threshold | final return (mean ± std) |\n"
       << "|---|---|---|---|---|---|---|---|---|\n";
    std::vector<CurveGroup> groups;
    for (const auto& arm : c.arms) {
      if (!arm.program.empty()) continue;
      const ArmSummary* s = find_summary(summaries, arm.name, env_name);
      if (!s) {
        md << "| " << arm.name << " | 0 | – | not run yet | | | | | |\n";
        continue;
      }
      std::string per_seed, finals;
      for (std::size_t k = 0; k < s->runs.size(); ++k) {
        per_seed += (k ? ", " : "") + (s->runs[k].steps_to_threshold ? std::to_string(*s->runs[k].steps_to_threshold) : std::string("never"));
        finals += (k ? ", " : "") + (s->runs[k].final_return ? format_number(*s->runs[k].final_return) : std::string("–"));
      }
      md << "| " << arm.name << " | " << s->runs.size() << " | " << (env.threshold ? std::to_string(s->reached) + "/" + std::to_string(s->runs.size()) : "–")
         << " | " << (env.threshold ? per_seed : "–") << " | " << (env.threshold ? format_steps(s->median_steps) : "–") << " | "
         << (s->min_steps ? std::to_string(*s->min_steps) + "–" + std::to_string(*s->max_steps) : "–") << " | " << finals << " | "
         << (env.threshold ? std::to_string(s->held) + "/" + std::to_string(s->runs.size()) : "–") << " | "
         << (s->mean_final ? format_number(*s->mean_final) + " ± " + format_number(*s->std_final) : "–") << " |\n";
      CurveGroup g{arm.name, {}};
      for (const auto& run : plan.runs)
        if (run.arm == arm.name && run.environment == env_name && run_state(run.dir) == RunState::finished) g.runs.push_back(run.dir);
      if (!g.runs.empty()) groups.push_back(std::move(g));
    }
    md << "\nA seed that never reached the threshold counts as +∞ in the median; \"final\" is the last evaluation (a run that "
          "reached the threshold and fell below it again is counted in \"reached\", not in \"final at threshold\").\n\n";
    if (!groups.empty()) {
      try {
        PlotOptions options;
        options.threshold = env.threshold;
        plot_learning_curves(groups, plan.output / (env_name + ".png"), options);
        md << "![" << env_name << ": evaluation return, mean ± std over seeds](" << env_name << ".png)\n\n";
      } catch (const std::exception& e) {
        logger()->warn("no curves drawn for {}: {}", env_name, e.what());
        md << "(no curves drawn: " << e.what() << ")\n\n";
      }
    }
  }

  // Measuring programs: what they printed and drew.
  for (const auto& run : plan.runs) {
    if (run.program.empty()) continue;
    md << "## " << run.arm << " on " << run.environment << "\n\n`" << run.program;
    for (const auto& a : run.overrides) md << " " << a;
    md << "`";
    if (run_state(run.dir) != RunState::finished) {
      md << ": not run yet.\n\n";
      continue;
    }
    md << "\n\n```\n" << read_text(run.dir.string() + ".out") << "```\n\n";
    std::vector<std::filesystem::path> pictures;
    for (const auto& e : std::filesystem::directory_iterator(run.dir))
      if (e.path().extension() == ".png") pictures.push_back(e.path());
    std::sort(pictures.begin(), pictures.end());
    for (const auto& p : pictures) {
      const auto relative = std::filesystem::relative(p, plan.output).generic_string();
      md << "![" << p.stem().string() << "](" << relative << ")\n\n";
    }
  }

  if (!c.claims.empty()) md << "## Claims\n\n";
  for (const auto& claim : c.claims) md << claim_section(plan, claim, summaries, environments);

  // Last, as it differs from one execution of the same experiment to the next.
  md << "## Cost\n\nMedian seconds per finished run (they depend on the machine and its load; not part of any comparison):\n\n"
     << "| environment | arm | CPU s | wall s |\n|---|---|---|---|\n";
  for (const auto& s : summaries)
    md << "| " << s.environment << " | " << s.arm << " | " << format_number(s.median_cpu_seconds) << " | " << format_number(s.median_wall_seconds)
       << " |\n";
  const auto report = plan.output / "REPORT.md";
  {
    std::ofstream out(report.string() + ".partial");
    out << md.str();
  }
  std::filesystem::rename(report.string() + ".partial", report);
}

}  // namespace athletes
