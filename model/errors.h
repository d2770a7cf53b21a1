#pragma once
/// @file
/// The one exception hierarchy of kneecosim. Mains catch `Error` and map the kind to an exit code:
/// ConfigError -> 2 (bad input), everything else -> 1.

#include <stdexcept>
#include <string>

namespace kneecosim {

/// Base of every error kneecosim throws on purpose.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Bad input: scenario file, key, value or command-line option. Exit status 2.
class ConfigError : public Error {
 public:
  using Error::Error;
};

/// A SUNDIALS call failed; the message names the call and its flag.
class SolverError : public Error {
 public:
  using Error::Error;
};

/// Throws the SolverError of a failed SUNDIALS call of `owner` (e.g. "left_leg"): the call, its
/// flag and the flag's name, the time, and the solver's own last message if any. `flag_name` is
/// the string a *GetReturnFlagName function returned (freed here; may be null).
[[noreturn]] void ThrowSolverCallError(const std::string& owner, const char* call, int flag,
                                       char* flag_name, double t_s,
                                       const std::string& solver_message);

/// A state became NaN or infinite.
class NumericalError : public Error {
 public:
  using Error::Error;
};

/// The co-simulation protocol was broken: a participant missing, late, duplicated or foreign.
class ProtocolError : public Error {
 public:
  using Error::Error;
};

/// A window of the waveform iteration did not converge in cosim.max_iterations (docs/waveform.md: the
/// window, its time span, the iterations and each role's residual).
class ConvergenceError : public Error {
 public:
  using Error::Error;
};

}  // namespace kneecosim
