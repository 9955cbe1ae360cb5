#pragma once
// A peer's figure for a bench: measured now by running the peer's script when the peer is
// installed (Debian's python3-torch, Stable-Baselines3), else a recorded figure printed with its
// date and source — never a typed-in number passed off as measured here.
#include <array>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <optional>
#include <string>

namespace athletes::bench {

struct PeerFigure {
  double value;
  std::string label;  // "measured now" or "recorded DATE, SOURCE"
};

/// The Python that has Debian's packages: $ATHLETES_PYTHON, else /usr/bin/python3 (a python3
/// earlier on PATH, pyenv's say, does not see python3-torch), else python3.
inline std::string python() {
  if (const char* p = std::getenv("ATHLETES_PYTHON")) return p;
  return std::system("test -x /usr/bin/python3") == 0 ? "/usr/bin/python3" : "python3";
}

/// Whether `python -c "import MODULE"` succeeds.
inline bool python_has(const std::string& module) {
  return std::system((python() + " -c 'import " + module + "' >/dev/null 2>&1").c_str()) == 0;
}

/// The script's standard output (standard error discarded), or nullopt if it failed.
inline std::optional<std::string> run_script(const std::string& command) {
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen((command + " 2>/dev/null").c_str(), "r"), pclose);
  if (!pipe) return std::nullopt;
  std::string out;
  std::array<char, 4096> buffer{};
  while (std::fgets(buffer.data(), static_cast<int>(buffer.size()), pipe.get())) out += buffer.data();
  if (pclose(pipe.release()) != 0) return std::nullopt;
  return out;
}

/// The number after `key` on the line of `out` that starts with `line_start`, if there is one.
inline std::optional<double> number_after(const std::string& out, const std::string& line_start, const std::string& key) {
  std::size_t at = 0;
  while (at < out.size()) {
    const std::size_t end = out.find('\n', at);
    const std::string line = out.substr(at, end == std::string::npos ? std::string::npos : end - at);
    if (line.rfind(line_start, 0) == 0) {
      const std::size_t k = line.find(key);
      if (k != std::string::npos) {
        try {
          return std::stod(line.substr(k + key.size()));
        } catch (const std::exception&) {
          return std::nullopt;
        }
      }
    }
    if (end == std::string::npos) break;
    at = end + 1;
  }
  return std::nullopt;
}

}  // namespace athletes::bench
