#include "athletes/config/error.hpp"

#include <algorithm>

namespace athletes::config {

namespace {
std::string compose_message(const Mark& mark, const std::string& path, const std::string& problem) {
  std::string where = mark.str();
  std::string key = path.empty() ? std::string("(top level)") : path;
  return where + ": " + key + ": " + problem;
}

// Optimal string alignment distance: a swap of two neighbours ("widht") counts as one edit.
std::size_t edit_distance(std::string_view a, std::string_view b) {
  const std::size_t n = a.size(), m = b.size();
  std::vector<std::vector<std::size_t>> d(n + 1, std::vector<std::size_t>(m + 1));
  for (std::size_t i = 0; i <= n; ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= m; ++j) d[0][j] = j;
  auto same = [](char x, char y) { return std::tolower(x) == std::tolower(y); };
  for (std::size_t i = 1; i <= n; ++i)
    for (std::size_t j = 1; j <= m; ++j) {
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (same(a[i - 1], b[j - 1]) ? 0 : 1)});
      if (i > 1 && j > 1 && same(a[i - 1], b[j - 2]) && same(a[i - 2], b[j - 1]))
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[n][m];
}
}  // namespace

ConfigError::ConfigError(const Mark& mark, std::string path, std::string problem)
    : std::runtime_error(compose_message(mark, path, problem)),
      mark_(mark),
      path_(std::move(path)),
      problem_(std::move(problem)) {}

namespace {
thread_local ErrorCollector* innermost = nullptr;

std::string list_messages(const std::vector<ConfigError>& errors) {
  std::string out;
  for (const auto& e : errors) out += (out.empty() ? "" : "\n") + std::string(e.what());
  return out;
}
}  // namespace

ConfigErrors::ConfigErrors(std::vector<ConfigError> errors)
    : ConfigError(errors.front()), errors_(std::move(errors)) {
  static_cast<std::runtime_error&>(*this) = std::runtime_error(list_messages(errors_));
}

ErrorCollector::ErrorCollector() : outer_(innermost) { innermost = this; }
ErrorCollector::~ErrorCollector() { innermost = outer_; }
ErrorCollector* ErrorCollector::active() { return innermost; }

void ErrorCollector::add(const ConfigError& error) {
  if (const auto* many = dynamic_cast<const ConfigErrors*>(&error)) {
    for (const auto& e : many->errors()) add(e);
    return;
  }
  for (const auto& e : errors_)
    if (std::string(e.what()) == error.what()) return;  // the same mistake seen twice
  errors_.push_back(error);
}

void ErrorCollector::throw_if_any() const {
  if (errors_.size() == 1) throw errors_.front();
  if (errors_.size() > 1) throw ConfigErrors(errors_);
}

std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates) {
  std::size_t best = std::string::npos;
  const std::string* best_word = nullptr;
  for (const auto& c : candidates) {
    std::size_t d = edit_distance(word, c);
    if (d < best) {
      best = d;
      best_word = &c;
    }
  }
  // Allow roughly one typo per three characters, at least one, so "lr_actr" finds "lr_actor".
  const std::size_t allowed = std::max<std::size_t>(1, (word.size() + 1) / 3);
  if (!best_word || best > allowed) return "";
  return "did you mean '" + *best_word + "'?";
}

std::string join(const std::vector<std::string>& words, std::string_view sep) {
  std::string out;
  for (std::size_t i = 0; i < words.size(); ++i) {
    if (i) out += sep;
    out += words[i];
  }
  return out;
}

}  // namespace athletes::config
