// The commands of `moeps` besides train and eval (commands.cc), with their parsed options.
#pragma once

#include <cstdint>
#include <string>

namespace moeps::cli {

struct OptimizeOptions {
  std::string function = "rosenbrock";  // sphere | rosenbrock
  int dim = 10;
  std::int64_t seed = 0;
  std::int64_t budget = 100000;
  bool has_target = false;
  double target = 0;  // default: 1e-8 (sphere), 1e-6 (rosenbrock)
  double sigma0 = 1.0, kl = 0.2;
  std::string solver = "exact";
  std::string out;  // empty: no files
};

struct ValidateOptions {
  std::string model, json;  // empty: a random mixture / no JSON
  std::int64_t seed = 0;
};

struct DemoOptions {
  std::string out = "out/demo";
  std::int64_t seed = 0;
};

int CmdOptimize(const OptimizeOptions& o);
int CmdValidate(const ValidateOptions& o);
int CmdDemo(const DemoOptions& o);
int CmdBackends();

}  // namespace moeps::cli
