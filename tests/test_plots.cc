// Tests of the picture writers of the moeps executable (apps/plots.h): data and script files always, pictures
// when gnuplot is installed, and a missing gnuplot degrades to data files without throwing.
//
// Also `moeps curves` (apps/curves.h): reading runs' metrics.csv and the mean curve over runs.
//
// The tests link the library, not apps/, so the apps sources they need are compiled into this test.
#define BOOST_TEST_MODULE plots
#include <boost/test/unit_test.hpp>

#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "../apps/cli.cc"
#include "../apps/curves.cc"
#include "../apps/plots.cc"
#include "moeps/rollouts/planar_reacher.h"
#include "test_util.h"

using moeps::PlanarReacher;
using moeps_test::MessageHas;
namespace cli = moeps::cli;

namespace {

bool Exists(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 && st.st_size > 0;
}

bool IsPng(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char magic[8] = {};
  in.read(magic, 8);
  return in && magic[1] == 'P' && magic[2] == 'N' && magic[3] == 'G';
}

bool HaveGnuplot() { return std::system("command -v gnuplot > /dev/null 2>&1") == 0; }

// A fresh temporary directory per fixture, removed afterwards.
struct TempDir {
  std::string path;
  TempDir() {
    char tmpl[] = "/tmp/moeps_test_plots_XXXXXX";
    const char* p = ::mkdtemp(tmpl);
    BOOST_REQUIRE(p != nullptr);
    path = p;
  }
  ~TempDir() {
    const std::string cmd = "rm -rf '" + path + "'";
    if (std::system(cmd.c_str()) != 0) BOOST_TEST_MESSAGE("could not remove " << path);
  }
};

// PATH pointed at an empty directory while alive (gnuplot is "not installed"), restored afterwards.
struct NoGnuplot {
  std::string saved;
  bool had = false;
  explicit NoGnuplot(const std::string& empty_dir) {
    if (const char* p = std::getenv("PATH")) {
      had = true;
      saved = p;
    }
    ::mkdir(empty_dir.c_str(), 0755);
    ::setenv("PATH", empty_dir.c_str(), 1);
  }
  ~NoGnuplot() {
    if (had) ::setenv("PATH", saved.c_str(), 1);
    else ::unsetenv("PATH");
  }
};

// The four writers on tiny data, all into `dir` with the given prefix stem; returns their results.
std::vector<bool> WriteAll(const std::string& dir, const std::string& stem) {
  std::vector<bool> ok;
  PlanarReacher task;
  // Coverage: two components.
  ok.push_back(cli::PlotContextCoverage(
      dir + "/" + stem + "coverage", task.context_lower(), task.context_upper(),
      {Eigen::Vector2d(5.0, 2.0), Eigen::Vector2d(6.0, -3.0)},
      {Eigen::Matrix2d::Identity() * 0.2, Eigen::Matrix2d(Eigen::Vector2d(0.1, 0.5).asDiagonal())}, {0.7, 0.3}));
  // Postures: two targets, one with two postures (components 0 and 4), one with none.
  Eigen::VectorXd up = Eigen::VectorXd::Zero(10), bent = Eigen::VectorXd::Constant(10, -0.2);
  up[0] = 1.2;
  std::vector<std::vector<std::pair<int, Eigen::Matrix2Xd>>> postures(2);
  postures[0].emplace_back(0, task.JointPositions(up));
  postures[0].emplace_back(4, task.JointPositions(bent));
  ok.push_back(cli::PlotReacherPostures(dir + "/" + stem + "postures", PlanarReacher::Obstacles(),
                                        {Eigen::Vector2d(5.0, 4.0), Eigen::Vector2d(6.0, -2.0)}, postures));
  // Heat map 3 x 4.
  Eigen::MatrixXd s(3, 4);
  s << 0, 0.25, 0.5, 1,         //
      1, 0.5, std::nan(""), 0,  //
      0.1, 0.2, 0.3, 0.4;
  ok.push_back(cli::PlotSuccessHeatmap(dir + "/" + stem + "heat", Eigen::VectorXd::LinSpaced(4, 4.5, 7.0),
                                       Eigen::VectorXd::LinSpaced(3, -6.0, 6.0), s, "success"));
  // Learning curve from a small CSV.
  const std::string csv = dir + "/" + stem + "progress.csv";
  {
    std::ofstream f(csv);
    f << "iteration, mean_reward,success_rate\n0,-100,0\n1,-50,0.2\n2,-20,0.5\n3,-10,0.9\n";
  }
  ok.push_back(cli::PlotLearningCurve(dir + "/" + stem + "curve", csv, "iteration", {"mean_reward", "success_rate"}));
  // The training curve of `moeps train`: test-set columns filled on some rows only (empty cells elsewhere).
  const std::string train_csv = dir + "/" + stem + "metrics.csv";
  {
    std::ofstream f(train_csv);
    f << "iteration,mean_reward,success_rate,env_samples,test_reward,test_success,seconds\n"
         "1,-100,0,10,,,0.1\n2,-50,0.2,20,-40,0.1,0.2\n3,-20,0.5,30,,,0.3\n4,-10,0.9,40,-5,0.8,0.4\n";
  }
  ok.push_back(cli::PlotTrainingCurve(dir + "/" + stem + "traincurve", train_csv, "env_samples"));
  // Scatter: two groups (one empty), two marks, one box.
  Eigen::Matrix2Xd pts(2, 3);
  pts << -0.5, -0.6, -0.4, 0.1, -0.2, 0.3;
  ok.push_back(cli::PlotScatter(dir + "/" + stem + "scatter", {{0, pts}, {3, Eigen::Matrix2Xd(2, 0)}},
                                {{0, Eigen::Vector2d(-0.5, 0.0)}, {3, Eigen::Vector2d(-0.9, 0.2)}},
                                {{Eigen::Vector2d(-1.37, -0.76), Eigen::Vector2d(0.0, 0.76)}}, "landing points",
                                "x [m]", "y [m]"));
  return ok;
}

const std::vector<std::string> kPictures = {"coverage", "postures", "heat", "curve", "traincurve", "scatter"};

}  // namespace

