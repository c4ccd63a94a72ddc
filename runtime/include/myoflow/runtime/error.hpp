#pragma once
// myoflow::Error: what setup and tooling throw. The message names what was attempted, where,
// and what to do; the exit code says to a supervisor why a process stopped.

#include <stdexcept>
#include <string>

#include <fmt/format.h>

namespace myoflow {

/// Process exit codes (sysexits.h values, so shells and supervisors read them alike).
enum class Exit : int {
  ok = 0,             // clean stop: end of input or SIGINT/SIGTERM
  usage = 64,         // bad parameters or command line
  data = 65,          // input data unusable
  unavailable = 69,   // a service is missing: RouDi not running, DDS domain not creatable
  tempfail = 75,      // a service went away mid-run (RouDi died): start this process again
  software = 70,      // internal error: a bug
  config = 78,        // configuration inconsistent, e.g. a type larger than the shared-memory pools
};

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what, Exit code = Exit::software)
      : std::runtime_error(what), code_(code) {}
  template <class... Args>
  Error(Exit code, fmt::format_string<Args...> f, Args&&... args)
      : std::runtime_error(fmt::format(f, std::forward<Args>(args)...)), code_(code) {}
  Exit code() const noexcept { return code_; }

 private:
  Exit code_;
};

}  // namespace myoflow
