#pragma once
// Which recorded transition follows which: the row whose state x is the state x' another row
// reached, in the same episode. What a multi-step (rollout) loss rolls a model along.
#include <ATen/core/Tensor.h>

#include "athletes/transition_buffer.hpp"

namespace athletes {

/// For each row r of `data`, the nearest later row whose x is the x' r reached (the episode's
/// next step; an earlier one where no later row has it: rows drawn out of order), or −1: r terminated, its episode was cut (truncation, an auto-reset, the end of the
/// data) or the next row was not recorded. States match where they agree in float32 (every digit
/// a continuous state's next step could share with another by chance, none a recomputed step
/// loses). Several environments' rows may interleave in any way. [n] long, on the host.
at::Tensor successor_rows(const Transitions& data);

}  // namespace athletes
