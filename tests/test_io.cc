// Tests of the I/O layer: whole-file reads (directories, missing files), atomic writes (no .tmp left after a
// failure, the reason named), the JSON helpers and writers (valid JSON, NaN / Inf as null, exact numbers), and
// the config parser's number and key rules (ranges per key, duplicate keys, absurd-but-finite values).
#define BOOST_TEST_MODULE io
#include <boost/test/unit_test.hpp>

#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "moeps/common/check.h"
#include "moeps/common/config_text.h"
#include "moeps/common/files.h"
#include "moeps/common/json.h"
#include "moeps/objectives/svsl/config.h"
#include "moeps/rollouts/skill_eval.h"
#include "test_util.h"

using moeps::Json;
using moeps::SvslConfig;
using moeps_test::MessageHas;

namespace {

bool Exists(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0;
}

const double kNan = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

}  // namespace

BOOST_AUTO_TEST_SUITE(files)

BOOST_AUTO_TEST_CASE(reading_a_directory_or_a_missing_file_names_the_path_and_reason) {
  BOOST_CHECK_EXCEPTION(moeps::ReadTextFile("."), std::invalid_argument, (MessageHas{".: is a directory"}));
  BOOST_CHECK_EXCEPTION(moeps::ReadTextFile("/nonexistent-moeps/x.txt"), std::invalid_argument,
                        (MessageHas{"/nonexistent-moeps/x.txt: No such file or directory"}));
}

BOOST_AUTO_TEST_CASE(atomic_write_round_trip_and_failures) {
  const std::string path = "test_io_atomic.txt";
  moeps::WriteTextAtomically(path, "one\n");
  moeps::WriteTextAtomically(path, std::string("two\0three\n", 10));
  BOOST_TEST(moeps::ReadTextFile(path) == std::string("two\0three\n", 10));
  BOOST_TEST(!Exists(path + ".tmp"));
  std::remove(path.c_str());
  // A missing folder: the error names the path and the system's reason.
  BOOST_CHECK_EXCEPTION(moeps::WriteTextAtomically("/nonexistent-moeps/out.txt", "x"), std::runtime_error,
                        (MessageHas{"/nonexistent-moeps/out.txt: cannot be written: No such file or directory"}));
  // The rename fails (the target is a non-empty directory): the .tmp file is removed, the target untouched.
  const std::string dir = "test_io_target_dir";
  ::mkdir(dir.c_str(), 0755);
  moeps::WriteTextAtomically(dir + "/keep.txt", "k");
  BOOST_CHECK_EXCEPTION(moeps::WriteTextAtomically(dir, "x"), std::runtime_error,
                        (MessageHas{dir + ": cannot be written: "}));
  BOOST_TEST(!Exists(dir + ".tmp"));
  BOOST_TEST(moeps::ReadTextFile(dir + "/keep.txt") == "k");
  std::remove((dir + "/keep.txt").c_str());
  ::rmdir(dir.c_str());
}

BOOST_AUTO_TEST_CASE(a_full_disk_is_reported_and_leaves_no_tmp) {
  // /dev/full fails every write with ENOSPC; writing needs a folder where path.tmp can be created, so this
  // uses a symbolic link named *.tmp pointing at /dev/full.
  if (!Exists("/dev/full")) return;
  const std::string path = "test_io_full.txt";
  std::remove((path + ".tmp").c_str());
  BOOST_REQUIRE(::symlink("/dev/full", (path + ".tmp").c_str()) == 0);
  BOOST_CHECK_EXCEPTION(moeps::WriteTextAtomically(path, std::string(1 << 16, 'x')), std::runtime_error,
                        (MessageHas{path + ": cannot be written: No space left on device"}));
  BOOST_TEST(!Exists(path + ".tmp"));
  BOOST_TEST(!Exists(path));
}

BOOST_AUTO_TEST_SUITE_END()

BOOST_AUTO_TEST_SUITE(json)

