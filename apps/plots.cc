#include "plots.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <Eigen/Eigenvalues>

#include "cli.h"
#include "moeps/common/check.h"

namespace moeps::cli {

std::string GnuplotString(const std::string& s) {
  MOEPS_REQUIRE(s.find_first_of("\n\r") == std::string::npos, "gnuplot string", "'" + s + "'",
                "must not contain a line break");
  std::string out = "'";
  for (char c : s) out += (c == '\'') ? std::string("''") : std::string(1, c);
  return out + "'";
}

namespace {

std::string Q(const std::string& s) { return GnuplotString(s); }

// A gnuplot double-quoted string (for titles with line breaks: "\n" breaks the line).
std::string QQ(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '\\' || c == '"') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out += c;
  }
  return out + "\"";
}

std::string Num(double v) {
  if (std::isnan(v)) return "NaN";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

// The terminals this gnuplot offers, asked once (`gnuplot -e "set terminal"`). Without gnuplot nothing is
// cached, and the script assumes pngcairo + svg (it is meant to be run later, where gnuplot exists).
struct Terminals {
  bool pngcairo = true;
  bool svg = true;
};

Terminals DetectTerminals() {
  static bool known = false;
  static Terminals cached;
  if (known) return cached;
  std::string listing;
  if (RunProgram({"gnuplot", "-e", "set terminal"}, &listing) < 0) return Terminals{};  // no gnuplot
  auto has = [&](const std::string& term) {
    std::istringstream in(listing);
    std::string line;
    while (std::getline(in, line)) {
      std::istringstream words(line);
      std::string first;
      if (words >> first && first == term) return true;
    }
    return false;
  };
  cached.pngcairo = has("pngcairo");
  cached.svg = has("svg");
  known = true;
  return cached;
}

void MakeParentDirectory(const std::string& out_prefix) {
  MOEPS_REQUIRE(!out_prefix.empty() && out_prefix.back() != '/', "out_prefix", "'" + out_prefix + "'",
                "must name a file prefix (not empty, not a directory)");
  const size_t slash = out_prefix.find_last_of('/');
  if (slash != std::string::npos && slash > 0) MakeDirectories(out_prefix.substr(0, slash));
}

// Writes <prefix>.gp drawing `body` (which starts from `reset`) once into <prefix>.png and once into
// <prefix>.svg, and runs it.
bool Render(const std::string& prefix, const std::string& body, int width, int height) {
  const Terminals t = DetectTerminals();
  std::ostringstream s;
  Q(prefix);  // throws for a line break before the path reaches the comment line below
  s << "# moeps picture script: `gnuplot " << prefix << ".gp` writes " << prefix << ".png"
    << (t.svg ? " and " + prefix + ".svg" : std::string()) << "\n";
  if (t.pngcairo)
    s << "set terminal pngcairo size " << width << "," << height
      << " enhanced font 'DejaVu Sans,11' background rgb 'white'\n";
  else s << "set terminal png size " << width << "," << height << " font 'DejaVu Sans,11' background rgb 'white'\n";
  s << "set output " << Q(prefix + ".png") << "\n" << body << "unset output\n";
  if (t.svg) {
    s << "set terminal svg size " << width << "," << height
      << " dynamic enhanced font 'DejaVu Sans,11' background rgb 'white'\n";
    s << "set output " << Q(prefix + ".svg") << "\n" << body << "unset output\n";
  }
  return RunGnuplot(prefix + ".gp", s.str());
}

// Colours of components, shared by every picture (component o has colour (o mod 9) + 1). Red and green are left
// out: the reacher pictures use them for obstacles, targets and tips.
const char* kComponentColours = R"(set linetype 1 lc rgb '#1f77b4' lw 1.5 pt 7
set linetype 2 lc rgb '#ff7f0e' lw 1.5 pt 7
set linetype 3 lc rgb '#9467bd' lw 1.5 pt 7
set linetype 4 lc rgb '#8c564b' lw 1.5 pt 7
set linetype 5 lc rgb '#e377c2' lw 1.5 pt 7
set linetype 6 lc rgb '#17becf' lw 1.5 pt 7
set linetype 7 lc rgb '#bcbd22' lw 1.5 pt 7
set linetype 8 lc rgb '#393b79' lw 1.5 pt 7
set linetype 9 lc rgb '#7f7f7f' lw 1.5 pt 7
set linetype cycle 9
)";

int ComponentLinetype(int component) { return component % 9 + 1; }

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void Add(double v) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  double width() const { return hi - lo; }
};

void RequireFinite2(const Eigen::Ref<const Eigen::MatrixXd>& m, const std::string& field) {
  MOEPS_REQUIRE(m.allFinite(), field, "(has a non-finite entry)", "must be finite");
}

std::string Trim(std::string s) {
  const char* ws = " \t\r\n\"";
  const size_t a = s.find_first_not_of(ws);
  if (a == std::string::npos) return "";
  const size_t b = s.find_last_not_of(ws);
  return s.substr(a, b - a + 1);
}

}  // namespace

