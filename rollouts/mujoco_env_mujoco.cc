// MuJoCo side of rollouts/mujoco_env.h (compiled only with MOEPS_WITH_MUJOCO; no_mujoco.cc otherwise).
#include <mujoco/mujoco.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <mutex>
#include <stdexcept>
#include <string>

#include "moeps/rollouts/mujoco_env.h"
#include "moeps/common/check.h"

namespace moeps {

namespace {

std::atomic<long> g_warning_messages{0};

// mju_user_error: MuJoCo calls it instead of exiting. Throwing through MuJoCo's C frames is fine on this
// platform (libmujoco carries unwind tables); the interrupted mjData is unusable until reset.
void ThrowingErrorHandler(const char* msg) { throw std::runtime_error(std::string("MuJoCo error: ") + msg); }
// mju_user_warning: MuJoCo raises a warning once per kind and mjData (its counters keep counting); the default
// handler prints it and appends to MUJOCO_LOG.TXT. We only count; MujocoEnv reports them through the counters.
void QuietWarningHandler(const char*) { g_warning_messages.fetch_add(1, std::memory_order_relaxed); }

void InstallHandlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = ThrowingErrorHandler;
    mju_user_warning = QuietWarningHandler;
  });
}

// MuJoCo 2.2's model compiler swaps the process-wide error/warning handlers for its own while it runs and
// restores them afterwards, so loads are serialised (and should not overlap running simulations: load models
// before starting parallel rollouts, as the tasks do in their constructors).
std::mutex& LoadMutex() {
  static std::mutex m;
  return m;
}

}  // namespace

bool MujocoAvailable() { return true; }

std::string MujocoVersion() {
  const int v = mj_version();
  return std::to_string(v / 100) + "." + std::to_string((v / 10) % 10) + "." + std::to_string(v % 10);
}

// ------------------------------------------------------------------------------------------------ model
struct MujocoModel::Impl {
  mjModel* m = nullptr;
  ~Impl() {
    if (m) mj_deleteModel(m);
  }
};

MujocoModel::MujocoModel() : impl_(new Impl) {}
MujocoModel::~MujocoModel() = default;

std::shared_ptr<const MujocoModel> MujocoModel::FromString(const std::string& xml, const std::string& name) {
  InstallHandlers();
  MOEPS_REQUIRE(!name.empty() && name.size() < mjMAXVFSNAME && name.find('/') == std::string::npos, "name",
                "'" + name + "'",
                "must be a non-empty file name without '/' (shorter than " + std::to_string(mjMAXVFSNAME) + ")");
  MOEPS_REQUIRE(!xml.empty(), "xml", "''", "must hold an MJCF model");
  // mjVFS holds 2000 file names of 1000 chars: on the heap.
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  char error[1000] = "";
  mjModel* m = nullptr;
  {
    std::lock_guard<std::mutex> lock(LoadMutex());
    if (mj_makeEmptyFileVFS(vfs.get(), name.c_str(), static_cast<int>(xml.size())) != 0)
      ThrowInvalid("xml", "(" + std::to_string(xml.size()) + " bytes)", "MuJoCo's VFS refused the file");
    const int i = mj_findFileVFS(vfs.get(), name.c_str());
    MOEPS_CHECK(i >= 0, "a file just added to the VFS must be found");
    std::memcpy(vfs->filedata[i], xml.data(), xml.size());
    try {
      m = mj_loadXML(name.c_str(), vfs.get(), error, sizeof error);
    } catch (...) {
      mj_deleteVFS(vfs.get());
      throw;
    }
    mj_deleteVFS(vfs.get());
  }
  if (!m) ThrowInvalid("xml", "'" + name + "'", std::string("MuJoCo could not load the model: ") + error);
  std::shared_ptr<MujocoModel> out(new MujocoModel());
  out->impl_->m = m;
  return out;
}

