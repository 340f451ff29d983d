// Invariant checks and the user-facing error type.
//
// ZC_CHECK guards programmer invariants: a failure is a bug and aborts with its location.
// zc::Error is for bad input (files, flags, network peers): it carries a message that names the
// source, and the CLI turns it into "error: ..." and exit status 1.
#pragma once

#include <stdexcept>
#include <string>

namespace zc {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

[[noreturn]] void CheckFailed(const char* expr, const char* file, int line);

}  // namespace zc

#define ZC_CHECK(cond)                                         \
  do {                                                         \
    if (!(cond)) ::zc::CheckFailed(#cond, __FILE__, __LINE__); \
  } while (0)
