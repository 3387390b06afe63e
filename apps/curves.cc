// `moeps curves`: several runs' learning curves on one axis (curves.h).
#include "curves.h"

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "cli.h"
#include "moeps/common/check.h"
#include "moeps/common/files.h"
#include "moeps/common/numbers.h"
#include "moeps/objectives/diskill/trainer.h"
#include "moeps/objectives/hireps_trainer.h"
#include "moeps/objectives/ladips_trainer.h"
#include "moeps/objectives/svsl/config.h"
#include "plots.h"

namespace moeps::cli {

namespace {

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) {
    if (!cell.empty() && cell.back() == '\r') cell.pop_back();
    cells.push_back(cell);
  }
  if (!line.empty() && line.back() == ',') cells.emplace_back();  // a trailing empty cell
  return cells;
}

bool IsFile(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

}  // namespace

CurveRun ReadCurveRun(const std::string& dir, const std::string& column) {
  CurveRun run;
  run.dir = dir;
  const std::string path = dir + "/metrics.csv";
  std::istringstream in(ReadTextFile(path));
  std::string line;
  MOEPS_REQUIRE(static_cast<bool>(std::getline(in, line)), path, "(empty)", "must start with a header line");
  const std::vector<std::string> names = SplitCsvLine(line);
  auto index = [&](const std::string& name) {
    for (std::size_t i = 0; i < names.size(); ++i)
      if (names[i] == name) return static_cast<int>(i);
    ThrowInvalid(path + " column", "'" + name + "'", "is not in the header (columns: " + JoinNames(names) + ")");
  };
  const int xi = index("env_samples"), yi = index(column), ii = index("iteration");
  int line_no = 1;
  double last_x = -std::numeric_limits<double>::infinity();
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    const std::vector<std::string> cells = SplitCsvLine(line);
    const std::string where = path + ":" + std::to_string(line_no);
    MOEPS_REQUIRE(cells.size() == names.size(), where, std::to_string(cells.size()) + " cells",
                  "must have one cell per header column (" + std::to_string(names.size()) + ")");
    const double x = ParseDouble(where + " env_samples", cells[static_cast<std::size_t>(xi)]);
    MOEPS_REQUIRE(x >= last_x, where + " env_samples", x,
                  "must not decrease (the previous row has " + FormatDouble(last_x) + ")");
    last_x = x;
    run.last_samples = x;
    run.last_iteration = static_cast<long>(ParseDouble(where + " iteration", cells[static_cast<std::size_t>(ii)]));
    const std::string& cell = cells[static_cast<std::size_t>(yi)];
    if (cell.empty()) continue;  // a row without this value (e.g. no test-set evaluation at this iteration)
    run.samples.push_back(x);
    run.values.push_back(ParseDouble(where + " " + column, cell));
  }
  MOEPS_REQUIRE(!run.samples.empty(), path + " column " + column, "(no values)",
                "must hold a value in some row (for test_reward: train with --eval-every N > 0)");
  const std::string config_path = dir + "/config.txt";
  if (IsFile(config_path)) {
    const std::string text = ReadTextFile(config_path);
    if (text.rfind(HirepsConfig::kHeader, 0) == 0) {
      HirepsConfig config;
      config.ApplyText(text, config_path);
      run.total_iterations = config.iterations;
    } else if (text.rfind(LadipsConfig::kHeader, 0) == 0) {
      LadipsConfig config;
      config.ApplyText(text, config_path);
      run.total_iterations = config.iterations;
    } else if (text.rfind(DiskillConfig::kHeader, 0) == 0) {
      DiskillConfig config;
      config.ApplyText(text, config_path);
      run.total_iterations = config.iterations;
    } else {
      SvslConfig config;
      SvslRunSettings settings;  // the run's own keys (threads, seed, ...) in the same file
      config.ApplyText(text, config_path, &settings);
      run.total_iterations = config.total_iterations();
    }
  }
  return run;
}