BOOST_AUTO_TEST_CASE(writes_data_scripts_and_pictures) {
  TempDir tmp;
  const std::string dir = tmp.path + "/sub/dir";  // the writers create missing directories
  const std::vector<bool> ok = WriteAll(dir, "");
  const bool gnuplot = HaveGnuplot();
  for (size_t i = 0; i < kPictures.size(); ++i) {
    const std::string p = dir + "/" + kPictures[i];
    BOOST_TEST_CONTEXT(kPictures[i]) {
      if (kPictures[i] != "curve" && kPictures[i] != "traincurve")
        BOOST_TEST(Exists(p + ".dat"));  // the learning curve's data is the CSV
      BOOST_TEST(Exists(p + ".gp"));
      if (gnuplot) {
        BOOST_TEST(ok[i]);
        BOOST_TEST(IsPng(p + ".png"));
        BOOST_TEST(Exists(p + ".svg"));
      } else {
        BOOST_TEST(!ok[i]);
      }
    }
  }
  if (!gnuplot) BOOST_TEST_MESSAGE("gnuplot is not installed: pictures not checked");
}

BOOST_AUTO_TEST_CASE(missing_gnuplot_writes_data_and_returns_false) {
  TempDir tmp;
  std::vector<bool> ok;
  {
    NoGnuplot guard(tmp.path + "/empty-bin");
    BOOST_CHECK_NO_THROW(ok = WriteAll(tmp.path, "nognuplot_"));
  }
  BOOST_REQUIRE(ok.size() == kPictures.size());
  for (size_t i = 0; i < kPictures.size(); ++i) {
    const std::string p = tmp.path + "/nognuplot_" + kPictures[i];
    BOOST_TEST_CONTEXT(kPictures[i]) {
      BOOST_TEST(!ok[i]);
      if (kPictures[i] != "curve" && kPictures[i] != "traincurve") BOOST_TEST(Exists(p + ".dat"));
      BOOST_TEST(Exists(p + ".gp"));
      BOOST_TEST(!Exists(p + ".png"));
    }
  }
  // PATH is back: gnuplot (if installed) is found again.
  BOOST_TEST(std::getenv("PATH") != nullptr);
}

