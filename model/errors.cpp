#include "model/errors.h"

#include <cstdlib>
#include <sstream>

namespace kneecosim {

void ThrowSolverCallError(const std::string& owner, const char* call, int flag, char* flag_name,
                          double t_s, const std::string& solver_message) {
  std::ostringstream message;
  message << owner << ": " << call << " failed with flag " << flag << " ("
          << (flag_name != nullptr ? flag_name : "?") << ") at t = " << t_s;
  if (!solver_message.empty()) message << ": " << solver_message;
  std::free(flag_name);
  throw SolverError(message.str());
}

}  // namespace kneecosim
