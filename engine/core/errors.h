#pragma once
//! The typed error hierarchy of the engine. Every error carries the process
//! exit code documented in the README (sysexits.h values), so that `main` can
//! map any failure to its code without knowing where it came from.

#include <stdexcept>
#include <string>

namespace scales {

enum class ExitCode : int {
  ok = 0,
  usage = 64,         // EX_USAGE: bad command line
  data = 65,          // EX_DATAERR: bad input data (mesh, proxy, region file)
  no_input = 66,      // EX_NOINPUT: an input file is missing or unreadable
  internal = 70,      // EX_SOFTWARE: internal error, too many failed regions
  cannot_create = 73, // EX_CANTCREAT: the output cannot be written
  interrupted = 75,   // EX_TEMPFAIL: SIGINT / SIGTERM
  config = 78,        // EX_CONFIG: bad configuration
};

//! Base of every error the engine reports to the user.
class Error : public std::runtime_error {
public:
  Error(ExitCode code, const std::string& message) : std::runtime_error(message), code_(code) {}
  ExitCode code() const noexcept { return code_; }
  int exit_code() const noexcept { return static_cast<int>(code_); }

private:
  ExitCode code_;
};

//! Bad command line (exit 64).
struct UsageError : Error {
  explicit UsageError(const std::string& m) : Error(ExitCode::usage, m) {}
};
//! Bad input data: a mesh, proxy or attribute file that cannot be used (exit 65).
struct InvalidInput : Error {
  explicit InvalidInput(const std::string& m) : Error(ExitCode::data, m) {}
};
//! An input file that does not exist or cannot be opened (exit 66).
struct MissingFile : Error {
  explicit MissingFile(const std::string& m) : Error(ExitCode::no_input, m) {}
};
//! An internal invariant or solver failure (exit 70).
struct InternalError : Error {
  explicit InternalError(const std::string& m) : Error(ExitCode::internal, m) {}
};
//! The output cannot be written (exit 73).
struct CannotWrite : Error {
  explicit CannotWrite(const std::string& m) : Error(ExitCode::cannot_create, m) {}
};
//! The run was interrupted by a signal (exit 75).
struct Interrupted : Error {
  explicit Interrupted(const std::string& m) : Error(ExitCode::interrupted, m) {}
};
//! Bad configuration: unknown key, wrong type, out-of-range value (exit 78).
struct ConfigError : Error {
  explicit ConfigError(const std::string& m) : Error(ExitCode::config, m) {}
};

}  // namespace scales
