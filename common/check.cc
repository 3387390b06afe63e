#include "moeps/common/check.h"

#include <cstdio>
#include <cstdlib>

namespace moeps::internal {

void CheckFailed(const char* file, int line, const char* expr, const std::string& msg) {
  std::fprintf(stderr, "moeps: internal check failed at %s:%d: %s (%s)\n", file, line, expr, msg.c_str());
  std::fflush(stderr);
  std::abort();
}

}  // namespace moeps::internal