BOOST_AUTO_TEST_CASE(non_finite_numbers_are_null_and_numbers_round_trip) {
  Json j;
  j["not_a_number"] = kNan;
  j["plus_infinite"] = kInf;
  j["minus_infinite"] = -kInf;
  j["third"] = 1.0 / 3.0;
  j["tiny"] = std::numeric_limits<double>::denorm_min();
  j["big"] = std::numeric_limits<double>::max();
  j["count"] = 4294967297LL;
  j["name"] = std::string("a \"quoted\"\n\x01 path\xff");  // control characters and invalid UTF-8
  j["rows"] = moeps::JsonRows((Eigen::MatrixXd(2, 2) << 1, kNan, -0.0, 2.5).finished());
  const std::string text = moeps::JsonText(j);
  BOOST_TEST(text.back() == '\n');
  BOOST_TEST(text.find("nan") == std::string::npos, text);
  BOOST_TEST(text.find("inf\n") == std::string::npos, text);
  BOOST_TEST(text.find("inf,") == std::string::npos, text);
  const Json back = moeps::ParseJson(text, "test");
  BOOST_TEST(back["not_a_number"].is_null());
  BOOST_TEST(back["plus_infinite"].is_null());
  BOOST_TEST(back["minus_infinite"].is_null());
  BOOST_TEST(back["third"].get<double>() == 1.0 / 3.0);
  BOOST_TEST(back["tiny"].get<double>() == std::numeric_limits<double>::denorm_min());
  BOOST_TEST(back["big"].get<double>() == std::numeric_limits<double>::max());
  BOOST_TEST(back["count"].get<long long>() == 4294967297LL);
  BOOST_TEST(back["rows"][0][1].is_null());
  BOOST_TEST(std::signbit(back["rows"][1][0].get<double>()));
  // Keys stay in the order they were written.
  BOOST_TEST(text.find("\"not_a_number\"") < text.find("\"rows\""));
  BOOST_CHECK_EXCEPTION(moeps::ParseJson("{\"a\": nan}", "x.json"), std::invalid_argument,
                        (MessageHas{"x.json: invalid JSON"}));
}

BOOST_AUTO_TEST_CASE(write_json_atomically) {
  const std::string path = "test_io.json";
  Json j = {{"a", 1}, {"b", kNan}};
  moeps::WriteJsonAtomically(path, j);
  const Json back = moeps::ParseJson(moeps::ReadTextFile(path), path);
  BOOST_TEST(back["a"].get<int>() == 1);
  BOOST_TEST(back["b"].is_null());
  std::remove(path.c_str());
}

BOOST_AUTO_TEST_CASE(skill_eval_report_json_is_valid_with_non_finite_fields) {
  moeps::SkillEvalReport r;
  r.mean_reward = -1.1045796123456789;
  r.mixture_entropy = -kInf;  // an empty model's entropy
  r.mean_distance = kNan;
  r.components = 51;
  r.episodes = 2240;
  r.punished_rate = 0.0325;
  const std::string text = r.Json();
  BOOST_TEST(text.find('\n') == std::string::npos);
  const Json back = moeps::ParseJson(text, "eval");
  BOOST_TEST(back["mean_reward"].get<double>() == -1.1045796123456789);  // all digits, not 10
  BOOST_TEST(back["mixture_entropy"].is_null());
  BOOST_TEST(back["mean_distance"].is_null());
  BOOST_TEST(back["components"].get<int>() == 51);
  BOOST_TEST(back["episodes"].get<long>() == 2240);
  BOOST_TEST(back["punished_rate"].get<double>() == 0.0325);
  BOOST_TEST(back["unstable_rate"].get<double>() == 0.0);
  BOOST_TEST(back.size() == 14u);
}

BOOST_AUTO_TEST_SUITE_END()

BOOST_AUTO_TEST_SUITE(config)

