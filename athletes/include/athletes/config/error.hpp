#pragma once
#include <stdexcept>
#include <string>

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