bool PlotContextCoverage(const std::string& out_prefix, const Eigen::VectorXd& box_lo, const Eigen::VectorXd& box_hi,
                         const std::vector<Eigen::Vector2d>& means, const std::vector<Eigen::Matrix2d>& covariances,
                         const std::vector<double>& weights) {
  MOEPS_REQUIRE(box_lo.size() == 2, "box_lo.size()", box_lo.size(), "must be 2 (a 2-D context box)");
  MOEPS_REQUIRE(box_hi.size() == 2, "box_hi.size()", box_hi.size(), "must be 2 (a 2-D context box)");
  RequireFinite2(box_lo, "box_lo");
  RequireFinite2(box_hi, "box_hi");
  MOEPS_REQUIRE((box_lo.array() <= box_hi.array()).all(), "box_hi", "(below box_lo)", "must be >= box_lo");
  const size_t k = means.size();
  MOEPS_REQUIRE(k >= 1, "means.size()", k, "must be at least 1");
  MOEPS_REQUIRE(covariances.size() == k, "covariances.size()", covariances.size(),
                "must equal means.size() = " + std::to_string(k));
  MOEPS_REQUIRE(weights.size() == k, "weights.size()", weights.size(),
                "must equal means.size() = " + std::to_string(k));
  double wmax = 0.0;
  for (size_t o = 0; o < k; ++o) {
    const std::string idx = "[" + std::to_string(o) + "]";
    RequireFinite2(means[o], "means" + idx);
    RequireFinite2(covariances[o], "covariances" + idx);
    MOEPS_REQUIRE(std::isfinite(weights[o]) && weights[o] >= 0, "weights" + idx, weights[o], "must be finite and >= 0");
    const Eigen::Matrix2d& s = covariances[o];
    MOEPS_REQUIRE(std::abs(s(0, 1) - s(1, 0)) <= 1e-9 * (std::abs(s(0, 0)) + std::abs(s(1, 1)) + 1e-300),
                  "covariances" + idx, "(not symmetric)", "must be symmetric");
    MOEPS_REQUIRE(s(0, 0) >= 0 && s(1, 1) >= 0 && s.determinant() >= -1e-12 * s.squaredNorm(), "covariances" + idx,
                  "(not positive semi-definite)", "must be positive semi-definite");
    wmax = std::max(wmax, weights[o]);
  }
  MakeParentDirectory(out_prefix);

  // The ellipses: mu + 2 V diag(sqrt(lambda)) (cos t, sin t).
  constexpr int kPoints = 120;
  const double two_pi = 2 * std::acos(-1.0);
  Range xr, yr;
  xr.Add(box_lo[0]);
  xr.Add(box_hi[0]);
  yr.Add(box_lo[1]);
  yr.Add(box_hi[1]);
  std::ostringstream dat;
  dat << "# moeps context coverage: 2-sigma ellipses of pi(c|o), one index per component (x y), then the means\n";
  for (size_t o = 0; o < k; ++o) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(0.5 * (covariances[o] + covariances[o].transpose()));
    const Eigen::Matrix2d l = es.eigenvectors() * es.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal();
    dat << "# component " << o << " weight " << Num(weights[o]) << "\n";
    for (int i = 0; i <= kPoints; ++i) {
      const double t = two_pi * i / kPoints;
      const Eigen::Vector2d p = means[o] + 2.0 * l * Eigen::Vector2d(std::cos(t), std::sin(t));
      xr.Add(p.x());
      yr.Add(p.y());
      dat << Num(p.x()) << " " << Num(p.y()) << "\n";
    }
    dat << "\n\n";
  }
  dat << "# means: x y component weight\n";
  for (size_t o = 0; o < k; ++o)
    dat << Num(means[o].x()) << " " << Num(means[o].y()) << " " << o << " " << Num(weights[o]) << "\n";
  const std::string dat_path = out_prefix + ".dat";
  WriteFileAtomically(dat_path, dat.str());

  const double pad = 0.06 * std::max({xr.width(), yr.width(), 1e-9});
  const bool legend = k <= 12;
  std::ostringstream g;
  g << "reset\nset encoding utf8\nset termoption noenhanced\n" << kComponentColours;
  g << "set title "
    << QQ("context coverage: 2σ ellipses of π(c|o)\n" + std::to_string(k) + " component" + (k == 1 ? "" : "s") +
          ", line width ∝ π(o)")
    << "\n";
  g << "set xlabel 'context c1'\nset ylabel 'context c2'\nset size ratio -1\nset grid back lt 1 lc rgb '#dddddd' lw 1 dt 1\n";
  g << "set xrange [" << Num(xr.lo - pad) << ":" << Num(xr.hi + pad) << "]\n";
  g << "set yrange [" << Num(yr.lo - pad) << ":" << Num(yr.hi + pad) << "]\n";
  g << "set object 1 rect from " << Num(box_lo[0]) << "," << Num(box_lo[1]) << " to " << Num(box_hi[0]) << ","
    << Num(box_hi[1]) << " behind fc rgb '#f2f2f2' fs solid 1.0 noborder\n";
  g << "set object 2 rect from " << Num(box_lo[0]) << "," << Num(box_lo[1]) << " to " << Num(box_hi[0]) << ","
    << Num(box_hi[1]) << " front fs empty border lc rgb '#333333' lw 1.5 dt 2\n";
  g << (legend ? "set key outside right top box opaque\n" : "set key off\n");
  g << "plot \\\n";
  for (size_t o = 0; o < k; ++o) {
    const double lw = wmax > 0 ? 0.8 + 3.2 * weights[o] / wmax : 1.5;
    g << "  " << Q(dat_path) << " index " << o << " using 1:2 with lines lt " << ComponentLinetype(int(o)) << " lw "
      << Num(lw);
    if (legend) {
      char title[64];
      std::snprintf(title, sizeof title, "o = %zu (π = %.3g)", o, weights[o]);
      g << " title " << Q(title);
    } else {
      g << " notitle";
    }
    g << ", \\\n";
  }
  g << "  " << Q(dat_path) << " index " << k
    << " using 1:2:(int($3) % 9 + 1) with points pt 7 ps 0.8 lc variable notitle\n";
  // Tall boxes (the reacher's 2.5 x 12) get a tall canvas.
  const double aspect = (yr.width() + 2 * pad) / std::max(xr.width() + 2 * pad, 1e-9);
  const int height = 900;
  const int width =
      std::clamp(static_cast<int>(height / std::max(aspect, 1e-3) * 0.9) + (legend ? 330 : 150), 600, 1500);
  return Render(out_prefix, g.str(), width, height);
}