BOOST_AUTO_TEST_CASE(integer_keys_do_not_wrap) {
  SvslConfig c;
  BOOST_CHECK_EXCEPTION(c.Set("components", "4294967297"), std::invalid_argument,
                        (MessageHas{"components = '4294967297': must be an integer in [1, 100000]"}));
  BOOST_CHECK_EXCEPTION(c.Set("iterations_per_component", "1073741824"), std::invalid_argument,
                        (MessageHas{"iterations_per_component = '1073741824': must be an integer in [1, 100000000]"}));
  // The run settings (seed, threads, checkpoint_every) are not config keys any more; they wrap no more than these.
  moeps::SvslRunSettings run;
  BOOST_CHECK_EXCEPTION(c.Set("threads", "2"), std::invalid_argument, (MessageHas{"is a run setting"}));
  BOOST_CHECK_EXCEPTION(run.Set("threads", "1000"), std::invalid_argument, (MessageHas{"threads = '1000'"}));
  BOOST_CHECK_EXCEPTION(c.Set("buffer_component", "-1"), std::invalid_argument,
                        (MessageHas{"buffer_component = '-1'"}));
  BOOST_CHECK_EXCEPTION(c.Set("samples_component", "1.5"), std::invalid_argument,
                        (MessageHas{"samples_component = '1.5'"}));
  BOOST_CHECK_EXCEPTION(run.Set("seed", "-1"), std::invalid_argument, (MessageHas{"seed = '-1'"}));
  BOOST_CHECK_EXCEPTION(run.Set("checkpoint_every", "4294967297"), std::invalid_argument,
                        (MessageHas{"checkpoint_every = '4294967297'"}));
  c.Set("components", "+7");
  BOOST_TEST(c.components == 7);
  // The product that the schedule counts in an int.
  c.Set("components", "100000");
  c.Set("iterations_per_component", "100000");
  std::string why;
  BOOST_TEST(!c.IsValid(&why));
  BOOST_TEST(why.find("iterations_per_component = 100000: components x iterations_per_component") == 0u, why);
}

BOOST_AUTO_TEST_CASE(doubles_and_long_values) {
  SvslConfig c;
  c.Set("alpha", "4.9406564584124654e-324");  // subnormal: exact
  BOOST_TEST(c.alpha == std::numeric_limits<double>::denorm_min());
  BOOST_TEST(c.Get("alpha") == "4.94065645841247e-324");
  for (const char* v : {"nan", "inf", "1e400", "0x1p3", "1.5x", ""})
    BOOST_CHECK_EXCEPTION(c.Set("beta", v), std::invalid_argument, (MessageHas{"beta = '"}));
  try {
    // Overflows: a 10 MB value is not echoed whole.
    c.Set("alpha", std::string(10000000, '1'));  // NOLINT(bugprone-string-constructor): 10 MB on purpose
    BOOST_FAIL("no exception");
  } catch (const std::invalid_argument& e) {
    BOOST_TEST(std::string(e.what()).size() < 300u);
    BOOST_TEST(std::string(e.what()).find("(10000000 characters)") != std::string::npos);
  }
  // Every value the writer produces reads back to the same config.
  SvslConfig d = SvslConfig::Preset("reacher5-svsl-eq15");
  d.value_bandwidth = 0.1 + 0.2;
  SvslConfig e;
  e.ApplyText(d.Serialize(), "config.txt");
  BOOST_TEST(e.Serialize() == d.Serialize());
  BOOST_TEST(e.value_bandwidth == 0.1 + 0.2);
}

BOOST_AUTO_TEST_CASE(duplicate_keys_name_both_lines) {
  SvslConfig c;
  BOOST_CHECK_EXCEPTION(c.ApplyText("alpha = 1\n# comment\nbeta = 2\n alpha=3 \n", "run.cfg"), std::invalid_argument,
                        (MessageHas{"run.cfg: line 4: alpha = '3': config key 'alpha' is set twice (lines 1 and 4)"}));
  BOOST_CHECK_EXCEPTION(c.ApplyText("alpha = 1\npreset = planar-reacher-small\n", "run.cfg"), std::invalid_argument,
                        (MessageHas{"run.cfg: line 2: preset must come before every other key", "line 1"}));
  SvslConfig d;
  d.ApplyText("preset = planar-reacher-small\nalpha = 0.5\n", "run.cfg");
  BOOST_TEST(d.components == 4);
  BOOST_TEST(d.alpha == 0.5);
}