BOOST_AUTO_TEST_CASE(data_files_hold_the_numbers) {
  TempDir tmp;
  WriteAll(tmp.path, "");
  // Postures: 2 targets x 3 indices; the first posture's first row is the base.
  std::ifstream in(tmp.path + "/postures.dat");
  std::string line;
  while (std::getline(in, line) && (line.empty() || line[0] == '#')) {
  }
  BOOST_TEST(line == "0 0 0");
  // The script draws from the data file and names both outputs.
  std::ifstream gp(tmp.path + "/heat.gp");
  const std::string script((std::istreambuf_iterator<char>(gp)), std::istreambuf_iterator<char>());
  BOOST_TEST(script.find("heat.dat") != std::string::npos);
  BOOST_TEST(script.find("heat.png") != std::string::npos);
  BOOST_TEST(script.find("with image") != std::string::npos);
  std::ifstream cgp(tmp.path + "/curve.gp");
  const std::string curve((std::istreambuf_iterator<char>(cgp)), std::istreambuf_iterator<char>());
  BOOST_TEST(curve.find("using 1:2") != std::string::npos);  // iteration vs mean_reward (header spaces trimmed)
  BOOST_TEST(curve.find("using 1:3") != std::string::npos);  // iteration vs success_rate
  BOOST_TEST(curve.find("set datafile separator ','") != std::string::npos);
  // Scatter: the points, then the marks, then the box (centre first), one index each.
  std::ifstream sd(tmp.path + "/scatter.dat");
  const std::string sdat((std::istreambuf_iterator<char>(sd)), std::istreambuf_iterator<char>());
  BOOST_TEST(sdat.find("-0.5 0.1 0\n-0.6 -0.2 0\n-0.4 0.3 0\n") != std::string::npos);
  BOOST_TEST(sdat.find("-0.5 0 0\n-0.9 0.2 3\n") != std::string::npos);
  BOOST_TEST(sdat.find("-0.685 0 -1.37 0 -0.76 0.76\n") != std::string::npos);
}

BOOST_AUTO_TEST_CASE(bad_input_names_the_field) {
  TempDir tmp;
  const std::string p = tmp.path + "/x";
  Eigen::VectorXd lo(2), hi(2);
  lo << 0, 0;
  hi << 1, 1;
  BOOST_CHECK_EXCEPTION(cli::PlotContextCoverage(p, lo, hi, {Eigen::Vector2d(0.5, 0.5)}, {}, {1.0}),
                        std::invalid_argument, (MessageHas{"covariances.size() = 0"}));
  BOOST_CHECK_EXCEPTION(cli::PlotContextCoverage(p, lo, hi, {Eigen::Vector2d(0.5, 0.5)},
                                                 {Eigen::Matrix2d(Eigen::Vector2d(1.0, -1.0).asDiagonal())}, {1.0}),
                        std::invalid_argument, (MessageHas{"covariances[0]", "semi-definite"}));
  BOOST_CHECK_EXCEPTION(cli::PlotReacherPostures(p, PlanarReacher::Obstacles(), {Eigen::Vector2d(5, 0)}, {}),
                        std::invalid_argument, (MessageHas{"postures.size() = 0"}));
  BOOST_CHECK_EXCEPTION(cli::PlotSuccessHeatmap(p, Eigen::VectorXd::LinSpaced(3, 0, 1),
                                                Eigen::VectorXd::LinSpaced(2, 0, 1), Eigen::MatrixXd::Zero(3, 2), "t"),
                        std::invalid_argument, (MessageHas{"success = 3 x 2", "2 x 3"}));
  BOOST_CHECK_EXCEPTION(
      cli::PlotSuccessHeatmap(p, Eigen::VectorXd::LinSpaced(2, 0, 1), Eigen::VectorXd::LinSpaced(2, 0, 1),
                              Eigen::MatrixXd::Constant(2, 2, 1.5), "t"),
      std::invalid_argument, (MessageHas{"success(0, 0) = 1.5"}));
  {
    std::ofstream f(tmp.path + "/p.csv");
    f << "iteration,mean_reward\n0,1\n";
  }
  BOOST_CHECK_EXCEPTION(cli::PlotLearningCurve(p, tmp.path + "/p.csv", "iteration", {"reward"}), std::invalid_argument,
                        (MessageHas{"y_columns[0] = 'reward'", "iteration, mean_reward"}));
  BOOST_CHECK_EXCEPTION(cli::PlotLearningCurve(p, tmp.path + "/missing.csv", "iteration", {"mean_reward"}),
                        std::invalid_argument, (MessageHas{"csv_path", "missing.csv"}));
  {
    std::ofstream f(tmp.path + "/t.csv");
    f << "iteration,mean_reward,success_rate,test_reward,test_success\n1,1,0,2,0.5\n";
  }
  BOOST_CHECK_EXCEPTION(cli::PlotTrainingCurve(p, tmp.path + "/t.csv", "env_samples"), std::invalid_argument,
                        (MessageHas{"'env_samples'", "test_success"}));
  BOOST_CHECK_EXCEPTION(cli::PlotTrainingCurve(p, tmp.path + "/missing.csv", "iteration"), std::invalid_argument,
                        (MessageHas{"csv_path", "missing.csv"}));
  BOOST_CHECK_EXCEPTION(cli::PlotScatter(p, {{0, Eigen::Matrix2Xd(2, 0)}}, {}, {}, "t", "x", "y"),
                        std::invalid_argument, (MessageHas{"groups/marks", "at least one point"}));
  BOOST_CHECK_EXCEPTION(cli::PlotScatter(p, {{-1, Eigen::Matrix2Xd::Zero(2, 1)}}, {}, {}, "t", "x", "y"),
                        std::invalid_argument, (MessageHas{"groups[0] colour = -1"}));
  BOOST_CHECK_EXCEPTION(cli::PlotScatter(p, {}, {{0, Eigen::Vector2d(std::nan(""), 0.0)}}, {}, "t", "x", "y"),
                        std::invalid_argument, (MessageHas{"marks[0] point"}));
  BOOST_CHECK_EXCEPTION(cli::PlotScatter(p, {}, {{0, Eigen::Vector2d::Zero()}},
                                         {{Eigen::Vector2d(1.0, 0.0), Eigen::Vector2d(0.0, 1.0)}}, "t", "x", "y"),
                        std::invalid_argument, (MessageHas{"boxes[0]", "lo <= hi"}));
}