bool PlotReacherPostures(const std::string& out_prefix, const std::vector<PlanarReacher::Box>& obstacles,
                         const std::vector<Eigen::Vector2d>& targets,
                         const std::vector<std::vector<std::pair<int, Eigen::Matrix2Xd>>>& postures) {
  const size_t n = targets.size();
  MOEPS_REQUIRE(n >= 1, "targets.size()", n, "must be at least 1");
  MOEPS_REQUIRE(postures.size() == n, "postures.size()", postures.size(),
                "must equal targets.size() = " + std::to_string(n));
  Range xr, yr;
  for (size_t b = 0; b < obstacles.size(); ++b) {
    const auto& o = obstacles[b];
    MOEPS_REQUIRE(std::isfinite(o.x0) && std::isfinite(o.x1) && std::isfinite(o.y0) && std::isfinite(o.y1) &&
                      o.x0 <= o.x1 && o.y0 <= o.y1,
                  "obstacles[" + std::to_string(b) + "]", "(bad box)", "must be finite with x0 <= x1, y0 <= y1");
    xr.Add(o.x0);
    xr.Add(o.x1);
    yr.Add(o.y0);
    yr.Add(o.y1);
  }
  int max_component = 0;
  for (size_t t = 0; t < n; ++t) {
    RequireFinite2(targets[t], "targets[" + std::to_string(t) + "]");
    xr.Add(targets[t].x());
    yr.Add(targets[t].y());
    for (size_t j = 0; j < postures[t].size(); ++j) {
      const std::string field = "postures[" + std::to_string(t) + "][" + std::to_string(j) + "]";
      MOEPS_REQUIRE(postures[t][j].first >= 0, field + ".first", postures[t][j].first, "must be a component id >= 0");
      MOEPS_REQUIRE(postures[t][j].second.cols() >= 1, field + ".second.cols()", postures[t][j].second.cols(),
                    "must be >= 1 (joint positions, tip last)");
      RequireFinite2(postures[t][j].second, field + ".second");
      max_component = std::max(max_component, postures[t][j].first);
      for (Eigen::Index i = 0; i < postures[t][j].second.cols(); ++i) {
        xr.Add(postures[t][j].second(0, i));
        yr.Add(postures[t][j].second(1, i));
      }
    }
  }
  MakeParentDirectory(out_prefix);

  std::ostringstream dat;
  dat << "# moeps planar-reacher postures; per target t: index 3t postures (x y component, one block each),\n"
         "# index 3t+1 tips (x y component), index 3t+2 the target (x y); last index: the obstacles\n";
  for (size_t t = 0; t < n; ++t) {
    dat << "# target " << t << " postures\n";
    for (const auto& p : postures[t]) {
      for (Eigen::Index i = 0; i < p.second.cols(); ++i)
        dat << Num(p.second(0, i)) << " " << Num(p.second(1, i)) << " " << p.first << "\n";
      dat << "\n";
    }
    if (postures[t].empty()) dat << "NaN NaN 0\n";  // keeps the index numbering; never plotted
    dat << "\n\n# target " << t << " tips\n";
    for (const auto& p : postures[t]) {
      const Eigen::Index last = p.second.cols() - 1;
      dat << Num(p.second(0, last)) << " " << Num(p.second(1, last)) << " " << p.first << "\n";
    }
    if (postures[t].empty()) dat << "NaN NaN 0\n";
    dat << "\n\n# target " << t << "\n" << Num(targets[t].x()) << " " << Num(targets[t].y()) << "\n\n\n";
  }
  dat << "# obstacles: x y x0 x1 y0 y1 (centre, then the box)\n";
  for (const auto& o : obstacles)
    dat << Num(0.5 * (o.x0 + o.x1)) << " " << Num(0.5 * (o.y0 + o.y1)) << " " << Num(o.x0) << " " << Num(o.x1) << " "
        << Num(o.y0) << " " << Num(o.y1) << "\n";
  if (obstacles.empty()) dat << "NaN NaN NaN NaN NaN NaN\n";
  const std::string dat_path = out_prefix + ".dat";
  WriteFileAtomically(dat_path, dat.str());

  const int cols = static_cast<int>(std::min<size_t>(n, 3));
  const int rows = static_cast<int>((n + 2) / 3);
  const double pad = 0.6;
  std::ostringstream g;
  g << "reset\nset encoding utf8\nset termoption noenhanced\n" << kComponentColours;
  g << "set size ratio -1\nset grid back lt 1 lc rgb '#e0e0e0' lw 1 dt 1\nset key off\nset xlabel 'x'\nset ylabel 'y'\n";
  g << "set xrange [" << Num(xr.lo - pad) << ":" << Num(xr.hi + pad) << "]\n";
  g << "set yrange [" << Num(yr.lo - pad) << ":" << Num(yr.hi + pad) << "]\n";
  g << "set multiplot layout " << rows << "," << cols << " title "
    << QQ(std::string("planar reacher: postures per target") + (cols < 3 ? "\n" : " ") +
          "(colour = component, green = tip, red dot = target)")
    << "\n";
  for (size_t t = 0; t < n; ++t) {
    char title[96];
    std::snprintf(title, sizeof title, "target (%.2f, %.2f), %zu posture%s", targets[t].x(), targets[t].y(),
                  postures[t].size(), postures[t].size() == 1 ? "" : "s");
    g << "set title " << Q(title) << "\n";
    // Obstacles (in the plot layer, so above the grid and below the arms), the target, the arms, the tips.
    g << "plot ";
    if (!obstacles.empty())
      g << Q(dat_path) << " index " << 3 * n << " using 1:2:3:4:5:6 with boxxyerror fc rgb '#e8787a' fs solid 1.0 "
        << "border lc rgb '#b22222', \\\n     ";
    g << Q(dat_path) << " index " << 3 * t + 2 << " using 1:2 with points pt 7 ps 2.2 lc rgb '#d62728'";
    if (!postures[t].empty()) {
      g << ", \\\n     " << Q(dat_path) << " index " << 3 * t
        << " using 1:2:(int($3) % 9 + 1) with linespoints lw 2 pt 7 ps 0.35 lc variable, \\\n     " << Q(dat_path)
        << " index " << 3 * t + 1 << " using 1:2 with points pt 7 ps 1.0 lc rgb '#2ca02c'";
    }
    g << "\n";
  }
  g << "unset multiplot\n";
  // Panels sized to the data's aspect (equal axis scales), about 460 pixels tall plus margins.
  const double aspect = (xr.width() + 2 * pad) / (yr.width() + 2 * pad);
  const int panel_w = std::clamp(static_cast<int>(440 * aspect) + 110, 300, 900);
  return Render(out_prefix, g.str(), panel_w * cols, 500 * rows + 40);
}

