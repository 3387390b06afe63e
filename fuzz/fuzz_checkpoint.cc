// libFuzzer target: the SVSL checkpoint reader (SvslTrainer::LoadCheckpoint, `moeps train --resume`). It reads
// a path, so every input is written to one temporary file first. The trainer is set up as the planar reacher's
// (context box [4.5, 7] x [-6, 6], d = 10), the task whose checkpoints make up the seed corpus.
//
// Properties beyond "no crash": an accepted checkpoint serialises to a text that loads again and serialises
// to the same text (resume is exact), and training goes on from it: one Step() (on the planar reacher's
// reward) may reject bad data only with std::invalid_argument / std::runtime_error.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

#include "fuzz_util.h"
#include "moeps/objectives/svsl/trainer.h"
#include "moeps/rollouts/planar_reacher.h"

namespace {

std::string g_path;

void RemoveTemp() {
  if (!g_path.empty()) std::remove(g_path.c_str());
}

const std::string& TempPath() {
  if (g_path.empty()) {
    const char* dir = std::getenv("TMPDIR");
    std::string tmpl = std::string(dir && *dir ? dir : "/tmp") + "/moeps_fuzz_checkpoint_XXXXXX";
    const int fd = mkstemp(tmpl.data());
    FUZZ_CHECK(fd >= 0, "cannot create a temporary file in " + tmpl);
    close(fd);
    g_path = tmpl;
    std::atexit(RemoveTemp);
  }
  return g_path;
}

void WriteFile(const std::string& path, const std::string& text) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  FUZZ_CHECK(f != nullptr, "cannot open " + path);
  FUZZ_CHECK(std::fwrite(text.data(), 1, text.size(), f) == text.size(), "cannot write " + path);
  FUZZ_CHECK(std::fclose(f) == 0, "cannot close " + path);
}

moeps::SvslTrainer Load(const std::string& text, const moeps::PlanarReacher& task) {
  WriteFile(TempPath(), text);
  return moeps::SvslTrainer::LoadCheckpoint(
      TempPath(), /*task=*/"", task.context_lower(), task.context_upper(), task.parameter_dim(),
      [&task](const Eigen::MatrixXd& c, const Eigen::MatrixXd& theta, moeps::SampleEvaluation* out) {
        moeps::TaskOutcome o;
        task.Evaluate(c, theta, &o);
        out->reward = o.reward;
        out->success = task.Success(o);
      });
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const moeps::PlanarReacher task;
  const std::string text = moeps_fuzz::AsText(data, size);
  std::unique_ptr<moeps::SvslTrainer> trainer;
  std::string serialized;
  if (!moeps_fuzz::Accepts([&] {
        trainer = std::make_unique<moeps::SvslTrainer>(Load(text, task));
        serialized = trainer->SerializeCheckpoint();
      }))
    return 0;

  try {
    moeps::SvslTrainer again = Load(serialized, task);
    FUZZ_CHECK(again.SerializeCheckpoint() == serialized, "checkpoint round trip changed the text");
  } catch (const std::invalid_argument& e) {
    FUZZ_CHECK(false, std::string("an accepted checkpoint does not read back: ") + e.what());
  }

  if (!trainer->done()) moeps_fuzz::Accepts([&] { trainer->Step(); });
  return 0;
}
