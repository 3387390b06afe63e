// Helpers shared by the benchmarks in bench/ (not part of the library): argument parsing, medians, and the reacher-like reward used to make realistic sample sets.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "moeps/common/json.h"
#include "moeps/common/numbers.h"
#include "moeps/models/random.h"
#include "moeps/common/check.h"

namespace moeps::bench::util {

struct BenchArgs {
  std::string json;  // empty: no JSON
  int repeats = 0;
};

// --json FILE, --repeats N (N >= 1); anything else is a std::invalid_argument naming it.
inline BenchArgs ParseBenchArgs(const std::vector<std::string>& args, const std::string& bench, int default_repeats) {
  BenchArgs out;
  out.repeats = default_repeats;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if ((a == "--json" || a == "--repeats") && i + 1 >= args.size()) ThrowInvalid(a, "(missing)", "needs a value");
    if (a == "--json") {
      out.json = args[++i];
      if (out.json.empty()) ThrowInvalid("--json", "''", "needs a file name");
    } else if (a == "--repeats") {
      out.repeats = ParseInteger<int>("--repeats", args[++i], 1, 1000000);
    } else {
      ThrowInvalid("bench " + bench + " argument", "'" + a + "'", "unknown (allowed: --json FILE, --repeats N)");
    }
  }
  return out;
}

// How many calls of f make one timed sample last about min_seconds (f is run once to measure it).
inline int CallsFor(const std::function<void()>& f, double min_seconds) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return s >= min_seconds ? 1 : static_cast<int>(min_seconds / std::max(s, 1e-8)) + 1;
}

inline double Median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

inline std::string Format(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

// JSON files of the benchmarks go through common/json.h (moeps::Json, WriteJsonAtomically): valid JSON, one
// number format, NaN and Inf as null.

// A reacher-like reward (paper App. C.1 without the obstacles): d links of total length 10 whose end effector
// should reach the target c[0..1], minus the squared joint angles; for m > 2 the extra context entries pull
// the first joints (a stand-in for task parameters such as a ball's velocity). Smooth but not quadratic.
inline double ReacherLikeReward(const Eigen::Ref<const Eigen::VectorXd>& c,
                                const Eigen::Ref<const Eigen::VectorXd>& theta) {
  const Eigen::Index d = theta.size();
  const double link = 10.0 / static_cast<double>(d);
  double phi = 0, x = 0, y = 0, angles = 0;
  for (Eigen::Index i = 0; i < d; ++i) {
    phi += theta(i);
    x += link * std::cos(phi);
    y += link * std::sin(phi);
    angles += theta(i) * theta(i);
  }
  double r = -2.0 * ((x - c(0)) * (x - c(0)) + (y - c(1)) * (y - c(1))) - angles;
  for (Eigen::Index j = 2; j < c.size(); ++j) {
    const double e = theta(j - 2) - 0.3 * c(j);
    r -= 0.5 * e * e;
  }
  return r;
}

// n contexts (m >= 2) of one component, around the middle of the reacher's target box [4.5, 7] x [-6, 6].
inline Eigen::MatrixXd ReacherContexts(int n, int m, Rng& rng) {
  Eigen::MatrixXd c = rng.StandardNormal(n, m);
  c.col(0) = (c.col(0) * 0.4).array() + 5.75;
  c.col(1) *= 1.5;
  for (int j = 2; j < m; ++j) c.col(j) *= 0.5;
  return c;
}

}  // namespace moeps::bench::util