bool PlotSuccessHeatmap(const std::string& out_prefix, const Eigen::VectorXd& xs, const Eigen::VectorXd& ys,
                        const Eigen::MatrixXd& success, const std::string& title) {
  MOEPS_REQUIRE(xs.size() >= 1, "xs.size()", xs.size(), "must be at least 1");
  MOEPS_REQUIRE(ys.size() >= 1, "ys.size()", ys.size(), "must be at least 1");
  RequireFinite2(xs, "xs");
  RequireFinite2(ys, "ys");
  for (Eigen::Index i = 1; i < xs.size(); ++i)
    MOEPS_REQUIRE(xs[i] > xs[i - 1], "xs[" + std::to_string(i) + "]", xs[i], "must be strictly increasing");
  for (Eigen::Index j = 1; j < ys.size(); ++j)
    MOEPS_REQUIRE(ys[j] > ys[j - 1], "ys[" + std::to_string(j) + "]", ys[j], "must be strictly increasing");
  MOEPS_REQUIRE(success.rows() == ys.size() && success.cols() == xs.size(), "success",
                std::to_string(success.rows()) + " x " + std::to_string(success.cols()),
                "must be ys.size() x xs.size() = " + std::to_string(ys.size()) + " x " + std::to_string(xs.size()));
  for (Eigen::Index j = 0; j < success.rows(); ++j)
    for (Eigen::Index i = 0; i < success.cols(); ++i) {
      const double s = success(j, i);
      MOEPS_REQUIRE(std::isnan(s) || (s >= 0 && s <= 1),
                    "success(" + std::to_string(j) + ", " + std::to_string(i) + ")", s,
                    "must be in [0, 1] (or NaN for no data)");
    }
  MakeParentDirectory(out_prefix);

  std::ostringstream dat;
  dat << "# moeps success heat map: x y success (one block per y)\n";
  for (Eigen::Index j = 0; j < ys.size(); ++j) {
    for (Eigen::Index i = 0; i < xs.size(); ++i)
      dat << Num(xs[i]) << " " << Num(ys[j]) << " " << Num(success(j, i)) << "\n";
    dat << "\n";
  }
  const std::string dat_path = out_prefix + ".dat";
  WriteFileAtomically(dat_path, dat.str());

  auto uniform = [](const Eigen::VectorXd& v) {
    if (v.size() < 2) return false;
    const double step = (v[v.size() - 1] - v[0]) / double(v.size() - 1);
    for (Eigen::Index i = 1; i < v.size(); ++i)
      if (std::abs(v[i] - v[i - 1] - step) > 1e-6 * step) return false;
    return true;
  };
  // Cell half-widths for the ranges (1 for a single value).
  const double hx = xs.size() > 1 ? 0.5 * (xs[xs.size() - 1] - xs[0]) / double(xs.size() - 1) : 0.5;
  const double hy = ys.size() > 1 ? 0.5 * (ys[ys.size() - 1] - ys[0]) / double(ys.size() - 1) : 0.5;
  const double x0 = xs[0] - hx, x1 = xs[xs.size() - 1] + hx, y0 = ys[0] - hy, y1 = ys[ys.size() - 1] + hy;
  const double mean = success.array().isNaN().select(0.0, success.array()).sum() /
                      std::max<double>(1.0, double((!success.array().isNaN()).count()));

  std::ostringstream g;
  g << "reset\nset encoding utf8\nset termoption noenhanced\n";
  char mean_text[64];
  std::snprintf(mean_text, sizeof mean_text, " (mean %.3f)", mean);
  g << "set title " << Q(title + mean_text) << "\n";
  g << "set xlabel 'context x'\nset ylabel 'context y'\nset cblabel 'success rate'\nset cbrange [0:1]\n";
  g << "set xrange [" << Num(x0) << ":" << Num(x1) << "]\nset yrange [" << Num(y0) << ":" << Num(y1) << "]\n";
  g << "set palette defined (0 '#440154', 0.25 '#3b528b', 0.5 '#21908d', 0.75 '#5dc963', 1 '#fde725')\n";
  g << "set tics out\nset key off\n";
  const double aspect = (y1 - y0) / (x1 - x0);
  if (aspect > 0.25 && aspect < 4) g << "set size ratio -1\n";
  if (uniform(xs) && uniform(ys)) {
    g << "plot " << Q(dat_path) << " using 1:2:3 with image\n";
  } else {
    g << "plot " << Q(dat_path) << " using 1:2:3 with points pt 5 ps 2.5 lc palette\n";
  }
  return Render(out_prefix, g.str(), 820, 720);
}

