// The exception family of cffdi.
//
// Library code never aborts: a precondition that a caller can violate is checked with
// CFFDI_CHECK, which throws cffdi::InvalidArgument; a computation that cannot be carried
// out on valid input throws cffdi::Error. The Python bindings translate both into
// cffdi.CffdiError (a ValueError). Hot real-time loops return a status instead of throwing
// (see the perception and planner headers).
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace cffdi {

// A caller passed a value that violates a documented precondition.
class InvalidArgument : public std::invalid_argument {
 public:
  explicit InvalidArgument(const std::string& what) : std::invalid_argument(what) {}
};

// Valid input, but the computation failed (for example a numerical breakdown).
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace cffdi

// Throws cffdi::InvalidArgument with a message built from stream insertions, e.g.
//   CFFDI_CHECK(dt > 0, "dt must be positive, got " << dt);
#define CFFDI_CHECK(condition, message)                  \
  do {                                                   \
    if (!(condition)) {                                  \
      std::ostringstream cffdi_check_stream_;            \
      cffdi_check_stream_ << message;                    \
      throw ::cffdi::InvalidArgument(cffdi_check_stream_.str()); \
    }                                                    \
  } while (false)
