#pragma once
#include <stdexcept>
#include <string>
#include <vector>

#include "athletes/config/node.hpp"

namespace athletes::config {

/// A bad configuration: names where (file:line:col), which key (dotted path) and what was expected.
/// The command line turns it into exit code 2 and runs nothing.
class ConfigError : public std::runtime_error {
 public:
  ConfigError(const Mark& mark, std::string path, std::string problem);
  const std::string& path() const { return path_; }
  const std::string& problem() const { return problem_; }
  const Mark& mark() const { return mark_; }

 private:
  Mark mark_;
  std::string path_;
  std::string problem_;
};

/// Several ConfigErrors at once: a config with several mistakes reports all of them. It is itself
/// the first of them (mark, path, problem); what() lists every one, a line each.
class ConfigErrors : public ConfigError {
 public:
  explicit ConfigErrors(std::vector<ConfigError> errors);
  const std::vector<ConfigError>& errors() const { return errors_; }

 private:
  std::vector<ConfigError> errors_;
};

/// While one is alive on this thread, decoding records a field's error and goes on with the next
/// field instead of throwing, so one pass finds every mistake; throw_if_any() then reports them.
/// Collectors nest: the innermost one collects.
class ErrorCollector {
 public:
  ErrorCollector();
  ~ErrorCollector();
  ErrorCollector(const ErrorCollector&) = delete;
  ErrorCollector& operator=(const ErrorCollector&) = delete;

  static ErrorCollector* active();
  void add(const ConfigError& error);
  /// Throws the one error found as itself, several as ConfigErrors; nothing when none.
  void throw_if_any() const;

 private:
  std::vector<ConfigError> errors_;
  ErrorCollector* outer_;
};

/// Runs `decode_one`; under an ErrorCollector a ConfigError it throws is recorded instead.
template <class F>
void collecting(F&& decode_one) {
  ErrorCollector* c = ErrorCollector::active();
  if (!c) return decode_one();
  try {
    decode_one();
  } catch (const ConfigError& e) {
    c->add(e);
  }
}

/// What a config's `std::optional<config::Invalid> invalid() const` reports when its fields are
/// fine one by one but not together: the key to point at, and the problem. The registry turns it
/// into a ConfigError at that key's place in the file.
struct Invalid {
  std::string key;
  std::string problem;
};

/// "did you mean 'x'?" for the closest candidate within a small edit distance, else "".
std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates);
/// "a, b, c"
std::string join(const std::vector<std::string>& words, std::string_view sep = ", ");

}  // namespace athletes::config
