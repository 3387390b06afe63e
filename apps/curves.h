// `moeps curves`: learning curves of several runs (e.g. seeds) of one task on one axis, as the papers plot them:
// the mean over runs of a metrics.csv column (default test_reward, the whole model on the fixed test contexts)
// against environment samples, with a band of two standard errors, and each run as a thin line.
#pragma once

#include <string>
#include <vector>

namespace moeps::cli {

struct CurvesOptions {
  std::vector<std::string> runs;       // run directories (each with metrics.csv; config.txt for the budget share)
  std::string column = "test_reward";  // a numeric column of metrics.csv
  std::string out;                     // output directory
  double x_max = 0.0;                  // the x axis' end in environment samples; 0: the largest run's samples
  int points = 200;                    // grid points of the mean curve, in [2, 100000]
};

// One run's curve: the rows of metrics.csv whose `column` cell is not empty.
struct CurveRun {
  std::string dir;
  std::vector<double> samples, values;  // env_samples and the column, in file order (samples non-decreasing)
  long last_iteration = 0;              // the iteration of metrics.csv's last row
  long total_iterations = -1;           // the config's budget (config.txt); -1 when the run has no config.txt
  double last_samples = 0.0;            // env_samples of metrics.csv's last row
};

// Reads dir/metrics.csv (and dir/config.txt if present). Throws std::invalid_argument naming the file, the line
// and the column for a missing column, a malformed or non-finite number, decreasing env_samples, or no row with
// a value.
CurveRun ReadCurveRun(const std::string& dir, const std::string& column);

// The mean curve on x_k = x_max k / (points - 1): at each x_k the runs whose curve spans it (first to last
// sample), each interpolated linearly between its rows; two_se = 2 sd / sqrt(n) (sd with n - 1) for n >= 2, else
// NaN; mean NaN where no run spans x_k.
struct CurveBand {
  std::vector<double> x, mean, two_se;
  std::vector<int> runs;
};
CurveBand AggregateCurves(const std::vector<CurveRun>& runs, double x_max, int points);

// Writes out/curves.csv (env_samples, mean, two_se, runs), out/curves.json (each run's last value, samples,
// iterations and budget share) and out/curves.png/.svg; prints a table. Returns the exit code.
int CmdCurves(const CurvesOptions& o);

}  // namespace moeps::cli