std::shared_ptr<const MujocoModel> MujocoModel::FromFile(const std::string& path) {
  InstallHandlers();
  char error[1000] = "";
  mjModel* m = nullptr;
  const bool mjb = path.size() > 4 && path.compare(path.size() - 4, 4, ".mjb") == 0;
  {
    std::lock_guard<std::mutex> lock(LoadMutex());
    m = mjb ? mj_loadModel(path.c_str(), nullptr) : mj_loadXML(path.c_str(), nullptr, error, sizeof error);
  }
  if (!m) ThrowInvalid("path", "'" + path + "'", std::string("MuJoCo could not load the model: ") + error);
  std::shared_ptr<MujocoModel> out(new MujocoModel());
  out->impl_->m = m;
  return out;
}

const mjModel_* MujocoModel::raw() const { return impl_->m; }
int MujocoModel::nq() const { return impl_->m->nq; }
int MujocoModel::nv() const { return impl_->m->nv; }
int MujocoModel::nu() const { return impl_->m->nu; }
int MujocoModel::nsite() const { return impl_->m->nsite; }
int MujocoModel::nmocap() const { return impl_->m->nmocap; }
double MujocoModel::timestep() const { return impl_->m->opt.timestep; }

namespace {
int Id(const mjModel* m, int type, const std::string& name, const char* kind) {
  const int id = mj_name2id(m, type, name.c_str());
  if (id < 0) ThrowInvalid(kind, "'" + name + "'", "the model has no such name");
  return id;
}
}  // namespace

int MujocoModel::JointId(const std::string& name) const { return Id(impl_->m, mjOBJ_JOINT, name, "joint"); }
int MujocoModel::SiteId(const std::string& name) const { return Id(impl_->m, mjOBJ_SITE, name, "site"); }
int MujocoModel::BodyId(const std::string& name) const { return Id(impl_->m, mjOBJ_BODY, name, "body"); }

bool MujocoModel::JointLimited(int joint) const {
  MOEPS_REQUIRE(joint >= 0 && joint < impl_->m->njnt, "joint", joint, "must be a joint id");
  return impl_->m->jnt_limited[joint] != 0;
}

Eigen::Vector2d MujocoModel::JointRange(int joint) const {
  MOEPS_REQUIRE(joint >= 0 && joint < impl_->m->njnt, "joint", joint, "must be a joint id");
  return Eigen::Vector2d(impl_->m->jnt_range[2 * joint], impl_->m->jnt_range[2 * joint + 1]);
}

int MujocoModel::MocapId(int body) const {
  MOEPS_REQUIRE(body >= 0 && body < impl_->m->nbody, "body", body, "must be a body id");
  return impl_->m->body_mocapid[body];
}

std::vector<MujocoModel::JointMotor> MujocoModel::JointMotors() const {
  const mjModel* m = impl_->m;
  std::vector<JointMotor> out;
  for (int i = 0; i < m->nu; ++i) {
    const std::string name = "actuator " + std::to_string(i);
    if (m->actuator_trntype[i] != mjTRN_JOINT) ThrowInvalid(name, "transmission", "must drive a joint directly");
    if (m->actuator_dyntype[i] != mjDYN_NONE) ThrowInvalid(name, "dynamics", "must have none (a plain motor)");
    if (m->actuator_gaintype[i] != mjGAIN_FIXED) ThrowInvalid(name, "gain", "must be fixed (a plain motor)");
    if (m->actuator_biastype[i] != mjBIAS_NONE) ThrowInvalid(name, "bias", "must be none (a plain motor)");
    JointMotor jm;
    jm.actuator = i;
    jm.joint = m->actuator_trnid[2 * i];
    const int type = m->jnt_type[jm.joint];
    if (type != mjJNT_HINGE && type != mjJNT_SLIDE) ThrowInvalid(name, "joint type", "must be a hinge or slide");
    jm.qpos_adr = m->jnt_qposadr[jm.joint];
    jm.dof_adr = m->jnt_dofadr[jm.joint];
    // force = gain * ctrl (clipped to forcerange), generalised force = gear * force.
    jm.gear = m->actuator_gear[6 * i] * m->actuator_gainprm[mjNGAIN * i];
    if (jm.gear == 0.0) ThrowInvalid(name, "gear * gain", "must not be 0");
    double lo = -mjMAXVAL, hi = mjMAXVAL;
    if (m->actuator_ctrllimited[i]) {
      lo = m->actuator_ctrlrange[2 * i];
      hi = m->actuator_ctrlrange[2 * i + 1];
    }
    if (m->actuator_forcelimited[i]) {
      const double g = m->actuator_gainprm[mjNGAIN * i];
      double a = m->actuator_forcerange[2 * i] / g, b = m->actuator_forcerange[2 * i + 1] / g;
      if (a > b) std::swap(a, b);
      lo = std::max(lo, a);
      hi = std::min(hi, b);
    }
    jm.ctrl_limited = m->actuator_ctrllimited[i] || m->actuator_forcelimited[i];
    jm.ctrl_lower = lo;
    jm.ctrl_upper = hi;
    out.push_back(jm);
  }
  return out;
}

