// libFuzzer target: Mixture::Parse, the reader of model files (model.txt, `moeps eval --model`, the model
// block of a checkpoint). Properties beyond "no crash": an accepted model serialises and parses back to an
// equal model with the same text (exact round trip), and a model of moderate numbers gives log gating and
// log responsibilities without NaN at its first component's context mean and expert mean.
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

#include "fuzz_util.h"
#include "moeps/models/mixture.h"

namespace {

// True if every number of the model is below 1e50 in magnitude and every Cholesky diagonal above 1e-50: then
// densities at the first component's own means cannot overflow into inf - inf.
bool Moderate(const moeps::Mixture& m) {
  auto small = [](const Eigen::MatrixXd& x) { return x.size() == 0 || x.cwiseAbs().maxCoeff() < 1e50; };
  auto diag_ok = [](const Eigen::MatrixXd& l) { return l.size() == 0 || l.diagonal().minCoeff() > 1e-50; };
  for (int o = 0; o < m.size(); ++o) {
    const auto& e = m.expert(o);
    const auto& c = m.context(o);
    if (!small(e.gain()) || !small(e.offset()) || !small(e.cholesky()) || !diag_ok(e.cholesky())) return false;
    if (!small(c.mean()) || !small(c.cholesky()) || !diag_ok(c.cholesky())) return false;
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text = moeps_fuzz::AsText(data, size);
  moeps::Mixture model;
  if (!moeps_fuzz::Accepts([&] { model = moeps::Mixture::Parse(text, "fuzz"); })) return 0;

  const std::string serialized = model.Serialize();
  moeps::Mixture again;
  try {
    again = moeps::Mixture::Parse(serialized, "serialized");
  } catch (const std::invalid_argument& e) {
    FUZZ_CHECK(false, std::string("an accepted model does not read back: ") + e.what());
  }
  FUZZ_CHECK(again == model, "model round trip changed a number");
  FUZZ_CHECK(again.Serialize() == serialized, "model round trip changed the text");

  if (model.size() == 0 || !Moderate(model)) return 0;
  const Eigen::MatrixXd c = model.context(0).mean().transpose();
  const Eigen::MatrixXd theta =
      (model.expert(0).gain() * model.context(0).mean() + model.expert(0).offset()).transpose();
  const Eigen::MatrixXd gating = model.LogGating(c);
  FUZZ_CHECK(!gating.array().isNaN().any(), "log gating is NaN at the first context mean");
  const Eigen::MatrixXd resp = model.LogResponsibilities(c, theta);
  FUZZ_CHECK(!resp.array().isNaN().any(), "log responsibilities are NaN at the first component's means");
  return 0;
}
