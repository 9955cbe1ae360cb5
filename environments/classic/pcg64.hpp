#pragma once
// NumPy's default generator, reproduced bit for bit so that `reset(seed)` gives Gymnasium's
// initial states: SeedSequence (entropy mixing) feeding PCG64 (XSL-RR 128/64), and
// Generator.uniform's `low + (high - low) * (next_u64 >> 11) * 2^-53`.
#include <array>
#include <cstdint>

namespace athletes::classic {

class Pcg64 {
 public:
  Pcg64() { seed(0); }
  explicit Pcg64(std::uint64_t seed_value) { seed(seed_value); }

  /// As `np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed_value)))`.
  void seed(std::uint64_t seed_value);
  std::uint64_t next_u64();
  double next_double() { return static_cast<double>(next_u64() >> 11) * (1.0 / 9007199254740992.0); }
  double uniform(double low, double high) { return low + (high - low) * next_double(); }

  /// The raw 128-bit state and increment (for checkpoints).
  std::array<std::uint64_t, 4> state() const;
  void set_state(const std::array<std::uint64_t, 4>& s);

 private:
  unsigned __int128 state_ = 0;
  unsigned __int128 increment_ = 0;
};

}  // namespace athletes::classic