// -------------------------------------------------------------------------------------------------- env
MujocoEnv::MujocoEnv(std::shared_ptr<const MujocoModel> model, MujocoEnvOptions options)
    : model_(std::move(model)), options_(options) {
  MOEPS_REQUIRE(model_ != nullptr, "model", "null", "must be a loaded model");
  MOEPS_REQUIRE(options_.max_velocity > 0, "max_velocity", options_.max_velocity, "must be > 0");
  InstallHandlers();
  data_ = mj_makeData(model_->raw());
  if (!data_) throw std::runtime_error("MuJoCo could not allocate the simulation state (mj_makeData)");
  Reset();
}

MujocoEnv::~MujocoEnv() {
  if (data_) mj_deleteData(data_);
}

void MujocoEnv::Reset() {
  const mjModel* m = model_->raw();
  mj_resetData(m, data_);
  try {
    mj_forward(m, data_);
  } catch (const std::runtime_error& e) {
    last_error_ = e.what();
    status_ = SimStatus::kError;
    ++instabilities_;
    return;
  }
  status_ = SimStatus::kOk;
}

void MujocoEnv::SetState(const Eigen::Ref<const Eigen::VectorXd>& qpos, const Eigen::Ref<const Eigen::VectorXd>& qvel) {
  const mjModel* m = model_->raw();
  MOEPS_REQUIRE(qpos.size() == m->nq, "qpos.size()", qpos.size(), "must equal nq = " + std::to_string(m->nq));
  MOEPS_REQUIRE(qvel.size() == m->nv, "qvel.size()", qvel.size(), "must equal nv = " + std::to_string(m->nv));
  for (int i = 0; i < m->nq; ++i) data_->qpos[i] = qpos[i];
  for (int i = 0; i < m->nv; ++i) data_->qvel[i] = qvel[i];
  status_ = SimStatus::kOk;
  // Only positions: a forward pass would let MuJoCo reset bad values before the next step could report them.
  try {
    mj_kinematics(m, data_);
  } catch (const std::runtime_error& e) {
    last_error_ = e.what();
    Fail(SimStatus::kError);
  }
}

void MujocoEnv::SetMocapPosition(int mocap, const Eigen::Vector3d& pos) {
  MOEPS_REQUIRE(mocap >= 0 && mocap < model_->raw()->nmocap, "mocap", mocap, "must be a mocap index");
  for (int k = 0; k < 3; ++k) data_->mocap_pos[3 * mocap + k] = pos[k];
}

int MujocoEnv::WarningCount() const {
  int n = 0;
  for (int k = 0; k < mjNWARNING; ++k) n += data_->warning[k].number;
  return n;
}

