#pragma once
// What every classic-control model (the *_dynamics.hpp headers) is made of, without torch: so a
// program that only simulates -- a deployed policy's test bench (examples/deploy) -- needs
// nothing beyond the standard library.
#include <cstdint>

#include "environments/classic/pcg64.hpp"

namespace athletes::classic {

struct Outcome {
  double reward;
  bool terminated;
};

/// For models whose raw state already is (q, q̇) in that order: the conversions are copies.
template <class State, int Size>
struct GeneralizedStateLayout {
  static void to_generalized(const State& st, double* x) {
    for (int k = 0; k < Size; ++k) x[k] = st.s[k];
  }
  static void from_generalized(const double* x, State& st) {
    for (int k = 0; k < Size; ++k) st.s[k] = x[k];
  }
};

}  // namespace athletes::classic
