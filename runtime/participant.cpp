#include "runtime/participant.h"

#include <cmath>

#include "fmt/format.h"
#include "model/errors.h"

namespace kneecosim {

void CheckFiniteState(Role role, std::int64_t step, double t_s, std::span<const double> state) {
  for (std::size_t i = 0; i < state.size(); ++i) {
    if (!std::isfinite(state[i])) {
      throw NumericalError(fmt::format("{}: state[{}] = {} at step {} (t = {} s) is not finite",
                                       RoleName(role), i, state[i], step, t_s));
    }
  }
}

}  // namespace kneecosim