SimStatus MujocoEnv::Fail(SimStatus s) {
  status_ = s;
  ++instabilities_;
  return s;
}

SimStatus MujocoEnv::Check(int warnings_before) {
  if (WarningCount() > warnings_before) return Fail(SimStatus::kWarning);
  const mjModel* m = model_->raw();
  const double* qpos = data_->qpos;
  const double* qvel = data_->qvel;
  const double* qacc = data_->qacc;
  for (int i = 0; i < m->nq; ++i)
    if (!std::isfinite(qpos[i])) return Fail(SimStatus::kNonFinite);
  bool finite = true, bounded = true;
  for (int i = 0; i < m->nv; ++i) {
    finite = finite && std::isfinite(qvel[i]) && std::isfinite(qacc[i]);
    bounded = bounded && std::fabs(qvel[i]) <= options_.max_velocity;
  }
  if (!finite) return Fail(SimStatus::kNonFinite);
  if (!bounded) return Fail(SimStatus::kVelocityBound);
  return SimStatus::kOk;
}

template <class F>
SimStatus MujocoEnv::Guarded(F&& f) {
  try {
    return f();
  } catch (const std::exception& e) {
    last_error_ = e.what();
    return Fail(SimStatus::kError);
  } catch (...) {  // e.g. the XML compiler's own error type if another thread is loading a model right now
    last_error_ = "unknown exception from MuJoCo";
    return Fail(SimStatus::kError);
  }
}

SimStatus MujocoEnv::Step(const Eigen::Ref<const Eigen::VectorXd>& ctrl, int substeps) {
  const mjModel* m = model_->raw();
  MOEPS_REQUIRE(ctrl.size() == m->nu, "ctrl.size()", ctrl.size(), "must equal nu = " + std::to_string(m->nu));
  MOEPS_REQUIRE(substeps >= 1, "substeps", substeps, "must be >= 1");
  if (status_ != SimStatus::kOk) return status_;
  if (!ctrl.allFinite()) return Fail(SimStatus::kNonFinite);
  for (int i = 0; i < m->nu; ++i) data_->ctrl[i] = ctrl[i];
  const int warnings = WarningCount();
  return Guarded([&] { return Substeps(substeps, warnings); });
}

SimStatus MujocoEnv::Substeps(int steps, int warnings_before) {
  for (int s = 0; s < steps; ++s) {
    mj_step(model_->raw(), data_);
    const SimStatus st = Check(warnings_before);
    if (st != SimStatus::kOk) return st;
  }
  return SimStatus::kOk;
}

SimStatus MujocoEnv::StepPd(const PdController& pd, const std::vector<MujocoModel::JointMotor>& motors,
                            const Eigen::Ref<const Eigen::VectorXd>& q_des,
                            const Eigen::Ref<const Eigen::VectorXd>& qd_des, int substeps, Eigen::VectorXd* ctrl) {
  const mjModel* m = model_->raw();
  const int n = static_cast<int>(motors.size());
  MOEPS_REQUIRE(n == pd.num_joints(), "motors.size()", n,
                "must equal the controller's number of joints " + std::to_string(pd.num_joints()));
  MOEPS_REQUIRE(q_des.size() == n && qd_des.size() == n, "q_des.size()", q_des.size(),
                "q_des and qd_des must have one entry per motor (" + std::to_string(n) + ")");
  MOEPS_REQUIRE(substeps >= 1, "substeps", substeps, "must be >= 1");
  if (ctrl) ctrl->resize(n);
  if (status_ != SimStatus::kOk) return status_;
  // Small fixed buffers: the controllers here drive a handful of joints.
  constexpr int kMax = 64;
  MOEPS_REQUIRE(n <= kMax, "motors.size()", n, "must be <= 64");
  double q[kMax], qd[kMax], bias[kMax];
  const int warnings = WarningCount();
  return Guarded([&] {
    mj_step1(m, data_);  // positions, velocities, bias forces of the current state
    if (WarningCount() > warnings) return Fail(SimStatus::kWarning);
    for (int j = 0; j < n; ++j) {
      q[j] = data_->qpos[motors[j].qpos_adr];
      qd[j] = data_->qvel[motors[j].dof_adr];
      bias[j] = data_->qfrc_bias[motors[j].dof_adr];
    }
    pd.Torque(q_des, qd_des, q, qd, bias, &tau_);
    for (int j = 0; j < n; ++j) {
      const double t = tau_[j];
      const MujocoModel::JointMotor& mo = motors[j];
      double c = t / mo.gear;
      c = c < mo.ctrl_lower ? mo.ctrl_lower : (c > mo.ctrl_upper ? mo.ctrl_upper : c);
      if (!std::isfinite(c)) return Fail(SimStatus::kNonFinite);
      data_->ctrl[mo.actuator] = c;
      if (ctrl) (*ctrl)[j] = c;
    }
    mj_step2(m, data_);
    const SimStatus st = Check(warnings);
    if (st != SimStatus::kOk) return st;
    return Substeps(substeps - 1, warnings);
  });
}