// Opens csv_path and reads its header line's column names; `in` is left at the first data row.
static std::vector<std::string> CsvColumns(const std::string& csv_path, std::ifstream& in) {
  in.open(csv_path);
  MOEPS_REQUIRE(static_cast<bool>(in), "csv_path", "'" + csv_path + "'", "cannot be read");
  std::string header;
  std::getline(in, header);
  std::vector<std::string> names;
  std::istringstream h(header);
  std::string field;
  while (std::getline(h, field, ',')) names.push_back(Trim(field));
  return names;
}

bool PlotSeries(const std::string& out_prefix,
                const std::vector<std::tuple<int, std::vector<double>, std::vector<double>>>& series,
                const std::string& title, const std::string& xlabel, const std::string& ylabel) {
  MOEPS_REQUIRE(!series.empty(), "series", "(empty)", "must hold at least one series");
  std::ostringstream dat;
  for (std::size_t i = 0; i < series.size(); ++i) {
    const auto& [component, t, v] = series[i];
    MOEPS_REQUIRE(component >= 0, "series[" + std::to_string(i) + "] component", component, "must be >= 0");
    MOEPS_REQUIRE(t.size() == v.size(), "series[" + std::to_string(i) + "] values", v.size(),
                  "must have one value per time (" + std::to_string(t.size()) + ")");
    dat << "# series " << i << ", component " << component << "\n";
    for (std::size_t k = 0; k < t.size(); ++k) dat << Num(t[k]) << " " << Num(v[k]) << " " << component << "\n";
    dat << "\n\n";
  }
  MakeParentDirectory(out_prefix);
  const std::string dat_path = out_prefix + ".dat";
  WriteFileAtomically(dat_path, dat.str());
  std::ostringstream g;
  g << "reset\nset encoding utf8\nset termoption noenhanced\n" << kComponentColours;
  g << "set title " << Q(title) << "\nset xlabel " << Q(xlabel) << "\nset ylabel " << Q(ylabel) << "\n";
  g << "set grid back lt 1 lc rgb '#dddddd' lw 1 dt 1\nset key off\n";
  g << "plot for [i=0:" << series.size() - 1 << "] " << Q(dat_path)
    << " index i using 1:2:(int($3) % 9 + 1) with lines lc variable lw 1.5\n";
  return Render(out_prefix, g.str(), 900, 560);
}

