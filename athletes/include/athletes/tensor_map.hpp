#pragma once
// Named tensors: the state of a component (parameters, optimizer moments, RNG and counters),
// saved into checkpoints. Scalars are 0-dim tensors; raw bytes are uint8 tensors.
#include <ATen/core/Tensor.h>

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>

namespace athletes {

using TensorMap = std::map<std::string, at::Tensor>;

/// Writes atomically: a temporary file beside `file` is written, flushed to disk and renamed,
/// so a crash or kill leaves either the old file or the new one, never a torn one.
void save_tensor_map(const TensorMap& map, const std::filesystem::path& file);
/// Throws std::runtime_error on a truncated or foreign file.
TensorMap load_tensor_map(const std::filesystem::path& file);

/// The layout of a run's checkpoints (named keys; the runner owns the rollout). Checkpoints carry
/// it as `checkpoint_format`; one of another layout is refused, not half-loaded.
inline constexpr std::int64_t kCheckpointFormat = 2;
/// load_tensor_map() of a run's checkpoint, refused with a message when its layout differs.
TensorMap load_checkpoint(const std::filesystem::path& file);

/// Writes text atomically, as above.
void write_file_atomically(const std::filesystem::path& file, const std::string& content);

/// Looks up `key`, with a clear error naming the missing key.
const at::Tensor& require(const TensorMap& map, const std::string& key);

}  // namespace athletes
