// Shared pieces of the libFuzzer targets (fuzz/*.cc).
//
// The contract every target checks: a parser answers bad input with std::invalid_argument or
// std::runtime_error and nothing else. Any other exception escapes LLVMFuzzerTestOneInput (libFuzzer reports
// it as a crash: "deadly signal" after std::terminate), and a broken property (an accepted input that does
// not round-trip) aborts through FUZZ_CHECK with a message on stderr. ASan / UBSan, libFuzzer's -timeout and
// -rss_limit_mb catch the rest.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <stdexcept>
#include <string>

#define FUZZ_CHECK(cond, what)                                                                 \
  do {                                                                                         \
    if (!(cond)) {                                                                             \
      std::fprintf(stderr, "FUZZ_CHECK failed at %s:%d: %s (%s)\n", __FILE__, __LINE__, #cond, \
                   std::string(what).c_str());                                                 \
      std::abort();                                                                            \
    }                                                                                          \
  } while (0)

namespace moeps_fuzz {

inline std::string AsText(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

// With MOEPS_FUZZ_VERBOSE set, every rejection's message goes to stderr (to check what a corpus file hits).
inline void Rejected(const std::exception& e) {
  static const bool verbose = std::getenv("MOEPS_FUZZ_VERBOSE") != nullptr;
  if (verbose) std::fprintf(stderr, "rejected: %s\n", e.what());
}

// Runs f(); returns true if it returned normally, false if it threw one of the two expected answers to bad
// input. Any other exception propagates (a finding).
template <typename F>
bool Accepts(F&& f) {
  try {
    f();
    if (std::getenv("MOEPS_FUZZ_VERBOSE")) std::fprintf(stderr, "accepted\n");
    return true;
  } catch (const std::invalid_argument& e) {
    Rejected(e);
    return false;
  } catch (const std::runtime_error& e) {
    Rejected(e);
    return false;
  }
}

}  // namespace moeps_fuzz
