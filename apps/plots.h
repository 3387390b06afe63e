// Pictures of a trained skill library, drawn by gnuplot. Every writer takes plain data (the caller converts its
// models), writes <out_prefix>.dat (the numbers), <out_prefix>.gp (a script that reproduces the pictures with
// `gnuplot <out_prefix>.gp`), and, through gnuplot, <out_prefix>.png and <out_prefix>.svg.
//
// Returns true if the pictures were drawn. Without gnuplot (or if it fails) the data and the script are still
// written, a message goes to stderr and the result is false — a missing gnuplot never throws.
// Inconsistent input (sizes, non-finite numbers, an unknown CSV column) is a caller error: std::invalid_argument
// naming the field. The directory of out_prefix is created if needed.
//
// PNG uses gnuplot's pngcairo terminal when this gnuplot has it (checked once), else png; SVG is written when the
// svg terminal exists.
#pragma once

#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "moeps/rollouts/planar_reacher.h"

namespace moeps::cli {

// A gnuplot single-quoted string: '' stands for one quote inside, every other character (" and \ included) is
// itself, so any path can be quoted. A line break would end the script line: std::invalid_argument.
std::string GnuplotString(const std::string& s);

// Context coverage of the components: for every component o the 2-sigma ellipse of pi(c|o) = N(means[o],
// covariances[o]) ((c - mu)^T Gamma^-1 (c - mu) = 4), a dot at its mean, the valid context box [box_lo, box_hi]
// (2 each) as a dashed rectangle. Colour = component index, line width grows with weights[o] (relative to
// the largest weight). means, covariances and weights have one entry each per component (at least one);
// covariances symmetric positive semi-definite, weights >= 0.
// Data: one index (gnuplot "index") per component with the ellipse (x y), then one index of the means
// (x y component weight).
bool PlotContextCoverage(const std::string& out_prefix, const Eigen::VectorXd& box_lo, const Eigen::VectorXd& box_hi,
                         const std::vector<Eigen::Vector2d>& means, const std::vector<Eigen::Matrix2d>& covariances,
                         const std::vector<double>& weights);

// Planar-reacher postures (paper Fig. 1a): one panel per target (3 per row; 2 x 3 for the usual six), each with
// the obstacles as filled red boxes, the target as a red dot and every posture postures[t][j] = (component id,
// joint positions 2 x n, base first, tip last) as a polyline coloured by component id with its tip as a green dot.
// Equal axis scales; every panel shows the same region. postures.size() == targets.size() >= 1; a target may have
// no postures; component ids >= 0.
// Data: per target t three indices: 3t postures (x y component, one block per posture), 3t+1 tips
// (x y component), 3t+2 the target (x y); then index 3 * targets.size(): the obstacles (x y x0 x1 y0 y1, centre
// first).
bool PlotReacherPostures(const std::string& out_prefix, const std::vector<PlanarReacher::Box>& obstacles,
                         const std::vector<Eigen::Vector2d>& targets,
                         const std::vector<std::vector<std::pair<int, Eigen::Matrix2Xd>>>& postures);

// A success-rate heat map on the grid xs x ys: success(j, i) in [0, 1] at (xs[i], ys[j]) (ys.size() x xs.size();
// NaN = no data, drawn blank). xs and ys strictly increasing, at least one entry each.
// Data: rows "x y success", one block per y.
bool PlotSuccessHeatmap(const std::string& out_prefix, const Eigen::VectorXd& xs, const Eigen::VectorXd& ys,
                        const Eigen::MatrixXd& success, const std::string& title);

// Time series, one line per series, coloured by its component id (e.g. the ball's height over time for several
// draws at one context, SVSL Fig. 2g): series[i] = (component id >= 0, times, values), times and values of equal
// length. Data: one block per series, rows "t value component".
bool PlotSeries(const std::string& out_prefix,
                const std::vector<std::tuple<int, std::vector<double>, std::vector<double>>>& series,
                const std::string& title, const std::string& xlabel, const std::string& ylabel);

// A scatter of points in the plane (e.g. where returned balls first touched the table): groups[i] = (colour id
// >= 0, points 2 x n, n >= 0), each point a dot of its colour; marks[i] = (colour id >= 0, point), a large cross
// of that colour (e.g. the targets the points aimed at); boxes[i] = (corner lo, corner hi, lo <= hi), dashed
// grey rectangles behind the points (e.g. the table and its halves). Equal axis scales; at least one point or
// mark; every number finite. Data: index 0 the points (x y colour), index 1 the marks (x y colour), index 2
// the boxes (x y x0 x1 y0 y1, centre first); an empty part holds one NaN row.
bool PlotScatter(const std::string& out_prefix, const std::vector<std::pair<int, Eigen::Matrix2Xd>>& groups,
                 const std::vector<std::pair<int, Eigen::Vector2d>>& marks,
                 const std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>>& boxes, const std::string& title,
                 const std::string& xlabel, const std::string& ylabel);

// Learning curves of several runs on one axis (e.g. seeds): band = (x, mean, two_se), drawn as the mean line in a
// shaded band mean +- two_se (NaN entries leave gaps: no run, or one run, at that x), and runs[i] = (x, y) each a
// thin grey line. x axis [0, x_max] (x_max > 0); every x and y finite except the band's NaN gaps; at least one run.
// Data: index 0 the band (x mean two_se), then one index per run (x y).
bool PlotCurveBand(const std::string& out_prefix, const std::vector<double>& x, const std::vector<double>& mean,
                   const std::vector<double>& two_se,
                   const std::vector<std::pair<std::vector<double>, std::vector<double>>>& runs, double x_max,
                   const std::string& title, const std::string& xlabel, const std::string& ylabel);

// Several curves with asymmetric bands (e.g. one per method: the interquartile mean over seeds in its bootstrap
// interval): series[i] = (label, x, centre, lo, hi), all of one length per series, finite, lo <= centre <= hi
// not required (drawn as given). Colour per series; x axis [0, x_max] (x_max > 0). Data: one index per series
// (x centre lo hi).
bool PlotIntervalCurves(const std::string& out_prefix,
                        const std::vector<std::tuple<std::string, std::vector<double>, std::vector<double>,
                                                     std::vector<double>, std::vector<double>>>& series,
                        double x_max, const std::string& title, const std::string& xlabel, const std::string& ylabel);
// Learning curves from a CSV file with a header line of comma-separated column names: each of y_columns
// against x_column (e.g. iteration vs mean_reward). gnuplot reads the CSV itself (columns by index), so the
// only file written besides the pictures is the script <out_prefix>.gp — the CSV is the data. Throws
// std::invalid_argument if the file cannot be read or a column is not in its header (the message lists them).
bool PlotLearningCurve(const std::string& out_prefix, const std::string& csv_path, const std::string& x_column,
                       const std::vector<std::string>& y_columns);

// The training curve of `moeps train` (metrics.csv): the upper panel the whole model on the fixed test contexts
// (test_reward on the left axis, test_success on the right, only the rows that hold an evaluation), the lower
// panel, faint, the newest component's fresh samples (mean_reward, success_rate). Without test columns or any
// evaluated row (--eval-every 0) only the lower panel is drawn. Same errors as PlotLearningCurve.
bool PlotTrainingCurve(const std::string& out_prefix, const std::string& csv_path, const std::string& x_column);

}  // namespace moeps::cli