BOOST_AUTO_TEST_CASE(an_unknown_key_names_the_nearest_known_one_when_it_is_near) {
  const std::vector<std::string> known{"alpha", "beta", "epsilon", "epsilon_component", "samples"};
  BOOST_TEST(moeps::NearestName("epsilom", known) == "epsilon");                     // one replacement
  BOOST_TEST(moeps::NearestName("alpah", known) == "alpha");                         // two neighbours swapped
  BOOST_TEST(moeps::NearestName("epsilon_componet", known) == "epsilon_component");  // one deletion
  BOOST_TEST(moeps::NearestName("sampless", known) == "samples");                    // one insertion
  BOOST_TEST(moeps::NearestName("kl_bound", known) == "");                           // nothing near
  BOOST_TEST(moeps::NearestName("ab", known) == "");  // two letters: one edit at most (max(1, 2 / 3))
  BOOST_TEST(moeps::NearestName("beat", known) == "beta");
  BOOST_TEST(moeps::NearestName("x", std::vector<std::string>{}) == "");
  BOOST_TEST(moeps::JoinNames(known) == "alpha, beta, epsilon, epsilon_component, samples");
  BOOST_TEST(moeps::JoinNames({"alpha"}) == "alpha");
  BOOST_TEST(moeps::JoinNames({}) == "");
  SvslConfig c;
  BOOST_CHECK_EXCEPTION(c.ApplyText("epsilon_componet = 0.1\n", "run.cfg"), std::invalid_argument,
                        (MessageHas{"run.cfg: line 1: unknown SVSL config key 'epsilon_componet'; did you mean "
                                    "'epsilon_component'? (known: preset, "}));
  BOOST_CHECK_EXCEPTION(c.ApplyText("kl_bound = 0.1\n", "run.cfg"), std::invalid_argument,
                        (MessageHas{"unknown SVSL config key 'kl_bound' (known: preset, "}));
  BOOST_TEST(moeps::WithoutFieldPrefix("hireps.kappa = 2: must be in [0, 1]", "hireps.") ==
             "kappa = 2: must be in [0, 1]");
  BOOST_TEST(moeps::WithoutFieldPrefix("kappa = 2", "hireps.") == "kappa = 2");
}

BOOST_AUTO_TEST_CASE(absurd_but_finite_values_are_rejected_at_validation) {
  struct Case {
    const char* key;
    const char* value;
    const char* message;
  };
  const Case cases[] = {
      {"alpha", "1e308", "alpha = 1e+308: must be at most 1e6"},
      {"beta", "1e300", "beta = 1e+300: must be at most 1e6"},
      {"beta_w", "1e7", "beta_w = 10000000: must be at most 1e6"},
      {"epsilon_component", "1e300", "epsilon_component = 1e+300: must be at most 10"},
      {"epsilon_context", "11", "epsilon_context = 11: must be at most 10"},
      {"epsilon_prior", "100", "epsilon_prior = 100: must be at most 10"},
      {"init_context_std", "1e200", "init_context_std = 1e+200: must be at most 1e6"},
      {"init_expert_std", "1e200", "init_expert_std = 1e+200"},
      {"entropy_bound_h0", "-1e300", "entropy_bound_h0 = -1e+300"},
      {"value_bandwidth", "1e-300", "value_bandwidth = 1e-300"},
  };
  for (const Case& k : cases) {
    SvslConfig c;
    c.Set(k.key, k.value);  // parses: a finite number
    BOOST_CHECK_EXCEPTION(c.Validate(), std::invalid_argument, (MessageHas{k.message}));
  }
  // The presets and the values measured to work stay valid.
  for (const std::string& name : SvslConfig::PresetNames()) BOOST_CHECK_NO_THROW(SvslConfig::Preset(name).Validate());
  SvslConfig ok;
  ok.Set("epsilon_component", "3");
  ok.Set("alpha", "1e6");
  BOOST_CHECK_NO_THROW(ok.Validate());
}

BOOST_AUTO_TEST_SUITE_END()
