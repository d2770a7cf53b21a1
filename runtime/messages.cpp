#include "runtime/messages.h"

namespace kneecosim {

std::string RoleName(Role role) {
  switch (role) {
    case Role::kLeftLeg:
      return "left_leg";
    case Role::kRightLeg:
      return "right_leg";
    case Role::kCrank:
      return "crank";
  }
  return "unknown";
}

}  // namespace kneecosim