BOOST_AUTO_TEST_SUITE(curves)

namespace {

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  BOOST_REQUIRE(static_cast<bool>(out));
}

cli::CurveRun Run(std::vector<double> x, std::vector<double> y) {
  cli::CurveRun r;
  r.samples = std::move(x);
  r.values = std::move(y);
  return r;
}

}  // namespace

// Two runs with known values: the mean and 2 SE where both span x, the one run's value (no SE) where only it
// does, nothing where none does; linear interpolation between rows.
BOOST_AUTO_TEST_CASE(mean_and_two_standard_errors_over_the_runs_that_span_x) {
  const std::vector<cli::CurveRun> runs = {Run({0, 100, 200}, {0, 1, 2}), Run({0, 100}, {2, 3}),
                                           Run({300, 400}, {7, 7})};
  const cli::CurveBand b = cli::AggregateCurves(runs, 250.0, 6);  // x = 0, 50, ..., 250
  BOOST_TEST_REQUIRE(b.x.size() == 6u);
  BOOST_TEST(b.x[1] == 50.0);
  BOOST_TEST(b.runs[0] == 2);
  BOOST_TEST(b.mean[0] == 1.0);
  BOOST_TEST(b.two_se[0] == 2.0, boost::test_tools::tolerance(1e-14));  // sd sqrt(2), n 2
  BOOST_TEST(b.mean[1] == 1.5);                                         // 0.5 and 2.5
  BOOST_TEST(b.runs[2] == 2);
  BOOST_TEST(b.mean[2] == 2.0);  // 1 and 3, x = 100 is the second run's last row
  BOOST_TEST(b.runs[3] == 1);
  BOOST_TEST(b.mean[3] == 1.5);
  BOOST_TEST(std::isnan(b.two_se[3]));
  BOOST_TEST(b.runs[5] == 0);
  BOOST_TEST(std::isnan(b.mean[5]));
  BOOST_CHECK_EXCEPTION(cli::AggregateCurves(runs, 0.0, 6), std::invalid_argument, MessageHas({"x_max = 0"}));
  BOOST_CHECK_EXCEPTION(cli::AggregateCurves(runs, 10.0, 1), std::invalid_argument, MessageHas({"points = 1"}));
  BOOST_CHECK_EXCEPTION(cli::AggregateCurves({}, 10.0, 5), std::invalid_argument, MessageHas({"runs"}));
}