SimStatus MujocoEnv::StepControlled(const std::function<bool(mjData_*)>& control) {
  if (status_ != SimStatus::kOk) return status_;
  const mjModel* m = model_->raw();
  const int warnings = WarningCount();
  return Guarded([&] {
    mj_step1(m, data_);
    if (WarningCount() > warnings) return Fail(SimStatus::kWarning);
    if (!control(data_)) return Fail(SimStatus::kNonFinite);
    mj_step2(m, data_);
    return Check(warnings);
  });
}

void MujocoEnv::UpdateKinematics() {
  if (status_ != SimStatus::kOk) return;
  try {
    mj_kinematics(model_->raw(), data_);
  } catch (const std::runtime_error& e) {
    last_error_ = e.what();
    Fail(SimStatus::kError);
  }
}

Eigen::Map<const Eigen::VectorXd> MujocoEnv::qpos() const {
  return Eigen::Map<const Eigen::VectorXd>(data_->qpos, model_->raw()->nq);
}
Eigen::Map<const Eigen::VectorXd> MujocoEnv::qvel() const {
  return Eigen::Map<const Eigen::VectorXd>(data_->qvel, model_->raw()->nv);
}
Eigen::Map<const Eigen::VectorXd> MujocoEnv::qacc() const {
  return Eigen::Map<const Eigen::VectorXd>(data_->qacc, model_->raw()->nv);
}
Eigen::Map<const Eigen::VectorXd> MujocoEnv::qfrc_bias() const {
  return Eigen::Map<const Eigen::VectorXd>(data_->qfrc_bias, model_->raw()->nv);
}
Eigen::Map<const Eigen::VectorXd> MujocoEnv::ctrl() const {
  return Eigen::Map<const Eigen::VectorXd>(data_->ctrl, model_->raw()->nu);
}

Eigen::Vector3d MujocoEnv::SitePosition(int site) const {
  MOEPS_REQUIRE(site >= 0 && site < model_->raw()->nsite, "site", site, "must be a site id");
  const double* p = data_->site_xpos + 3 * site;
  return Eigen::Vector3d(p[0], p[1], p[2]);
}

double MujocoEnv::time() const { return data_->time; }
int MujocoEnv::ncon() const { return data_->ncon; }

MujocoContact MujocoEnv::contact(int i) const {
  MOEPS_REQUIRE(i >= 0 && i < data_->ncon, "contact", i, "must be < ncon = " + std::to_string(data_->ncon));
  const mjContact& c = data_->contact[i];
  MujocoContact out;
  out.geom1 = c.geom1;
  out.geom2 = c.geom2;
  out.dist = c.dist;
  out.pos = Eigen::Vector3d(c.pos[0], c.pos[1], c.pos[2]);
  return out;
}

}  // namespace moeps