bool PlotCurveBand(const std::string& out_prefix, const std::vector<double>& x, const std::vector<double>& mean,
                   const std::vector<double>& two_se,
                   const std::vector<std::pair<std::vector<double>, std::vector<double>>>& runs, double x_max,
                   const std::string& title, const std::string& xlabel, const std::string& ylabel) {
  MOEPS_REQUIRE(std::isfinite(x_max) && x_max > 0.0, "x_max", x_max, "must be finite and > 0");
  MOEPS_REQUIRE(!runs.empty(), "runs", "(empty)", "must hold at least one run");
  MOEPS_REQUIRE(mean.size() == x.size() && two_se.size() == x.size(), "band", mean.size(),
                "mean and two_se must have one value per x (" + std::to_string(x.size()) + ")");
  std::ostringstream dat;
  dat << "# band: x mean two_se (NaN: no value)\n";
  for (std::size_t k = 0; k < x.size(); ++k) {
    MOEPS_REQUIRE(std::isfinite(x[k]), "band x[" + std::to_string(k) + "]", x[k], "must be finite");
    // gnuplot takes NaN as missing data: the band and the line have a gap there.
    dat << Num(x[k]) << " " << (std::isfinite(mean[k]) ? Num(mean[k]) : "NaN") << " "
        << (std::isfinite(two_se[k]) ? Num(two_se[k]) : "NaN") << "\n";
  }
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const auto& [rx, ry] = runs[i];
    const std::string field = "runs[" + std::to_string(i) + "]";
    MOEPS_REQUIRE(rx.size() == ry.size() && !rx.empty(), field, rx.size(),
                  "must have as many y as x (" + std::to_string(ry.size()) + "), at least one");
    dat << "\n\n# run " << i << ": x y\n";
    for (std::size_t k = 0; k < rx.size(); ++k) {
      MOEPS_REQUIRE(std::isfinite(rx[k]) && std::isfinite(ry[k]), field + " point " + std::to_string(k), "non-finite",
                    "must be finite");
      dat << Num(rx[k]) << " " << Num(ry[k]) << "\n";
    }
  }
  MakeParentDirectory(out_prefix);
  const std::string dat_path = out_prefix + ".dat";
  WriteFileAtomically(dat_path, dat.str());
  std::ostringstream g;
  g << "reset\nset encoding utf8\nset termoption noenhanced\n";
  g << "set title " << Q(title) << "\nset xlabel " << Q(xlabel) << "\nset ylabel " << Q(ylabel) << "\n";
  g << "set grid back lt 1 lc rgb '#dddddd' lw 1 dt 1\nset key bottom right box opaque\n";
  g << "set xrange [0:" << Num(x_max) << "]\nset format x '%.1s%c'\n";
  g << "plot " << Q(dat_path) << " index 0 using 1:($2-$3):($2+$3) with filledcurves fc rgb '#1f77b4' "
    << "fs transparent solid 0.25 noborder title 'mean +- 2 SE', \\\n     for [i=1:" << runs.size() << "] "
    << Q(dat_path) << " index i using 1:2 with lines lc rgb '#aaaaaa' lw 1 title (i == 1 ? 'runs' : ''), \\\n"
    << "     " << Q(dat_path) << " index 0 using 1:2 with lines lc rgb '#1f77b4' lw 2.5 title 'mean'\n";
  return Render(out_prefix, g.str(), 900, 560);
}

bool PlotIntervalCurves(const std::string& out_prefix,
                        const std::vector<std::tuple<std::string, std::vector<double>, std::vector<double>,
                                                     std::vector<double>, std::vector<double>>>& series,
                        double x_max, const std::string& title, const std::string& xlabel, const std::string& ylabel) {
  MOEPS_REQUIRE(std::isfinite(x_max) && x_max > 0.0, "x_max", x_max, "must be finite and > 0");
  MOEPS_REQUIRE(!series.empty(), "series", "(empty)", "must hold at least one curve");
  std::ostringstream dat;
  for (std::size_t i = 0; i < series.size(); ++i) {
    const auto& [label, x, c, lo, hi] = series[i];
    const std::string field = "series[" + std::to_string(i) + "]";
    MOEPS_REQUIRE(c.size() == x.size() && lo.size() == x.size() && hi.size() == x.size(), field, x.size(),
                  "centre, lo and hi must have one value per x");
    if (i > 0) dat << "\n\n";
    dat << "# " << label << ": x centre lo hi\n";
    for (std::size_t k = 0; k < x.size(); ++k) {
      MOEPS_REQUIRE(std::isfinite(x[k]) && std::isfinite(c[k]) && std::isfinite(lo[k]) && std::isfinite(hi[k]),
                    field + " point " + std::to_string(k), "non-finite", "must be finite");
      dat << Num(x[k]) << " " << Num(c[k]) << " " << Num(lo[k]) << " " << Num(hi[k]) << "\n";
    }
    if (x.empty()) dat << "NaN NaN NaN NaN\n";
  }
  MakeParentDirectory(out_prefix);
  const std::string dat_path = out_prefix + ".dat";
  WriteFileAtomically(dat_path, dat.str());
  static const char* kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b"};
  std::ostringstream g;
  g << "reset\nset encoding utf8\nset termoption noenhanced\n";
  g << "set title " << Q(title) << "\nset xlabel " << Q(xlabel) << "\nset ylabel " << Q(ylabel) << "\n";
  g << "set grid back lt 1 lc rgb '#dddddd' lw 1 dt 1\nset key bottom right box opaque\n";
  g << "set xrange [0:" << Num(x_max) << "]\nset format x '%.1s%c'\nplot ";
  for (std::size_t i = 0; i < series.size(); ++i) {
    const std::string colour = kColours[i % 6];
    if (i > 0) g << ", \\\n     ";
    g << Q(dat_path) << " index " << i << " using 1:3:4 with filledcurves fc rgb '" << colour
      << "' fs transparent solid 0.2 noborder notitle, \\\n     " << Q(dat_path) << " index " << i
      << " using 1:2 with lines lc rgb '" << colour << "' lw 2.5 title " << Q(std::get<0>(series[i]));
  }
  g << "\n";
  return Render(out_prefix, g.str(), 900, 560);
}

