// Stand-ins for the MuJoCo parts of rollouts/ (mujoco_env_mujoco.cc, reacher5_mujoco.cc, table_tennis_mujoco.cc)
// in a build without MuJoCo (MOEPS_WITH_MUJOCO=OFF): everything links, and every use throws std::invalid_argument
// "<what> = mujoco: this build of moeps has no MuJoCo (...)", the same shape as a missing NLopt, Ipopt or Ceres.
#include <string>

#include "moeps/common/check.h"
#include "moeps/rollouts/beerpong.h"
#include "moeps/rollouts/mujoco_env.h"
#include "moeps/rollouts/reacher5.h"
#include "moeps/rollouts/table_tennis_fg.h"
#include "moeps/rollouts/table_tennis.h"

namespace moeps {

namespace {
[[noreturn]] void NoMujoco(const std::string& what) {
  ThrowInvalid(what, "mujoco",
               "this build of moeps has no MuJoCo (configure with MOEPS_WITH_MUJOCO=ON; apt-get install "
               "libmujoco-dev libqhull-dev)");
}
}  // namespace

bool MujocoAvailable() { return false; }
std::string MujocoVersion() { NoMujoco("MujocoVersion"); }

struct MujocoModel::Impl {};
MujocoModel::MujocoModel() = default;
MujocoModel::~MujocoModel() = default;
std::shared_ptr<const MujocoModel> MujocoModel::FromString(const std::string&, const std::string&) {
  NoMujoco("MujocoModel::FromString");
}
std::shared_ptr<const MujocoModel> MujocoModel::FromFile(const std::string&) { NoMujoco("MujocoModel::FromFile"); }
int MujocoModel::nq() const { NoMujoco("MujocoModel"); }
int MujocoModel::nv() const { NoMujoco("MujocoModel"); }
int MujocoModel::nu() const { NoMujoco("MujocoModel"); }
int MujocoModel::nsite() const { NoMujoco("MujocoModel"); }
int MujocoModel::nmocap() const { NoMujoco("MujocoModel"); }
double MujocoModel::timestep() const { NoMujoco("MujocoModel"); }
int MujocoModel::JointId(const std::string&) const { NoMujoco("MujocoModel"); }
int MujocoModel::SiteId(const std::string&) const { NoMujoco("MujocoModel"); }
int MujocoModel::BodyId(const std::string&) const { NoMujoco("MujocoModel"); }
bool MujocoModel::JointLimited(int) const { NoMujoco("MujocoModel"); }
Eigen::Vector2d MujocoModel::JointRange(int) const { NoMujoco("MujocoModel"); }
int MujocoModel::MocapId(int) const { NoMujoco("MujocoModel"); }
std::vector<MujocoModel::JointMotor> MujocoModel::JointMotors() const { NoMujoco("MujocoModel"); }
const mjModel_* MujocoModel::raw() const { NoMujoco("MujocoModel"); }

MujocoEnv::MujocoEnv(std::shared_ptr<const MujocoModel>, MujocoEnvOptions) { NoMujoco("MujocoEnv"); }
MujocoEnv::~MujocoEnv() = default;
void MujocoEnv::Reset() { NoMujoco("MujocoEnv"); }
void MujocoEnv::SetState(const Eigen::Ref<const Eigen::VectorXd>&, const Eigen::Ref<const Eigen::VectorXd>&) {
  NoMujoco("MujocoEnv");
}
void MujocoEnv::SetMocapPosition(int, const Eigen::Vector3d&) { NoMujoco("MujocoEnv"); }
SimStatus MujocoEnv::Step(const Eigen::Ref<const Eigen::VectorXd>&, int) { NoMujoco("MujocoEnv"); }
SimStatus MujocoEnv::StepPd(const PdController&, const std::vector<MujocoModel::JointMotor>&,
                            const Eigen::Ref<const Eigen::VectorXd>&, const Eigen::Ref<const Eigen::VectorXd>&, int,
                            Eigen::VectorXd*) {
  NoMujoco("MujocoEnv");
}
SimStatus MujocoEnv::StepControlled(const std::function<bool(mjData_*)>&) { NoMujoco("MujocoEnv"); }
void MujocoEnv::UpdateKinematics() { NoMujoco("MujocoEnv"); }
Eigen::Map<const Eigen::VectorXd> MujocoEnv::qpos() const { NoMujoco("MujocoEnv"); }
Eigen::Map<const Eigen::VectorXd> MujocoEnv::qvel() const { NoMujoco("MujocoEnv"); }
Eigen::Map<const Eigen::VectorXd> MujocoEnv::qacc() const { NoMujoco("MujocoEnv"); }
Eigen::Map<const Eigen::VectorXd> MujocoEnv::qfrc_bias() const { NoMujoco("MujocoEnv"); }
Eigen::Map<const Eigen::VectorXd> MujocoEnv::ctrl() const { NoMujoco("MujocoEnv"); }
Eigen::Vector3d MujocoEnv::SitePosition(int) const { NoMujoco("MujocoEnv"); }
double MujocoEnv::time() const { NoMujoco("MujocoEnv"); }
int MujocoEnv::ncon() const { NoMujoco("MujocoEnv"); }
MujocoContact MujocoEnv::contact(int) const { NoMujoco("MujocoEnv"); }
int MujocoEnv::WarningCount() const { NoMujoco("MujocoEnv"); }
SimStatus MujocoEnv::Check(int) { NoMujoco("MujocoEnv"); }
SimStatus MujocoEnv::Fail(SimStatus) { NoMujoco("MujocoEnv"); }

Reacher5::Reacher5(Reacher5Options options) : options_(std::move(options)) { NoMujoco("task " + options_.name); }
void Reacher5::Evaluate(const Eigen::Ref<const Eigen::MatrixXd>&, const Eigen::Ref<const Eigen::MatrixXd>&,
                        TaskOutcome*) const {
  NoMujoco("task " + options_.name);
}
std::unique_ptr<TaskWorker> Reacher5::MakeWorker() const { NoMujoco("task " + options_.name); }
double Reacher5::BareLoop(const Eigen::Ref<const Eigen::MatrixXd>&, double*) const {
  NoMujoco("task " + options_.name);
}

TableTennisFg::TableTennisFg(TableTennisFgOptions options) : options_(std::move(options)) {
  NoMujoco("task " + options_.name);
}
void TableTennisFg::Evaluate(const Eigen::Ref<const Eigen::MatrixXd>&, const Eigen::Ref<const Eigen::MatrixXd>&,
                             TaskOutcome*) const {
  NoMujoco("task " + options_.name);
}
std::unique_ptr<TaskWorker> TableTennisFg::MakeWorker() const { NoMujoco("task " + options_.name); }

TableTennis::TableTennis(TableTennisOptions options) : options_(std::move(options)) {
  NoMujoco("task " + options_.name);
}
void TableTennis::Evaluate(const Eigen::Ref<const Eigen::MatrixXd>&, const Eigen::Ref<const Eigen::MatrixXd>&,
                           TaskOutcome*) const {
  NoMujoco("task " + options_.name);
}
std::unique_ptr<TaskWorker> TableTennis::MakeWorker() const { NoMujoco("task " + options_.name); }
TableTennisEpisode TableTennis::Simulate(const Eigen::Vector2d&, const Eigen::Vector3d&, const Eigen::Vector3d&,
                                         const Eigen::Ref<const Eigen::MatrixXd>&, Eigen::MatrixXd*) const {
  NoMujoco("task " + options_.name);
}
double TableTennis::BareLoop(const Eigen::Ref<const Eigen::MatrixXd>&, const Eigen::Ref<const Eigen::MatrixXd>&,
                             double*, long*) const {
  NoMujoco("task " + options_.name);
}
Eigen::Vector3d TableTennis::BladeNormal(const Eigen::Ref<const Eigen::VectorXd>&) const {
  NoMujoco("task " + options_.name);
}
Eigen::VectorXd TableTennis::StateQpos(const Eigen::Ref<const Eigen::VectorXd>&, const Eigen::Vector3d&) const {
  NoMujoco("task " + options_.name);
}

// The beer-pong task needs the simulator for its joint limits already.
Beerpong::Beerpong(BeerpongOptions options) : options_(std::move(options)) { NoMujoco("Beerpong"); }
Beerpong::~Beerpong() = default;
void Beerpong::Evaluate(const Eigen::Ref<const Eigen::MatrixXd>&, const Eigen::Ref<const Eigen::MatrixXd>&,
                        TaskOutcome*) const {
  NoMujoco("Beerpong");
}
std::unique_ptr<TaskWorker> Beerpong::MakeWorker() const { NoMujoco("Beerpong"); }
Eigen::VectorXd Beerpong::StateQpos(const Eigen::Matrix<double, 7, 1>&, const Eigen::Vector3d&) const {
  NoMujoco("Beerpong");
}
Beerpong::Trace Beerpong::Replay(const Eigen::Ref<const Eigen::VectorXd>&,
                                 const Eigen::Ref<const Eigen::VectorXd>&) const {
  NoMujoco("Beerpong");
}
double Beerpong::BareLoop(const Eigen::Ref<const Eigen::MatrixXd>&, const Eigen::Ref<const Eigen::MatrixXd>&,
                          double*) const {
  NoMujoco("Beerpong");
}

}  // namespace moeps