CurveBand AggregateCurves(const std::vector<CurveRun>& runs, double x_max, int points) {
  MOEPS_REQUIRE(!runs.empty(), "runs", "(none)", "must hold at least one run");
  MOEPS_REQUIRE(std::isfinite(x_max) && x_max > 0.0, "x_max", x_max, "must be finite and > 0");
  MOEPS_REQUIRE(points >= 2 && points <= 100000, "points", points, "must be in [2, 100000]");
  const double kNan = std::numeric_limits<double>::quiet_NaN();
  CurveBand b;
  std::vector<double> at;
  for (int k = 0; k < points; ++k) {
    const double x = x_max * k / (points - 1);
    at.clear();
    for (const CurveRun& r : runs) {
      const std::vector<double>& xs = r.samples;
      if (xs.empty() || x < xs.front() || x > xs.back()) continue;
      // The first row at or after x; equal samples (several rows at one count) take the last of them.
      std::size_t j = static_cast<std::size_t>(std::upper_bound(xs.begin(), xs.end(), x) - xs.begin());
      if (j == xs.size() || j == 0) {
        at.push_back(j == 0 ? r.values.front() : r.values.back());
        continue;
      }
      const double x0 = xs[j - 1], x1 = xs[j];
      const double t = x1 > x0 ? (x - x0) / (x1 - x0) : 1.0;
      at.push_back(r.values[j - 1] + t * (r.values[j] - r.values[j - 1]));
    }
    const int n = static_cast<int>(at.size());
    double mean = kNan, two_se = kNan;
    if (n >= 1) {
      double s = 0.0;
      for (double v : at) s += v;
      mean = s / n;
    }
    if (n >= 2) {
      double ss = 0.0;
      for (double v : at) ss += (v - mean) * (v - mean);
      two_se = 2.0 * std::sqrt(ss / (n - 1)) / std::sqrt(static_cast<double>(n));
    }
    b.x.push_back(x);
    b.mean.push_back(mean);
    b.two_se.push_back(two_se);
    b.runs.push_back(n);
  }
  return b;
}

int CmdCurves(const CurvesOptions& o) {
  std::vector<CurveRun> runs;
  for (const std::string& dir : o.runs) runs.push_back(ReadCurveRun(dir, o.column));
  double x_max = o.x_max;
  if (x_max <= 0.0)
    for (const CurveRun& r : runs) x_max = std::max(x_max, r.samples.back());
  MOEPS_REQUIRE(x_max > 0.0, "--x-max", x_max, "must be > 0 (every run's last value is at 0 samples)");
  const CurveBand band = AggregateCurves(runs, x_max, o.points);

  MakeDirectories(o.out);
  std::ostringstream csv;
  csv << "env_samples,mean,two_se,runs\n";
  for (std::size_t k = 0; k < band.x.size(); ++k)
    csv << FormatDouble(band.x[k]) << "," << (std::isfinite(band.mean[k]) ? FormatDouble(band.mean[k]) : "") << ","
        << (std::isfinite(band.two_se[k]) ? FormatDouble(band.two_se[k]) : "") << "," << band.runs[k] << "\n";
  WriteFileAtomically(o.out + "/curves.csv", csv.str());

  nlohmann::ordered_json j;
  j["column"] = o.column;
  j["x_max"] = x_max;
  j["runs"] = nlohmann::ordered_json::array();
  std::printf("curves: %s against env_samples, %zu run(s), x axis [0, %s]\n", o.column.c_str(), runs.size(),
              FormatDouble(x_max).c_str());
  std::printf("  %-40s %12s %14s %12s %16s\n", "run", "last value", "env_samples", "iteration", "share of budget");
  std::vector<std::pair<std::vector<double>, std::vector<double>>> lines;
  for (const CurveRun& r : runs) {
    nlohmann::ordered_json e;
    e["dir"] = r.dir;
    e["last_value"] = r.values.back();
    e["last_value_samples"] = r.samples.back();
    e["env_samples"] = r.last_samples;
    e["iteration"] = r.last_iteration;
    std::string share = "(no config)";
    if (r.total_iterations > 0) {
      e["total_iterations"] = r.total_iterations;
      const double f = static_cast<double>(r.last_iteration) / static_cast<double>(r.total_iterations);
      e["share_of_iterations"] = f;
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.1f %%", 100.0 * f);
      share = buf;
    }
    j["runs"].push_back(e);
    std::printf("  %-40s %12.4f %14.0f %12ld %16s\n", r.dir.c_str(), r.values.back(), r.last_samples, r.last_iteration,
                share.c_str());
    lines.emplace_back(r.samples, r.values);
  }
  WriteFileAtomically(o.out + "/curves.json", j.dump(2) + "\n");
  const std::string title = o.column + ", " + std::to_string(runs.size()) + " run(s): mean +- 2 standard errors";
  PlotCurveBand(o.out + "/curves", band.x, band.mean, band.two_se, lines, x_max, title, "environment samples",
                o.column);
  std::printf("results in %s/: curves.csv, curves.json, curves.png, curves.svg\n", o.out.c_str());
  return kExitOk;
}

}  // namespace moeps::cli
