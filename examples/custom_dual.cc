// Your own DualProblem, solved by every backend this build of moeps has (exact Newton always; NLopt and Ipopt
// when they were found at build time). The solvers know nothing about distributions: they minimise a smooth
// convex function of a few multipliers on a box and back off where Evaluate() returns false.
#include <cmath>
#include <cstdio>
#include <vector>

#include <moeps/solvers/solver.h>

// f(x) = x + 4 / x on x > 0: minimum at x = 2, f = 4. Outside the domain (x <= 0) Evaluate says so.
class MyDual : public moeps::DualProblem {
 public:
  int NumVariables() const override { return 1; }
  bool Evaluate(const double* x, double* value, double* gradient) const override {
    if (!(x[0] > 0)) return false;
    *value = x[0] + 4.0 / x[0];
    if (gradient) gradient[0] = 1.0 - 4.0 / (x[0] * x[0]);
    return true;
  }
  bool SecondDerivative(const double* x, int, double* d2) const override {
    if (!(x[0] > 0)) return false;
    *d2 = 8.0 / (x[0] * x[0] * x[0]);
    return true;
  }
  std::string VariableName(int) const override { return "eta"; }
};

int main() {
  const MyDual problem;
  int failures = 0;
  for (moeps::SolverBackend backend : moeps::AvailableBackends()) {
    moeps::SolverOptions options;
    options.backend = backend;
    std::vector<double> x;  // empty: start from problem.InitialPoint() (1)
    const moeps::SolverSummary s = moeps::SolveDual(problem, options, &x);
    const bool ok = s.IsUsable() && std::abs(x[0] - 2.0) < 1e-6 && std::abs(s.value - 4.0) < 1e-9;
    std::printf("%-6s x = %.9f  f = %.12f  %s  %s\n", moeps::ToString(backend).c_str(), x[0], s.value,
                s.BriefReport().c_str(), ok ? "OK" : "FAILED");
    failures += ok ? 0 : 1;
  }
  std::printf("custom_dual: %zu backends, %s\n", moeps::AvailableBackends().size(), failures ? "FAILED" : "OK");
  return failures ? 1 : 0;
}
