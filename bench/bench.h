// Benchmarks run by `moeps bench <name>` (bench/*.cc, compiled into the moeps executable).
// Each prints a table, optionally writes JSON (--json FILE), and returns a process exit code
// (non-zero if a benchmark's own success check failed).
#pragma once

#include <string>
#include <vector>

namespace moeps::bench {

// moeps bench duals [--json FILE] [--repeats N]: backend x problem table of dual solves.
int RunDuals(const std::vector<std::string>& args);
// moeps bench step [--json FILE] [--repeats N]: cost breakdown (fit / dual / update) of whole steps at the
// paper sizes, with the bare linear-algebra floor of the fit measured in the same run.
int RunStep(const std::vector<std::string>& args);
// moeps bench reacher-optimum [--grid G] [--starts S] [--budget EVALS] [--model FILE] [--json FILE]: the planar
// reacher's per-context reward optimum (how close to the target a reward-maximising policy gets).
int RunReacherOptimum(const std::vector<std::string>& args);
// moeps bench rollouts [--task NAME] [--threads N] [--episodes E] [--repeats R] [--json FILE]: episodes/s and
// MuJoCo steps/s of a simulated task against a bare mj_step loop on the same model, and 1 -> N thread scaling.
int RunRollouts(const std::vector<std::string>& args);
// moeps bench kernels [--json FILE] [--repeats N]: the kernels of models/kernels.h per copy (baseline, AVX2)
// against the Eigen code doing the same work, and the copies' results compared bit for bit.
int RunKernels(const std::vector<std::string>& args);
// moeps bench nets [--json FILE] [--repeats N]: one training step (forward, backward of a mean-squared loss,
// gradient clipping, Adam) of models/mlp.h's Mlp at the Di-SkilL network sizes, its floating-point work and
// GFLOP/s, against the same step written with plain Eigen products and Eigen's tanh, timed alternately.
int RunNets(const std::vector<std::string>& args);
// moeps bench projection [--json FILE] [--repeats N]: the KL trust-region projection (objectives/kl_projection.h),
// forward and backward, at the Di-SkilL sizes for each dual solver (exact, NLopt, NLopt started as the reference).
int RunProjection(const std::vector<std::string>& args);

}  // namespace moeps::bench
