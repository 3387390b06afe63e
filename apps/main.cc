// The moeps executable: everything is in moeps::app::Run (apps/app.cc).
#include <malloc.h>

#include "app.h"

int main(int argc, char** argv) {
  // Keep freed memory in the process: every step allocates its feature and normal-equation matrices
  // afresh, and glibc would otherwise return them to the kernel and page-fault them back in (measured at
  // 30-37 % of a step's time; bench/RESULTS.md). Library users with many steps may want the same.
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
  return moeps::app::Run(argc, argv);
}
