#include "common/util/check.h"

#include <cstdio>
#include <cstdlib>

namespace zc {

void CheckFailed(const char* expr, const char* file, int line) {
  std::fprintf(stderr, "internal error: check '%s' failed at %s:%d\n", expr, file, line);
  std::abort();
}

}  // namespace zc