bool PlotScatter(const std::string& out_prefix, const std::vector<std::pair<int, Eigen::Matrix2Xd>>& groups,
                 const std::vector<std::pair<int, Eigen::Vector2d>>& marks,
                 const std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>>& boxes, const std::string& title,
                 const std::string& xlabel, const std::string& ylabel) {
  std::size_t points = 0;
  for (std::size_t i = 0; i < groups.size(); ++i) {
    const std::string field = "groups[" + std::to_string(i) + "]";
    MOEPS_REQUIRE(groups[i].first >= 0, field + " colour", groups[i].first, "must be >= 0");
    MOEPS_REQUIRE(groups[i].second.allFinite(), field + " points", "non-finite", "must be finite");
    points += static_cast<std::size_t>(groups[i].second.cols());
  }
  for (std::size_t i = 0; i < marks.size(); ++i) {
    const std::string field = "marks[" + std::to_string(i) + "]";
    MOEPS_REQUIRE(marks[i].first >= 0, field + " colour", marks[i].first, "must be >= 0");
    MOEPS_REQUIRE(marks[i].second.allFinite(), field + " point", "non-finite", "must be finite");
  }
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    const std::string field = "boxes[" + std::to_string(i) + "]";
    MOEPS_REQUIRE(boxes[i].first.allFinite() && boxes[i].second.allFinite(), field, "non-finite", "must be finite");
    MOEPS_REQUIRE((boxes[i].first.array() <= boxes[i].second.array()).all(), field, "lo > hi",
                  "must have lo <= hi in x and y");
  }
  MOEPS_REQUIRE(points + marks.size() > 0, "groups/marks", "(empty)", "must hold at least one point or mark");
  std::ostringstream dat;
  dat << "# points: x y colour\n";
  for (const auto& [colour, pts] : groups)
    for (Eigen::Index k = 0; k < pts.cols(); ++k)
      dat << Num(pts(0, k)) << " " << Num(pts(1, k)) << " " << colour << "\n";
  if (points == 0) dat << "NaN NaN 0\n";
  dat << "\n\n# marks: x y colour\n";
  for (const auto& [colour, pt] : marks) dat << Num(pt.x()) << " " << Num(pt.y()) << " " << colour << "\n";
  if (marks.empty()) dat << "NaN NaN 0\n";
  dat << "\n\n# boxes: x y x0 x1 y0 y1 (centre, then the box)\n";
  for (const auto& [lo, hi] : boxes)
    dat << Num(0.5 * (lo.x() + hi.x())) << " " << Num(0.5 * (lo.y() + hi.y())) << " " << Num(lo.x()) << " "
        << Num(hi.x()) << " " << Num(lo.y()) << " " << Num(hi.y()) << "\n";
  if (boxes.empty()) dat << "NaN NaN NaN NaN NaN NaN\n";
  MakeParentDirectory(out_prefix);
  const std::string dat_path = out_prefix + ".dat";
  WriteFileAtomically(dat_path, dat.str());
  std::ostringstream g;
  g << "reset\nset encoding utf8\nset termoption noenhanced\n" << kComponentColours;
  g << "set title " << Q(title) << "\nset xlabel " << Q(xlabel) << "\nset ylabel " << Q(ylabel) << "\n";
  g << "set size ratio -1\nset grid back lt 1 lc rgb '#e0e0e0' lw 1 dt 1\nset key off\n";
  g << "plot ";
  if (!boxes.empty())
    g << Q(dat_path) << " index 2 using 1:2:3:4:5:6 with boxxyerror fs empty lc rgb '#888888' dt 2 lw 1.5"
      << ", \\\n     ";
  g << Q(dat_path) << " index 0 using 1:2:(int($3) % 9 + 1) with points pt 7 ps 1.2 lc variable, \\\n     "
    << Q(dat_path) << " index 1 using 1:2:(int($3) % 9 + 1) with points pt 2 ps 3 lw 3 lc variable\n";
  return Render(out_prefix, g.str(), 800, 640);
}

