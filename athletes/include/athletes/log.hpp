#pragma once
#include <filesystem>
#include <memory>
#include <string>

namespace spdlog {
class logger;
}

namespace athletes {

/// The process logger: console (stderr) plus, once a run directory exists, its log file.
std::shared_ptr<spdlog::logger> logger();
/// "trace", "debug", "info", "warn", "error", "off"; throws std::invalid_argument otherwise.
void set_log_level(const std::string& level);
void add_log_file(const std::filesystem::path& file);

}  // namespace athletes