// A run directory: rows without the column are skipped, the last row gives the iteration and samples, the
// config its budget; every malformed file names the file, the line and the column.
BOOST_AUTO_TEST_CASE(reads_a_run_and_names_what_is_wrong) {
  TempDir tmp;
  const std::string header = "iteration,phase,env_samples,test_reward\n";
  WriteText(tmp.path + "/metrics.csv", header + "1,add,10,\n2,add,20,-3.5\n3,add,30,\n4,add,40,-1.25\n5,add,55,\n");
  cli::CurveRun r = cli::ReadCurveRun(tmp.path, "test_reward");
  BOOST_TEST(r.samples == (std::vector<double>{20, 40}));
  BOOST_TEST(r.values == (std::vector<double>{-3.5, -1.25}));
  BOOST_TEST(r.last_iteration == 5);
  BOOST_TEST(r.last_samples == 55.0);
  BOOST_TEST(r.total_iterations == -1);
  moeps::SvslConfig config = moeps::SvslConfig::Preset("planar-reacher");
  WriteText(tmp.path + "/config.txt", config.Serialize() + moeps::SvslRunSettings().Serialize());
  r = cli::ReadCurveRun(tmp.path, "test_reward");
  BOOST_TEST(r.total_iterations == config.total_iterations());

  const std::string m = tmp.path + "/metrics.csv";
  WriteText(m, header + "1,add,10,-1\n2,add,9,-1\n");
  BOOST_CHECK_EXCEPTION(cli::ReadCurveRun(tmp.path, "test_reward"), std::invalid_argument,
                        MessageHas({m + ":3 env_samples = 9", "must not decrease"}));
  WriteText(m, header + "1,add,10,-1x\n");
  BOOST_CHECK_EXCEPTION(cli::ReadCurveRun(tmp.path, "test_reward"), std::invalid_argument,
                        MessageHas({m + ":2 test_reward"}));
  WriteText(m, header + "1,add,10,nan\n");
  BOOST_CHECK_EXCEPTION(cli::ReadCurveRun(tmp.path, "test_reward"), std::invalid_argument,
                        MessageHas({m + ":2 test_reward", "finite"}));
  WriteText(m, header + "1,add,10\n");
  BOOST_CHECK_EXCEPTION(cli::ReadCurveRun(tmp.path, "test_reward"), std::invalid_argument,
                        MessageHas({m + ":2", "one cell per header column (4)"}));
  WriteText(m, header + "1,add,10,\n");
  BOOST_CHECK_EXCEPTION(cli::ReadCurveRun(tmp.path, "test_reward"), std::invalid_argument,
                        MessageHas({"column test_reward", "--eval-every"}));
  BOOST_CHECK_EXCEPTION(cli::ReadCurveRun(tmp.path, "test_success"), std::invalid_argument,
                        MessageHas({"'test_success'", "columns: iteration, phase, env_samples, test_reward"}));
  WriteText(m, header + "1,add,10,-1\n");
  WriteText(tmp.path + "/config.txt", "components = -3\n");
  BOOST_CHECK_EXCEPTION(cli::ReadCurveRun(tmp.path, "test_reward"), std::invalid_argument, MessageHas({"components"}));
}

// The command end to end: curves.csv holds the band, curves.json each run's last value and budget share.
BOOST_AUTO_TEST_CASE(writes_the_band_and_the_runs) {
  TempDir tmp;
  for (int i = 0; i < 2; ++i) {
    const std::string dir = tmp.path + "/run" + std::to_string(i);
    BOOST_REQUIRE(::mkdir(dir.c_str(), 0755) == 0);
    WriteText(dir + "/metrics.csv", "iteration,env_samples,test_reward\n1,0," + std::to_string(i) + "\n2,100," +
                                        std::to_string(2 + i) + "\n");
  }
  cli::CurvesOptions o;
  o.runs = {tmp.path + "/run0", tmp.path + "/run1"};
  o.out = tmp.path + "/out";
  o.points = 3;
  BOOST_TEST(cli::CmdCurves(o) == 0);
  std::ifstream in(o.out + "/curves.csv");
  std::stringstream text;
  text << in.rdbuf();
  BOOST_TEST(text.str() == "env_samples,mean,two_se,runs\n0,0.5,1,2\n50,1.5,1,2\n100,2.5,1,2\n");
  std::ifstream js(o.out + "/curves.json");
  const nlohmann::json j = nlohmann::json::parse(js);
  BOOST_TEST(j["runs"].size() == 2u);
  BOOST_TEST(j["runs"][1]["last_value"].get<double>() == 3.0);
  BOOST_TEST(j["x_max"].get<double>() == 100.0);
}

BOOST_AUTO_TEST_SUITE_END()