bool PlotLearningCurve(const std::string& out_prefix, const std::string& csv_path, const std::string& x_column,
                       const std::vector<std::string>& y_columns) {
  MOEPS_REQUIRE(!y_columns.empty(), "y_columns", "(empty)", "must name at least one column");
  std::ifstream in;
  const std::vector<std::string> names = CsvColumns(csv_path, in);
  const std::string known = JoinNames(names);
  auto column = [&](const std::string& name, const std::string& field) {
    for (size_t i = 0; i < names.size(); ++i)
      if (names[i] == name) return static_cast<int>(i) + 1;  // gnuplot counts from 1
    ThrowInvalid(field, "'" + name + "'", "is not a column of " + csv_path + " (columns: " + known + ")");
  };
  const int xc = column(x_column, "x_column");
  std::vector<int> ycs;
  for (size_t i = 0; i < y_columns.size(); ++i)
    ycs.push_back(column(y_columns[i], "y_columns[" + std::to_string(i) + "]"));
  MakeParentDirectory(out_prefix);

  std::ostringstream g;
  g << "reset\nset encoding utf8\nset termoption noenhanced\n" << kComponentColours;
  g << "set datafile separator ','\n";
  const std::string what = JoinNames(y_columns);
  const size_t slash = csv_path.find_last_of('/');
  g << "set title "
    << Q(what + " vs " + x_column + " (" + csv_path.substr(slash == std::string::npos ? 0 : slash + 1) + ")") << "\n";
  // The first column on the left axis, the others (rates, entropies: other scales) on the right axis.
  g << "set xlabel " << Q(x_column) << "\nset ylabel " << Q(y_columns[0]) << "\n";
  if (y_columns.size() > 1) {
    std::string right;
    for (size_t i = 1; i < y_columns.size(); ++i) right += (i > 1 ? ", " : "") + y_columns[i];
    g << "set y2label " << Q(right) << "\nset y2tics\nset ytics nomirror\n";
  }
  g << "set grid back lt 1 lc rgb '#dddddd' lw 1 dt 1\nset key bottom right box opaque\nset autoscale xfixmin\nset autoscale xfixmax\n";
  g << "plot ";
  for (size_t i = 0; i < ycs.size(); ++i) {
    g << (i ? ", \\\n     " : "") << Q(csv_path) << " skip 1 using " << xc << ":" << ycs[i] << " axes "
      << (i == 0 ? "x1y1" : "x1y2") << " with lines lt " << i + 1 << " lw 2 title " << Q(y_columns[i]);
  }
  g << "\n";
  return Render(out_prefix, g.str(), 900, 560);
}

bool PlotTrainingCurve(const std::string& out_prefix, const std::string& csv_path, const std::string& x_column) {
  std::ifstream in;
  const std::vector<std::string> names = CsvColumns(csv_path, in);
  auto index = [&](const std::string& name) {
    for (size_t i = 0; i < names.size(); ++i)
      if (names[i] == name) return static_cast<int>(i);
    return -1;
  };
  const int tr = index("test_reward"), ts = index("test_success");
  bool evaluated = false;  // some row holds a test-set evaluation
  if (tr >= 0 && ts >= 0) {
    for (std::string line; !evaluated && std::getline(in, line);) {
      std::istringstream row(line);
      std::string cell;
      for (int i = 0; std::getline(row, cell, ','); ++i)
        if (i == tr) {
          evaluated = !Trim(cell).empty();
          break;
        }
    }
  }
  if (!evaluated) return PlotLearningCurve(out_prefix, csv_path, x_column, {"mean_reward", "success_rate"});
  auto column = [&](const std::string& name) {
    const int i = index(name);
    if (i < 0) {
      ThrowInvalid("column", "'" + name + "'",
                   "is not a column of " + csv_path + " (columns: " + JoinNames(names) + ")");
    }
    return i + 1;  // gnuplot counts from 1
  };
  const int xc = column(x_column), mr = column("mean_reward"), sr = column("success_rate");
  MakeParentDirectory(out_prefix);
  std::ostringstream g;
  const std::string data = Q(csv_path);
  g << "reset\nset encoding utf8\nset termoption noenhanced\n" << kComponentColours;
  // An empty cell (a row without an evaluation) is missing data: the line joins the evaluated rows.
  g << "set datafile separator ','\nset datafile missing ''\n";
  g << "set multiplot layout 2,1 margins 0.09,0.91,0.07,0.94 spacing 0,0.12\n";
  g << "set grid back lt 1 lc rgb '#dddddd' lw 1 dt 1\nset key bottom right box opaque\nset autoscale xfixmin\n"
       "set autoscale xfixmax\n";
  g << "set title " << Q("whole model on 100 fixed test contexts (gating draw, component mean)") << "\n";
  g << "set xlabel " << Q(x_column)
    << "\nset ylabel 'test_reward'\nset y2label 'test_success'\n"
       "set y2range [0:1]\nset y2tics\nset ytics nomirror\n";
  g << "plot " << data << " skip 1 using " << xc << ":" << tr + 1 << " axes x1y1 with linespoints lt 1 lw 2 pt 7 "
    << "ps 0.5 title 'test_reward', \\\n     " << data << " skip 1 using " << xc << ":" << ts + 1
    << " axes x1y2 with linespoints lt 2 lw 2 pt 7 ps 0.5 title 'test_success'\n";
  g << "set title " << Q("the newest component's fresh samples (training)") << "\n";
  g << "set ylabel 'mean_reward'\nset y2label 'success_rate'\n";
  g << "plot " << data << " skip 1 using " << xc << ":" << mr << " axes x1y1 with lines lc rgb '#a0b8d8' lw 1 "
    << "title 'mean_reward', \\\n     " << data << " skip 1 using " << xc << ":" << sr
    << " axes x1y2 with lines lc rgb '#f3c9a0' lw 1 title 'success_rate'\n";
  g << "unset multiplot\n";
  return Render(out_prefix, g.str(), 900, 820);
}

}  // namespace moeps::cli
