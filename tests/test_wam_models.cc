// Tests of the two Barrett WAM scenes embedded in the library (rollouts/models/beerpong.xml and
// rollouts/models/table_tennis.xml): they load, the names the tasks use exist, the joints and the link inertials
// read back from the compiled model equal the published tables (restated below, independently of the XML), an
// independent forward kinematics over the tabulated frame chain reproduces MuJoCo's body and site positions,
// the collision classes and exclusions act as stated, the arms hold still under gravity compensation, a ball
// dropped into the cup comes to rest on the cup floor, the cup's thin walls hold fast balls, a ball dropped onto
// the table-tennis table bounces, and the racket's two faces are separate geoms (told apart by the normal).
#define BOOST_TEST_MODULE wam_models
#include <boost/test/unit_test.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "moeps/rollouts/mujoco_env.h"
#include "moeps_config/config.h"

#if !MOEPS_HAVE_MUJOCO

BOOST_AUTO_TEST_CASE(without_mujoco_there_are_no_scenes) { BOOST_TEST(!moeps::MujocoAvailable()); }

#else

#include <mujoco/mujoco.h>

#include "moeps_config/mjcf_beerpong.h"
#include "moeps_config/mjcf_table_tennis.h"

using moeps::MujocoEnv;
using moeps::MujocoModel;

namespace {

// One link of a WAM table: the body's frame in its parent (pos, quat w-x-y-z), its hinge (about local z) with
// range, damping and frictionloss, and its explicit inertial (mass, centre of mass, principal inertia and the
// orientation of the principal axes). joint is empty for the fixed base.
struct Link {
  const char* body;
  const char* joint;
  std::array<double, 3> pos;
  std::array<double, 4> quat;
  double lower, upper, damping, frictionloss;
  double mass;
  std::array<double, 3> com, inertia;
  std::array<double, 4> iquat;
};
// A table row: body, joint, pos, quat, {lower, upper, damping, frictionloss}, mass, com, inertia, iquat.
Link L(const char* body, const char* joint, std::array<double, 3> pos, std::array<double, 4> quat,
       std::array<double, 4> hinge, double mass, std::array<double, 3> com, std::array<double, 3> inertia,
       std::array<double, 4> iquat) {
  return Link{body, joint, pos, quat, hinge[0], hinge[1], hinge[2], hinge[3], mass, com, inertia, iquat};
}

// The beer-pong WAM on its pedestal: every joint damping 0.07, frictionloss 0.001.
const std::vector<Link> kBeerPongWam = {
    L("base_link", "", {0, 0, 0.6}, {1, 0, 0, 0}, {0, 0, 0, 0}, 27.5544, {6.93764e-6, 0.0542887, 0.076438},
      {0.432537, 0.318732, 0.219528}, {0.496481, 0.503509, -0.503703, 0.496255}),
    L("shoulder_yaw_link", "base_yaw_joint", {0, 0, 0.16}, {0.707107, 0, 0, -0.707107}, {-2.6, 2.6, 0.07, 0.001},
      10.7677, {-0.00443422, -0.00066489, -0.12189}, {0.507411, 0.462983, 0.113271},
      {0.999995, 0.000984795, 0.00270132, 0.00136071}),
    L("shoulder_pitch_link", "shoulder_pitch_joint", {0, 0, 0.184}, {0.707107, -0.707107, 0, 0},
      {-1.985, 1.985, 0.07, 0.001}, 3.87494, {-0.00236983, -0.0154211, 0.0310561}, {0.0214207, 0.0167101, 0.0126465},
      {0.961781, -0.272983, 0.0167269, 0.0133385}),
    L("upper_arm_link", "shoulder_yaw_joint", {0, -0.505, 0}, {0.707107, 0.707107, 0, 0}, {-2.8, 2.8, 0.07, 0.001},
      1.80228, {-0.0382586, 3.309e-5, -0.207508}, {0.0665697, 0.0634285, 0.00622701},
      {0.705455, 0.0381914, 0.0383402, 0.706686}),
    L("forearm_link", "elbow_pitch_joint", {0.045, 0, 0.045}, {0.707107, -0.707107, 0, 0}, {-0.9, 3.14159, 0.07, 0.001},
      2.40017, {0.00498512, -0.132717, -0.00022942}, {0.0196896, 0.0152225, 0.00749914},
      {0.546303, 0.447151, -0.548676, 0.447842}),
    L("wrist_yaw_link", "wrist_yaw_joint", {-0.045, 0, 0}, {0.707107, 0.707107, 0, 0}, {-4.55, 1.25, 0.07, 0.001},
      0.12376, {8.921e-5, 0.00435824, -0.00511217}, {0.0112011, 0.0111887, 7.58188e-5},
      {0.708528, -0.000120667, 0.000107481, 0.705683}),
    L("wrist_pitch_link", "wrist_pitch_joint", {0, 0, 0.3}, {0.707107, -0.707107, 0, 0}, {-1.5707, 1.5707, 0.07, 0.001},
      0.417974, {-0.00012262, -0.0246834, -0.0170319}, {0.000555166, 0.000463174, 0.00023407},
      {0.994687, -0.102891, 0.000824211, -0.00336105}),
    L("wrist_palm_link", "palm_yaw_joint", {0, -0.06, 0}, {0.707107, 0.707107, 0, 0}, {-2.7, 2.7, 0.07, 0.001},
      0.0686475, {-7.974e-5, -0.00323552, -0.00016313}, {7.408e-5, 3.81466e-5, 3.76434e-5},
      {0.594752, 0.382453, 0.382453, 0.594752}),
};
// The ball-holding site in the palm frame.
const Eigen::Vector3d kBallSite(0, 0, 0.035);

// The hanging table-tennis WAM (no frictionloss); the racket body sits 0.26 m along the palm's z axis.
const std::vector<Link> kTableTennisWam = {
    L("base_link", "", {2.1, 0, 2.0}, {0, 0, 1, 0}, {0, 0, 0, 0}, 1, {0, 0, 0}, {0.1, 0.1, 0.1}, {1, 0, 0, 0}),
    L("shoulder_yaw_link", "base_yaw_joint", {0, 0, 0.346}, {1, 0, 0, 0}, {-2.6, 2.6, 1.98, 0}, 5,
      {-0.00443422, -0.00066489, -0.128904}, {0.135089, 0.113095, 0.0904426},
      {0.69566, 0.716713, -0.0354863, 0.0334839}),
    L("shoulder_pitch_link", "shoulder_pitch_joint", {0, 0, 0}, {0.707107, -0.707107, 0, 0}, {-2.0, 2.0, 0.55, 0},
      3.87494, {-0.00236981, -0.0154211, 0.0310561}, {0.0214195, 0.0167127, 0.0126452},
      {0.961794, 0.273112, -0.0169316, 0.00866592}),
    L("upper_arm_link", "shoulder_yaw_joint", {0, 0, 0}, {0.707107, 0.707107, 0, 0}, {-2.8, 2.8, 1.65, 0}, 2.20228,
      {0.00683259, 3.309e-5, 0.392492}, {0.0592718, 0.0592207, 0.00313419}, {0.647136, 0.0170822, 0.0143038, 0.762049}),
    L("forearm_link", "elbow_pitch_joint", {0.045, 0, 0.55}, {0.707107, -0.707107, 0, 0}, {-0.9, 3.1, 0.88, 0},
      0.500168, {-0.0400149, -0.142717, -0.00022942}, {0.0151047, 0.0148285, 0.00275805},
      {0.704281, 0.706326, 0.0180333, 0.0690353}),
    L("wrist_yaw_link", "wrist_yaw_joint", {-0.045, -0.3, 0}, {0.707107, 0.707107, 0, 0}, {-4.8, 1.3, 0.55, 0}, 1.05376,
      {8.921e-5, 0.00435824, -0.00511217}, {0.000555168, 0.00046317, 0.000234072},
      {0.630602, 0.776093, 0.00401969, -0.002372}),
    L("wrist_pitch_link", "wrist_pitch_joint", {0, 0, 0}, {0.707107, -0.707107, 0, 0}, {-1.6, 1.6, 0.11, 0}, 0.517974,
      {-0.00012262, -0.0246834, -0.0170319}, {0.000555168, 0.00046317, 0.000234072},
      {0.630602, 0.776093, 0.00401969, -0.002372}),
    L("wrist_palm_link", "palm_yaw_joint", {0, 0, 0}, {0.707107, 0.707107, 0, 0}, {-2.2, 2.2, 0.11, 0}, 0.0828613,
      {0, 0, 0.055}, {0.00020683, 0.00010859, 0.00010851}, {0.707107, 0, 0, 0.707107}),
};
const Eigen::Vector3d kRacketInPalm(0, 0, 0.26);

const double kQStart[7] = {0, 1.35, 0, 1.18, 0, -0.786, -1.59};  // beer-pong start pose
const double kQInitTt[7] = {0, 0, 0, 1.5, 0, 0, 1.5};            // table-tennis initial pose
// Beer-pong PD gains (N m/rad, N m s/rad).
const double kKp[7] = {200, 300, 100, 100, 10, 10, 2.5};
const double kKd[7] = {3.5, 7.5, 2.5, 1.25, 0.15, 0.15, 0.025};

int Id(const mjModel* m, mjtObj type, const std::string& name) {
  const int id = mj_name2id(m, type, name.c_str());
  BOOST_TEST_REQUIRE(id >= 0, "no object named " << name);
  return id;
}
int GeomId(const mjModel* m, const std::string& name) { return Id(m, mjOBJ_GEOM, name); }

Eigen::Quaterniond Quat(const double q[4]) { return Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized(); }
Eigen::Vector3d Vec(const double* v) { return Eigen::Vector3d(v[0], v[1], v[2]); }

// World frames of the links of a serial chain given as a table, at the joint angles q (the base first): each
// body's frame is its parent's composed with (pos, quat), then turned by its joint angle about local z.
struct Pose {
  Eigen::Vector3d p;
  Eigen::Quaterniond r;
};
std::vector<Pose> ChainFk(const std::vector<Link>& chain, const double* q) {
  std::vector<Pose> out;
  Pose f{Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity()};
  int j = 0;
  for (const Link& l : chain) {
    f.p = f.p + f.r * Vec(l.pos.data());
    f.r = f.r * Quat(l.quat.data());
    if (std::string(l.joint).size() > 0) f.r = f.r * Eigen::AngleAxisd(q[j++], Eigen::Vector3d::UnitZ());
    out.push_back(f);
  }
  return out;
}

// Two quaternions describe the same rotation (q and -q) within tol.
bool SameRotation(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b, double tol) {
  return 1.0 - std::abs(a.normalized().dot(b.normalized())) < tol;
}

// The table read back from the compiled model: body frames, joints, inertials.
void CheckChainAgainstTable(const mjModel* m, const std::vector<Link>& chain) {
  int prev = 0;  // world
  for (const Link& l : chain) {
    BOOST_TEST_CONTEXT("link " << l.body) {
      const int b = Id(m, mjOBJ_BODY, l.body);
      BOOST_TEST(m->body_parentid[b] == prev);
      prev = b;
      BOOST_TEST((Vec(m->body_pos + 3 * b) - Vec(l.pos.data())).norm() < 1e-12);
      BOOST_TEST(SameRotation(Quat(m->body_quat + 4 * b), Quat(l.quat.data()), 1e-12));
      BOOST_TEST(m->body_mass[b] == l.mass);
      BOOST_TEST((Vec(m->body_ipos + 3 * b) - Vec(l.com.data())).norm() < 1e-12);
      BOOST_TEST((Vec(m->body_inertia + 3 * b) - Vec(l.inertia.data())).norm() < 1e-12);
      BOOST_TEST(SameRotation(Quat(m->body_iquat + 4 * b), Quat(l.iquat.data()), 1e-12));
      if (std::string(l.joint).empty()) {
        BOOST_TEST(m->body_jntnum[b] == 0);
        continue;
      }
      BOOST_TEST_REQUIRE(m->body_jntnum[b] == 1);
      const int j = Id(m, mjOBJ_JOINT, l.joint);
      BOOST_TEST(m->body_jntadr[b] == j);
      BOOST_TEST(m->jnt_type[j] == mjJNT_HINGE);
      BOOST_TEST((Vec(m->jnt_axis + 3 * j) - Eigen::Vector3d::UnitZ()).norm() == 0.0);
      BOOST_TEST((Vec(m->jnt_pos + 3 * j)).norm() == 0.0);
      BOOST_TEST(m->jnt_limited[j] == 1);
      BOOST_TEST(m->jnt_range[2 * j] == l.lower);
      BOOST_TEST(m->jnt_range[2 * j + 1] == l.upper);
      const int dof = m->jnt_dofadr[j];
      BOOST_TEST(m->dof_damping[dof] == l.damping);
      BOOST_TEST(m->dof_frictionloss[dof] == l.frictionloss);
      BOOST_TEST(m->dof_armature[dof] == 0.0);
      BOOST_TEST(m->jnt_qposadr[j] == j);  // the arm's joints are qpos[0..6] in chain order
    }
  }
}

// Robot-link geoms never collide with each other but do with the scene (contype 0, conaffinity 1); every
// other geom that collides at all is contype 1 / conaffinity 1.
void CheckCollisionClasses(const mjModel* m, const std::vector<Link>& chain, int extra_robot_body) {
  std::vector<int> robot;
  for (const Link& l : chain) robot.push_back(Id(m, mjOBJ_BODY, l.body));
  int robot_geoms = 0;
  for (int g = 0; g < m->ngeom; ++g) {
    const int b = m->geom_bodyid[g];
    const bool link = std::find(robot.begin(), robot.end(), b) != robot.end();
    BOOST_TEST_CONTEXT("geom " << mj_id2name(m, mjOBJ_GEOM, g)) {
      if (link) {
        ++robot_geoms;
        BOOST_TEST(m->geom_contype[g] == 0);
        BOOST_TEST(m->geom_conaffinity[g] == 1);
      } else if (m->geom_contype[g] != 0 || m->geom_conaffinity[g] != 0 || b == extra_robot_body) {
        BOOST_TEST(m->geom_contype[g] == 1);
        BOOST_TEST(m->geom_conaffinity[g] == 1);
      }
    }
  }
  BOOST_TEST(robot_geoms >= static_cast<int>(chain.size()));  // at least one collision shape per link
}

void CheckPinnedOptions(const mjModel* m, double timestep) {
  BOOST_TEST(m->opt.timestep == timestep);
  BOOST_TEST(m->opt.integrator == mjINT_EULER);
  BOOST_TEST(m->opt.solver == mjSOL_NEWTON);
  BOOST_TEST(m->opt.cone == mjCONE_PYRAMIDAL);
  BOOST_TEST(m->opt.jacobian == mjJAC_DENSE);
  BOOST_TEST(m->opt.iterations == 100);
  BOOST_TEST(m->opt.tolerance == 1e-8);
  BOOST_TEST(m->opt.impratio == 1.0);
  BOOST_TEST(m->opt.noslip_iterations == 0);
  BOOST_TEST(m->opt.mpr_iterations == 50);
  BOOST_TEST(m->opt.mpr_tolerance == 1e-6);
  BOOST_TEST(m->opt.collision == mjCOL_ALL);
  BOOST_TEST(m->opt.disableflags == 0);  // warm start, parent filtering, frictionloss, limits, ... all on
  BOOST_TEST(m->opt.enableflags == 0);   // no override, no multi-point convex collision
  BOOST_TEST(m->opt.gravity[2] == -9.81);
  BOOST_TEST(m->opt.density == 0.0);
  BOOST_TEST(m->opt.viscosity == 0.0);
  BOOST_TEST(m->njmax == 500);
  BOOST_TEST(m->nconmax == 100);
  BOOST_TEST(m->vis.global.offwidth == 640);
  BOOST_TEST(m->vis.global.offheight == 480);
}

// Loads keyframe k (qpos, qvel, ctrl, mocap) into d and runs a forward pass.
void LoadKey(const mjModel* m, mjData* d, int k) {
  mj_resetDataKeyframe(m, d, k);
  mj_forward(m, d);
}

// True if some active contact is between geoms g1 and g2.
bool InContact(const mjData* d, int g1, int g2) {
  for (int i = 0; i < d->ncon; ++i) {
    const mjContact& c = d->contact[i];
    if ((c.geom1 == g1 && c.geom2 == g2) || (c.geom1 == g2 && c.geom2 == g1)) return true;
  }
  return false;
}

// Beer pong's control law on applied generalised forces for the 7 arm joints:
// qfrc_applied = Kp (q_des - q) - Kd qd (+ qfrc_bias if `compensate`), bias fresh from mj_step1.
void StepPdHold(const mjModel* m, mjData* d, const double* q_des, bool compensate) {
  mj_step1(m, d);
  for (int j = 0; j < 7; ++j)
    d->qfrc_applied[j] = kKp[j] * (q_des[j] - d->qpos[j]) - kKd[j] * d->qvel[j] + (compensate ? d->qfrc_bias[j] : 0);
  mj_step2(m, d);
}

double ArmDrift(const mjData* d, const double* q0) {
  double worst = 0;
  for (int j = 0; j < 7; ++j) worst = std::max(worst, std::abs(d->qpos[j] - q0[j]));
  return worst;
}

// Puts the ball (qpos[7..9] = its world position) at p with zero velocity.
void PlaceBall(mjData* d, const Eigen::Vector3d& p) {
  for (int i = 0; i < 3; ++i) {
    d->qpos[7 + i] = p[i];
    d->qvel[7 + i] = 0;
  }
}

// Contacts with a robot-link geom in the current state.
int RobotContacts(const mjModel* m, const mjData* d, const std::vector<Link>& chain) {
  std::vector<int> robot;
  for (const Link& l : chain) robot.push_back(Id(m, mjOBJ_BODY, l.body));
  int n = 0;
  for (int i = 0; i < d->ncon; ++i) {
    for (int g : {d->contact[i].geom1, d->contact[i].geom2})
      if (std::find(robot.begin(), robot.end(), m->geom_bodyid[g]) != robot.end()) ++n;
  }
  return n;
}

struct MjData {
  explicit MjData(const mjModel* m) : d(mj_makeData(m)) {}
  ~MjData() { mj_deleteData(d); }
  mjData* d;
};

}  // namespace

// ============================================================================================ beer pong
BOOST_AUTO_TEST_SUITE(beerpong)

BOOST_AUTO_TEST_CASE(loads_with_the_names_and_options_the_task_uses) {
  const auto model = MujocoModel::FromString(moeps::mjcf::beerpong, "beerpong.xml");
  const mjModel* m = model->raw();
  BOOST_TEST(model->nq() == 10);  // 7 arm joints + the ball's 3 slides
  BOOST_TEST(model->nv() == 10);
  BOOST_TEST(model->nu() == 0);  // the arm is driven by applied forces
  for (const char* j : {"base_yaw_joint", "shoulder_pitch_joint", "shoulder_yaw_joint", "elbow_pitch_joint",
                        "wrist_yaw_joint", "wrist_pitch_joint", "palm_yaw_joint"})
    BOOST_TEST(model->JointLimited(model->JointId(j)));
  for (const char* j : {"ball_x", "ball_y", "ball_z"}) {
    const int id = model->JointId(j);
    BOOST_TEST(m->jnt_type[id] == mjJNT_SLIDE);
    BOOST_TEST(!model->JointLimited(id));
    BOOST_TEST(m->jnt_qposadr[id] == 7 + (j[5] - 'x'));
  }
  for (const char* s : {"ball_site", "cup_goal_table", "cup_goal_final_table"}) model->SiteId(s);
  for (const char* g : {"ground", "table_robot", "table", "table_contact_geom", "wall", "cup_base",
                        "cup_base_table_contact", "ball_geom"})
    GeomId(m, g);
  // The cup: a mocap body (placed per context) of 12-24 staves plus base and floor disk.
  const int cup = model->BodyId("cup");
  BOOST_TEST(model->MocapId(cup) >= 0);
  int staves = 0;
  for (int g = 0; g < m->ngeom; ++g)
    if (std::string(mj_id2name(m, mjOBJ_GEOM, g)).rfind("cup_wall_", 0) == 0) {
      ++staves;
      BOOST_TEST(m->geom_bodyid[g] == cup);
    }
  BOOST_TEST(staves >= 12);
  BOOST_TEST(staves <= 24);
  BOOST_TEST(m->nkey == 1);
  BOOST_TEST(std::string(mj_id2name(m, mjOBJ_KEY, 0)) == "start");
  CheckPinnedOptions(m, 0.005);
}

BOOST_AUTO_TEST_CASE(joints_and_inertials_equal_the_table) {
  const auto model = MujocoModel::FromString(moeps::mjcf::beerpong, "beerpong.xml");
  const mjModel* m = model->raw();
  CheckChainAgainstTable(m, kBeerPongWam);
  CheckCollisionClasses(m, kBeerPongWam, -1);
  const int palm = model->BodyId("wrist_palm_link");
  const int site = model->SiteId("ball_site");
  BOOST_TEST(m->site_bodyid[site] == palm);
  BOOST_TEST((Vec(m->site_pos + 3 * site) - kBallSite).norm() == 0.0);
  // The ball never touches the palm or the wrist (it is carried inside them).
  const int ball = model->BodyId("ball");
  BOOST_TEST(m->nexclude == 3);
  for (const char* b : {"wrist_palm_link", "wrist_pitch_link", "wrist_yaw_link"}) {
    const int other = model->BodyId(b);  // MuJoCo's signature: (body1 + 1) << 16 + body2 + 1
    bool found = false;
    for (int e = 0; e < m->nexclude; ++e)
      found = found || m->exclude_signature[e] == ((ball + 1) << 16) + other + 1 ||
              m->exclude_signature[e] == ((other + 1) << 16) + ball + 1;
    BOOST_TEST(found, "ball-" << b << " contacts are excluded");
  }
}

BOOST_AUTO_TEST_CASE(contact_parameters) {
  const auto model = MujocoModel::FromString(moeps::mjcf::beerpong, "beerpong.xml");
  const mjModel* m = model->raw();
  const int ball = GeomId(m, "ball_geom");
  BOOST_TEST(m->geom_type[ball] == mjGEOM_SPHERE);
  BOOST_TEST(m->geom_size[3 * ball] == 0.025);
  BOOST_TEST(m->body_mass[m->geom_bodyid[ball]] == 0.1);
  BOOST_TEST(m->geom_condim[ball] == 4);
  BOOST_TEST(m->geom_priority[ball] == 1);
  for (int i = 0; i < 3; ++i) BOOST_TEST(m->geom_friction[3 * ball + i] == 0.1);
  BOOST_TEST(m->geom_solref[2 * ball] == -10000.0);
  BOOST_TEST(m->geom_solref[2 * ball + 1] == -10.0);
  const double ball_imp[5] = {0.9, 0.95, 0.001, 0.5, 2};
  for (int i = 0; i < 5; ++i) BOOST_TEST(m->geom_solimp[5 * ball + i] == ball_imp[i]);
  for (const char* g : {"table", "table_contact_geom", "wall"}) {
    BOOST_TEST_CONTEXT(g) {
      const int id = GeomId(m, g);
      BOOST_TEST(m->geom_solref[2 * id] == -10000.0);
      BOOST_TEST(m->geom_solref[2 * id + 1] == -100.0);
      BOOST_TEST(m->geom_solimp[5 * id] == 0.999);
      BOOST_TEST(m->geom_solimp[5 * id + 1] == 0.999);
      BOOST_TEST(m->geom_solimp[5 * id + 2] == 0.001);
    }
  }
  const int cup = model->BodyId("cup");
  for (int g = 0; g < m->ngeom; ++g) {
    if (m->geom_bodyid[g] != cup) continue;
    BOOST_TEST(m->geom_priority[g] == 1);
    BOOST_TEST(m->geom_solref[2 * g] == -10000.0);
    BOOST_TEST(m->geom_solref[2 * g + 1] == -100.0);
  }
  // The parameters of the contacts themselves: the ball's against the table (higher priority); against the
  // cup (same priority) the element-wise minimum of the direct-form solrefs and the maximum of the frictions.
  MjData data(m);
  mjData* d = data.d;
  LoadKey(m, d, 0);
  struct Touch {
    const char* geom;
    Eigen::Vector3d at;
    double solref[2], slide;
  };
  for (const Touch& t : {Touch{"table_contact_geom", {0.25, -1.5, 0.8374}, {-10000, -10}, 0.1},
                         Touch{"cup_base_table_contact", {0, -1.832, 0.8899}, {-10000, -100}, 1.0}}) {
    PlaceBall(d, t.at);
    mj_forward(m, d);
    BOOST_TEST_REQUIRE(d->ncon == 1);
    const mjContact& c = d->contact[0];
    BOOST_TEST_CONTEXT(t.geom) {
      BOOST_TEST((c.geom1 == GeomId(m, t.geom) || c.geom2 == GeomId(m, t.geom)));
      BOOST_TEST(c.solref[0] == t.solref[0]);
      BOOST_TEST(c.solref[1] == t.solref[1]);
      BOOST_TEST(c.friction[0] == t.slide);
      BOOST_TEST(c.dim == 4);
    }
  }
}

// The scene's geometry in the world, with the cup placed at a context.
BOOST_AUTO_TEST_CASE(scene_geometry) {
  const auto model = MujocoModel::FromString(moeps::mjcf::beerpong, "beerpong.xml");
  const mjModel* m = model->raw();
  MjData data(m);
  mjData* d = data.d;
  const double cx = 0.25, cy = -2.05;
  LoadKey(m, d, 0);
  const int mocap = model->MocapId(model->BodyId("cup"));
  d->mocap_pos[3 * mocap] = cx;
  d->mocap_pos[3 * mocap + 1] = cy;
  BOOST_TEST(d->mocap_pos[3 * mocap + 2] == 0.84);
  mj_forward(m, d);
  const auto top = [&](const char* g) {  // top face z of a box or z-axis cylinder
    const int id = GeomId(m, g);
    return d->geom_xpos[3 * id + 2] + m->geom_size[3 * id + (m->geom_type[id] == mjGEOM_BOX ? 2 : 1)];
  };
  BOOST_TEST(top("table") == 0.8025, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(top("table_contact_geom") == 0.8125, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(top("wall") == 2.2, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(top("table_robot") == 0.6025, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(top("cup_base_table_contact") == 0.865, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(top("cup_base_table_contact") - 2 * m->geom_size[3 * GeomId(m, "cup_base_table_contact") + 1] == 0.845,
             boost::test_tools::tolerance(1e-12));
  BOOST_TEST(m->geom_size[3 * GeomId(m, "cup_base_table_contact")] == 0.07);
  BOOST_TEST(m->geom_size[3 * GeomId(m, "cup_base")] == 0.08);
  BOOST_TEST(top("cup_base") == 0.85, boost::test_tools::tolerance(1e-12));
  // The floor disk and the base are centred on the cup axis, 0.132 m behind the context point.
  for (const char* g : {"cup_base", "cup_base_table_contact"}) {
    const int id = GeomId(m, g);
    BOOST_TEST(std::abs(d->geom_xpos[3 * id] - cx) < 1e-12);
    BOOST_TEST(std::abs(d->geom_xpos[3 * id + 1] - (cy - 0.132)) < 1e-12);
  }
  // Staves: every stave's inner face 0.071 m and outer face 0.081 m from the axis, rim at z 0.946.
  for (int g = 0; g < m->ngeom; ++g) {
    if (std::string(mj_id2name(m, mjOBJ_GEOM, g)).rfind("cup_wall_", 0) != 0) continue;
    BOOST_TEST_CONTEXT(mj_id2name(m, mjOBJ_GEOM, g)) {
      const Eigen::Vector2d radial(d->geom_xpos[3 * g] - cx, d->geom_xpos[3 * g + 1] - (cy - 0.132));
      const double r = radial.norm();
      // The box's local x axis (first column of its world matrix) points radially.
      const Eigen::Vector2d xaxis(d->geom_xmat[9 * g], d->geom_xmat[9 * g + 3]);
      BOOST_TEST(std::abs(xaxis.dot(radial) / r) == 1.0, boost::test_tools::tolerance(1e-9));
      BOOST_TEST(std::abs(r - m->geom_size[3 * g] - 0.071) < 1e-9);  // positions written to 1e-10 m
      BOOST_TEST(std::abs(r + m->geom_size[3 * g] - 0.081) < 1e-9);
      BOOST_TEST(d->geom_xpos[3 * g + 2] + m->geom_size[3 * g + 2] == 0.946, boost::test_tools::tolerance(1e-12));
    }
  }
  const Eigen::Vector3d rim = Vec(d->site_xpos + 3 * model->SiteId("cup_goal_table"));
  const Eigen::Vector3d bottom = Vec(d->site_xpos + 3 * model->SiteId("cup_goal_final_table"));
  BOOST_TEST((rim - Eigen::Vector3d(cx, cy - 0.1337, 0.95)).norm() < 1e-12);
  BOOST_TEST((bottom - Eigen::Vector3d(cx, cy - 0.1337, 0.865)).norm() < 1e-12);
}

// The collision classes at work: the ball touching a link's shape is a contact; the ball inside the palm's
// or the wrist's shapes is not (excluded); overlapping shapes of neighbouring links never make contacts.
BOOST_AUTO_TEST_CASE(links_collide_with_the_ball_but_not_with_each_other) {
  const auto model = MujocoModel::FromString(moeps::mjcf::beerpong, "beerpong.xml");
  const mjModel* m = model->raw();
  MjData data(m);
  mjData* d = data.d;
  const int ball = GeomId(m, "ball_geom");
  LoadKey(m, d, 0);
  for (const char* link : {"upper_arm_link_col", "forearm_link_col", "shoulder_yaw_link_col"}) {
    const int g = GeomId(m, link);
    // Just touching the capsule's side: along its local x axis, radius + ball radius - 0.1 mm from its axis.
    const Eigen::Vector3d side(d->geom_xmat[9 * g], d->geom_xmat[9 * g + 3], d->geom_xmat[9 * g + 6]);
    PlaceBall(d, Vec(d->geom_xpos + 3 * g) + (m->geom_size[3 * g] + 0.025 - 1e-4) * side);
    mj_forward(m, d);
    BOOST_TEST(InContact(d, ball, g), "ball touches " << link);
  }
  for (const char* link : {"wrist_palm_link_col", "wrist_pitch_link_col", "wrist_yaw_link_col"}) {
    const int g = GeomId(m, link);
    PlaceBall(d, Vec(d->geom_xpos + 3 * g));  // deep inside
    mj_forward(m, d);
    BOOST_TEST(!InContact(d, ball, g), "ball-" << link << " contacts are excluded");
  }
  // A folded arm: the elbow and wrist shapes overlap their neighbours; no contact between two robot geoms.
  const double folded[7] = {0.3, 1.2, -0.4, 3.1, 0.5, 1.5, 0.0};
  for (int j = 0; j < 7; ++j) d->qpos[j] = folded[j];
  PlaceBall(d, Eigen::Vector3d(1.0, 1.0, 0.025));
  mj_forward(m, d);
  std::vector<int> robot;
  for (const Link& l : kBeerPongWam) robot.push_back(model->BodyId(l.body));
  const auto is_robot = [&](int g) { return std::find(robot.begin(), robot.end(), m->geom_bodyid[g]) != robot.end(); };
  for (int i = 0; i < d->ncon; ++i) BOOST_TEST(!(is_robot(d->contact[i].geom1) && is_robot(d->contact[i].geom2)));
}

// The arm cannot reach the table: over random joint configurations within the ranges, every link shape's
// bounding sphere stays within 1 m of the base's vertical axis, and the table's near edge is at y = -1.25.
// (So a "robot touches the table" abort cannot happen with this model.)
BOOST_AUTO_TEST_CASE(the_arm_cannot_reach_the_table) {
  const auto model = MujocoModel::FromString(moeps::mjcf::beerpong, "beerpong.xml");
  const mjModel* m = model->raw();
  MjData data(m);
  mjData* d = data.d;
  std::vector<int> robot;
  for (const Link& l : kBeerPongWam) robot.push_back(model->BodyId(l.body));
  std::mt19937 rng(7);
  double reach = 0;
  for (int k = 0; k < 5000; ++k) {
    for (int j = 0; j < 7; ++j)
      d->qpos[j] = std::uniform_real_distribution<double>(m->jnt_range[2 * j], m->jnt_range[2 * j + 1])(rng);
    mj_kinematics(m, d);
    for (int g = 0; g < m->ngeom; ++g) {
      if (std::find(robot.begin(), robot.end(), m->geom_bodyid[g]) == robot.end()) continue;
      reach = std::max(reach, Eigen::Vector2d(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1]).norm() + m->geom_rbound[g]);
    }
  }
  BOOST_TEST_MESSAGE("beer pong: largest horizontal reach of a link's bounding sphere " << reach << " m");
  BOOST_TEST(reach < 1.0);
  BOOST_TEST(-reach > -1.85 + 0.6);  // the table's near edge
}

// MuJoCo's link and site positions equal an independent forward kinematics over the tabulated frames.
BOOST_AUTO_TEST_CASE(forward_kinematics_matches_the_frame_table) {
  const auto model = MujocoModel::FromString(moeps::mjcf::beerpong, "beerpong.xml");
  const mjModel* m = model->raw();
  MjData data(m);
  mjData* d = data.d;
  const int site = model->SiteId("ball_site");
  const double zero[7] = {0, 0, 0, 0, 0, 0, 0};
  for (const double* q : {zero, kQStart}) {
    mj_resetData(m, d);
    for (int j = 0; j < 7; ++j) d->qpos[j] = q[j];
    mj_forward(m, d);
    const std::vector<Pose> fk = ChainFk(kBeerPongWam, q);
    double worst_body = 0;
    for (size_t i = 0; i < kBeerPongWam.size(); ++i) {
      const int b = model->BodyId(kBeerPongWam[i].body);
      worst_body = std::max(worst_body, (Vec(d->xpos + 3 * b) - fk[i].p).norm());
      Eigen::Quaterniond xq(d->xquat[4 * b], d->xquat[4 * b + 1], d->xquat[4 * b + 2], d->xquat[4 * b + 3]);
      BOOST_TEST(SameRotation(xq, fk[i].r, 1e-12));
    }
    const Eigen::Vector3d site_fk = fk.back().p + fk.back().r * kBallSite;
    const double site_err = (Vec(d->site_xpos + 3 * site) - site_fk).norm();
    BOOST_TEST_MESSAGE("beer pong FK at q = " << (q == zero ? "0" : "q_start") << ": ball site " << site_fk.transpose()
                                              << ", |MuJoCo - ours| = " << site_err << " (bodies " << worst_body
                                              << ")");
    BOOST_TEST(worst_body < 1e-12);
    BOOST_TEST(site_err < 1e-12);
    BOOST_TEST(RobotContacts(m, d, kBeerPongWam) == 0);
  }
  // At q = 0 the arm points straight up: the site's height is the sum of the offsets along the chain.
  const std::vector<Pose> up = ChainFk(kBeerPongWam, zero);
  const Eigen::Vector3d site_up = up.back().p + up.back().r * kBallSite;
  BOOST_TEST((site_up - Eigen::Vector3d(0, 0, 0.6 + 0.16 + 0.184 + 0.505 + 0.045 + 0.3 + 0.06 + 0.035)).norm() < 1e-12);
  // The keyframe's ball sits at the ball site of q_start (written to 6 decimals).
  LoadKey(m, d, 0);
  for (int j = 0; j < 7; ++j) BOOST_TEST(d->qpos[j] == kQStart[j]);
  const std::vector<Pose> s = ChainFk(kBeerPongWam, kQStart);
  const Eigen::Vector3d site_start = s.back().p + s.back().r * kBallSite;
  BOOST_TEST((Eigen::Vector3d(d->qpos[7], d->qpos[8], d->qpos[9]) - site_start).norm() < 1e-6);
  BOOST_TEST((Vec(d->xpos + 3 * model->BodyId("ball")) - site_start).norm() < 1e-6);  // qpos = world position
  BOOST_TEST(d->ncon == 0);  // nothing touches in the start state (the ball is in the hand, excluded)
}

// PD + gravity compensation on applied forces holds q_start within 1e-3 rad for 2 s; without the bias term
// the same PD sags by more, so the check can fail.
BOOST_AUTO_TEST_CASE(pd_with_gravity_compensation_holds_the_start_pose) {
  const auto model = MujocoModel::FromString(moeps::mjcf::beerpong, "beerpong.xml");
  const mjModel* m = model->raw();
  MujocoEnv env(model);
  mjData* d = env.raw_data();
  for (bool compensate : {true, false}) {
    LoadKey(m, d, 0);
    PlaceBall(d, Eigen::Vector3d(1.0, 1.0, 0.025));  // on the ground, out of the way
    mj_forward(m, d);
    BOOST_TEST(RobotContacts(m, d, kBeerPongWam) == 0);
    double drift = 0;
    for (int k = 0; k < 400; ++k) {  // 2 s
      StepPdHold(m, d, kQStart, compensate);
      drift = std::max(drift, ArmDrift(d, kQStart));
    }
    BOOST_TEST_MESSAGE("beer pong hold at q_start, " << (compensate ? "with" : "without")
                                                     << " gravity compensation: max drift over 2 s " << drift
                                                     << " rad");
    if (compensate) {
      BOOST_TEST(drift < 1e-3);
      BOOST_TEST(Eigen::Map<const Eigen::VectorXd>(d->qvel, 7).cwiseAbs().maxCoeff() < 1e-3);
      BOOST_TEST(RobotContacts(m, d, kBeerPongWam) == 0);
    } else {
      BOOST_TEST(drift > 1e-2);
    }
  }
}

// A ball dropped above the cup axis falls in and comes to rest on the floor disk (centre height 0.865 + r =
// 0.89 less the contact's small penetration), touching cup_base_table_contact; dropped beside the cup it ends on
// the table-contact box (top 0.8125). Against the table the ball's own contact parameters apply (higher
// priority), whose damping is low (solref -10000, -10: about 5 % of critical), so there it still oscillates
// by a fraction of a millimetre after 3 s; in the cup the combined parameters (-10000, -100) bring it to rest.
BOOST_AUTO_TEST_CASE(ball_dropped_into_the_cup_rests_on_its_floor) {
  const auto model = MujocoModel::FromString(moeps::mjcf::beerpong, "beerpong.xml");
  const mjModel* m = model->raw();
  MjData data(m);
  mjData* d = data.d;
  const int floor = GeomId(m, "cup_base_table_contact");
  const int table = GeomId(m, "table_contact_geom");
  const int ball = GeomId(m, "ball_geom");
  const int mocap = model->MocapId(model->BodyId("cup"));
  struct Drop {
    double cx, cy;
    Eigen::Vector3d from;
    bool into_cup;
  };
  const std::vector<Drop> drops = {{0.0, -1.7, {0.0, -1.832, 1.1}, true},
                                   {-0.3, -2.2, {-0.29, -2.33, 1.2}, true},  // off-axis by 0.01 m and a corner
                                   {0.0, -1.7, {0.25, -1.5, 1.0}, false}};
  for (const Drop& drop : drops) {
    LoadKey(m, d, 0);
    d->mocap_pos[3 * mocap] = drop.cx;
    d->mocap_pos[3 * mocap + 1] = drop.cy;
    PlaceBall(d, drop.from);
    mj_forward(m, d);
    bool touched_floor = false, touched_table = false;
    for (int k = 0; k < 600; ++k) {  // 3 s
      StepPdHold(m, d, kQStart, true);
      touched_floor = touched_floor || InContact(d, ball, floor);
      touched_table = touched_table || InContact(d, ball, table);
    }
    mj_forward(m, d);
    const Eigen::Vector3d p(d->qpos[7], d->qpos[8], d->qpos[9]);
    const double speed = Eigen::Vector3d(d->qvel[7], d->qvel[8], d->qvel[9]).norm();
    BOOST_TEST_MESSAGE("ball dropped from " << drop.from.transpose() << " with the cup at (" << drop.cx << ", "
                                            << drop.cy << "): rests at " << p.transpose() << ", speed " << speed);
    if (drop.into_cup) {
      BOOST_TEST(speed < 1e-3);
      BOOST_TEST(touched_floor);
      BOOST_TEST(InContact(d, ball, floor));  // the success test: in contact at the last step
      BOOST_TEST(!touched_table);
      BOOST_TEST(std::abs(p.z() - 0.89) < 2e-3);
      BOOST_TEST(Eigen::Vector2d(p.x() - drop.cx, p.y() - (drop.cy - 0.132)).norm() < 0.071 - 0.025 + 1e-3);
      // The ball is inside the cup: below the rim site and close to the bottom site.
      BOOST_TEST((p - Vec(d->site_xpos + 3 * model->SiteId("cup_goal_final_table"))).norm() < 0.05);
    } else {
      BOOST_TEST(!touched_floor);
      BOOST_TEST(InContact(d, ball, table));
      BOOST_TEST(std::abs(p.z() - 0.8375) < 2e-3);
    }
  }
}

// The staves are thin (0.01 m) and the contacts soft (about 2 cm of penetration at 6 m/s): a ball thrown
// horizontally at the wall at up to 6 m/s still bounces off it from outside and stays in from inside (at 8 m/s
// it passes through: measured, not tested).
BOOST_AUTO_TEST_CASE(thin_cup_walls_hold_fast_balls) {
  const auto model = MujocoModel::FromString(moeps::mjcf::beerpong, "beerpong.xml");
  const mjModel* m = model->raw();
  MjData data(m);
  mjData* d = data.d;
  const Eigen::Vector2d axis(0.0, -1.7 - 0.132);  // the keyframe's cup
  for (double v : {2.0, 4.0, 6.0}) {
    for (bool inside : {false, true}) {
      LoadKey(m, d, 0);
      PlaceBall(d, Eigen::Vector3d(axis.x() + (inside ? 0.0 : 0.25), axis.y(), 0.91));
      d->qvel[7] = inside ? v : -v;
      for (int k = 0; k < 60; ++k) StepPdHold(m, d, kQStart, true);  // 0.3 s
      const double r = Eigen::Vector2d(d->qpos[7] - axis.x(), d->qpos[8] - axis.y()).norm();
      BOOST_TEST_CONTEXT("v = " << v << (inside ? " from inside" : " from outside")) {
        if (inside) BOOST_TEST(r < 0.071 - 0.025 + 1e-3);
        else BOOST_TEST(r > 0.081 + 0.025);
      }
    }
  }
}

BOOST_AUTO_TEST_SUITE_END()

// ============================================================================================ table tennis
BOOST_AUTO_TEST_SUITE(table_tennis)

BOOST_AUTO_TEST_CASE(loads_with_the_names_and_options_the_task_uses) {
  const auto model = MujocoModel::FromString(moeps::mjcf::table_tennis, "table_tennis.xml");
  const mjModel* m = model->raw();
  BOOST_TEST(model->nq() == 10);
  BOOST_TEST(model->nv() == 10);
  BOOST_TEST(model->nu() == 7);
  for (const char* j : {"ball_x", "ball_y", "ball_z"}) {
    const int id = model->JointId(j);
    BOOST_TEST(m->jnt_type[id] == mjJNT_SLIDE);
    BOOST_TEST(m->jnt_qposadr[id] == 7 + (j[5] - 'x'));
  }
  for (const char* g : {"floor", "table", "net", "bat", "bat_back", "handle", "ball_geom"}) GeomId(m, g);
  model->SiteId("paddle_center");
  // Position servos on the arm's joints in order, with the published gains and control ranges.
  const double kp[7] = {800, 800, 800, 800, 100, 1000, 100};
  const double lo[7] = {-2.6, -1.985, -2.8, -0.9, -4.55, -1.5707, -3};
  const double hi[7] = {2.6, 1.985, 2.8, 3.14159, 1.25, 1.5707, 3};
  for (int a = 0; a < 7; ++a) {
    BOOST_TEST_CONTEXT("actuator " << a) {
      BOOST_TEST(m->actuator_trnid[2 * a] == model->JointId(kTableTennisWam[a + 1].joint));
      BOOST_TEST(m->actuator_gainprm[mjNGAIN * a] == kp[a]);
      BOOST_TEST(m->actuator_biasprm[mjNBIAS * a + 1] == -kp[a]);
      BOOST_TEST(m->actuator_biasprm[mjNBIAS * a + 2] == 0.0);  // no servo damping
      BOOST_TEST(m->actuator_ctrllimited[a] == 1);
      BOOST_TEST(m->actuator_ctrlrange[2 * a] == lo[a]);
      BOOST_TEST(m->actuator_ctrlrange[2 * a + 1] == hi[a]);
    }
  }
  BOOST_TEST(m->nkey == 1);
  BOOST_TEST(std::string(mj_id2name(m, mjOBJ_KEY, 0)) == "init");
  CheckPinnedOptions(m, 0.002);
}

BOOST_AUTO_TEST_CASE(joints_inertials_and_racket_equal_the_table) {
  const auto model = MujocoModel::FromString(moeps::mjcf::table_tennis, "table_tennis.xml");
  const mjModel* m = model->raw();
  CheckChainAgainstTable(m, kTableTennisWam);
  const int racket = model->BodyId("racket");
  CheckCollisionClasses(m, kTableTennisWam, racket);
  BOOST_TEST(m->body_parentid[racket] == model->BodyId("wrist_palm_link"));
  BOOST_TEST((Vec(m->body_pos + 3 * racket) - kRacketInPalm).norm() == 0.0);
  BOOST_TEST(m->body_jntnum[racket] == 0);
  // The racket's mass: the blade, the back face and the handle at 1000 kg/m^3 (stated per geom).
  const double pi = std::acos(-1.0);
  const double blade = 1000 * pi * 0.075 * 0.075 * 0.01, back = 1000 * pi * 0.0749 * 0.0749 * 0.005;
  const double handle = 1000 * 0.01 * 0.02 * 0.1;
  BOOST_TEST(m->body_mass[racket] == blade + back + handle, boost::test_tools::tolerance(1e-5));
  BOOST_TEST(std::abs(m->body_mass[racket] - 0.285) < 1e-3);
  // Blade and back face: two distinct cylinders about the racket's x axis, the back one 0.1 mm further back.
  const int bat = GeomId(m, "bat"), bat_back = GeomId(m, "bat_back");
  BOOST_TEST(bat != bat_back);
  for (int g : {bat, bat_back}) {
    BOOST_TEST(m->geom_bodyid[g] == racket);
    BOOST_TEST(m->geom_type[g] == mjGEOM_CYLINDER);
    BOOST_TEST(
        SameRotation(Quat(m->geom_quat + 4 * g), Eigen::Quaterniond(std::sqrt(0.5), 0, std::sqrt(0.5), 0), 1e-12));
    BOOST_TEST(m->geom_condim[g] == 4);
    BOOST_TEST(m->geom_solref[2 * g] == 0.1);
    BOOST_TEST(m->geom_solref[2 * g + 1] == 0.03);
    for (int i = 0; i < 3; ++i) BOOST_TEST(m->geom_friction[3 * g + i] == 0.1);
  }
  BOOST_TEST(m->geom_size[3 * bat] == 0.075);
  BOOST_TEST(m->geom_size[3 * bat + 1] == 0.005);
  BOOST_TEST(m->geom_size[3 * bat_back] == 0.0749);
  BOOST_TEST(m->geom_size[3 * bat_back + 1] == 0.0025);
  BOOST_TEST(m->geom_pos[3 * bat] == 0.0);
  BOOST_TEST(m->geom_pos[3 * bat_back] == -0.0026);
  const int site = model->SiteId("paddle_center");
  BOOST_TEST(m->site_bodyid[site] == racket);
  BOOST_TEST(Vec(m->site_pos + 3 * site).norm() == 0.0);
  // Ball.
  const int ball = GeomId(m, "ball_geom");
  BOOST_TEST(m->geom_size[3 * ball] == 0.025);
  BOOST_TEST(m->body_mass[m->geom_bodyid[ball]] == 0.1);
  BOOST_TEST(m->geom_condim[ball] == 4);
  BOOST_TEST(m->geom_priority[ball] == 1);
  BOOST_TEST(m->geom_friction[3 * ball] == 0.1);
  BOOST_TEST(m->geom_solref[2 * ball] == 0.1);
  BOOST_TEST(m->geom_solref[2 * ball + 1] == 0.03);
  // Table and net.
  const int table = GeomId(m, "table"), net = GeomId(m, "net");
  BOOST_TEST(m->geom_pos[3 * table + 2] + m->geom_size[3 * table + 2] == 0.77, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(m->geom_size[3 * table] == 1.37);
  BOOST_TEST(m->geom_size[3 * table + 1] == 0.7625);
  BOOST_TEST(m->geom_pos[3 * net + 2] + m->geom_size[3 * net + 2] == 0.9225, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(m->geom_size[3 * net + 1] == 0.915);
}

BOOST_AUTO_TEST_CASE(forward_kinematics_matches_the_frame_table) {
  const auto model = MujocoModel::FromString(moeps::mjcf::table_tennis, "table_tennis.xml");
  const mjModel* m = model->raw();
  MjData data(m);
  mjData* d = data.d;
  const int site = model->SiteId("paddle_center");
  const double zero[7] = {0, 0, 0, 0, 0, 0, 0};
  for (const double* q : {zero, kQInitTt}) {
    mj_resetData(m, d);
    for (int j = 0; j < 7; ++j) d->qpos[j] = q[j];
    mj_forward(m, d);
    const std::vector<Pose> fk = ChainFk(kTableTennisWam, q);
    double worst_body = 0;
    for (size_t i = 0; i < kTableTennisWam.size(); ++i) {
      const int b = model->BodyId(kTableTennisWam[i].body);
      worst_body = std::max(worst_body, (Vec(d->xpos + 3 * b) - fk[i].p).norm());
    }
    const Eigen::Vector3d racket_fk = fk.back().p + fk.back().r * kRacketInPalm;
    const double err = (Vec(d->site_xpos + 3 * site) - racket_fk).norm();
    BOOST_TEST_MESSAGE("table tennis FK at q = " << (q == zero ? "0" : "q_init") << ": paddle centre "
                                                 << racket_fk.transpose() << ", |MuJoCo - ours| = " << err
                                                 << " (bodies " << worst_body << ")");
    BOOST_TEST(worst_body < 1e-12);
    BOOST_TEST(err < 1e-12);
  }
  // At q = 0 the arm hangs straight down from z 2.0: 0.346 (shoulder) + 0.55 (elbow) + 0.3 (wrist) + 0.26.
  const std::vector<Pose> down = ChainFk(kTableTennisWam, zero);
  const Eigen::Vector3d paddle_down = down.back().p + down.back().r * kRacketInPalm;
  BOOST_TEST((paddle_down - Eigen::Vector3d(2.1, 0, 2.0 - 0.346 - 0.55 - 0.3 - 0.26)).norm() < 1e-12);
  LoadKey(m, d, 0);
  for (int j = 0; j < 7; ++j) {
    BOOST_TEST(d->qpos[j] == kQInitTt[j]);
    BOOST_TEST(d->ctrl[j] == kQInitTt[j]);
  }
  BOOST_TEST(d->ncon == 0);
}

// The hanging arm at its initial pose, servos commanded to it and qfrc_applied = qfrc_bias, stays within
// 1e-3 rad for 2 s; without the compensation the servos alone let it sag by more.
BOOST_AUTO_TEST_CASE(gravity_compensation_holds_the_hanging_arm) {
  const auto model = MujocoModel::FromString(moeps::mjcf::table_tennis, "table_tennis.xml");
  const mjModel* m = model->raw();
  MujocoEnv env(model);
  mjData* d = env.raw_data();
  for (bool compensate : {true, false}) {
    LoadKey(m, d, 0);
    PlaceBall(d, Eigen::Vector3d(-2.0, 2.0, 0.025));  // on the floor, out of the way
    mj_forward(m, d);
    double drift = 0;
    for (int k = 0; k < 1000; ++k) {  // 2 s
      mj_step1(m, d);
      for (int j = 0; j < 7; ++j) d->qfrc_applied[j] = compensate ? d->qfrc_bias[j] : 0.0;
      mj_step2(m, d);
      drift = std::max(drift, ArmDrift(d, kQInitTt));
    }
    BOOST_TEST_MESSAGE("table tennis hold at q_init, " << (compensate ? "with" : "without")
                                                       << " gravity compensation: max drift over 2 s " << drift
                                                       << " rad");
    if (compensate) {
      BOOST_TEST(drift < 1e-3);
      BOOST_TEST(RobotContacts(m, d, kTableTennisWam) == 0);
    } else {
      BOOST_TEST(drift > 2e-3);
    }
  }
}

// A ball dropped onto the table bounces: after its first table contact it rises again (by more than 0.1 m).
BOOST_AUTO_TEST_CASE(ball_bounces_on_the_table) {
  const auto model = MujocoModel::FromString(moeps::mjcf::table_tennis, "table_tennis.xml");
  const mjModel* m = model->raw();
  MjData data(m);
  mjData* d = data.d;
  const int ball = GeomId(m, "ball_geom"), table = GeomId(m, "table");
  LoadKey(m, d, 0);
  const double drop = 1.2;
  PlaceBall(d, Eigen::Vector3d(-0.7, 0.2, drop));
  mj_forward(m, d);
  int first_contact = -1;
  double lowest = drop, apex_after = 0;
  for (int k = 0; k < 750; ++k) {  // 1.5 s
    mj_step1(m, d);                // positions, contacts and bias forces of the current state
    const double z = d->qpos[9];
    if (first_contact < 0 && InContact(d, ball, table)) first_contact = k;
    if (first_contact >= 0) {
      lowest = std::min(lowest, z);
      apex_after = std::max(apex_after, z);
    }
    for (int j = 0; j < 7; ++j) d->qfrc_applied[j] = d->qfrc_bias[j];
    mj_step2(m, d);
  }
  BOOST_TEST_REQUIRE(first_contact >= 0);
  BOOST_TEST_MESSAGE("table tennis: ball dropped from z " << drop << " first touches the table after "
                                                          << first_contact * m->opt.timestep << " s, lowest centre "
                                                          << lowest << ", rebound apex " << apex_after);
  BOOST_TEST(lowest > 0.77);  // never through the table
  BOOST_TEST(lowest < 0.77 + 0.025);
  BOOST_TEST(apex_after > lowest + 0.1);
}

// The two racket faces are separate geoms: a ball touching the front face contacts "bat" only, one touching
// the back contacts "bat_back" only.
BOOST_AUTO_TEST_CASE(front_and_back_faces_are_distinct_contacts) {
  const auto model = MujocoModel::FromString(moeps::mjcf::table_tennis, "table_tennis.xml");
  const mjModel* m = model->raw();
  MjData data(m);
  mjData* d = data.d;
  const int ball = GeomId(m, "ball_geom"), bat = GeomId(m, "bat"), bat_back = GeomId(m, "bat_back");
  const int racket = model->BodyId("racket");
  LoadKey(m, d, 0);
  const Eigen::Vector3d centre = Vec(d->xpos + 3 * racket);
  const Eigen::Vector3d normal(d->xmat[9 * racket], d->xmat[9 * racket + 3], d->xmat[9 * racket + 6]);
  const double r = 0.025, overlap = 5e-5;
  struct Case {
    double offset;  // ball centre along the racket's x axis
    int expect, other;
  };
  for (const Case& c : {Case{0.005 + r - overlap, bat, bat_back}, Case{-(0.0051 + r - overlap), bat_back, bat}}) {
    PlaceBall(d, centre + c.offset * normal);
    mj_forward(m, d);
    BOOST_TEST(InContact(d, ball, c.expect));
    BOOST_TEST(!InContact(d, ball, c.other));
  }
}

// A moving ball sinks millimetres into the soft racket (about 5 mm at 2 m/s), far more than the back face's
// 0.1 mm: a ball hitting the back touches "bat" as well, in the very step of first contact, so the geom alone
// does not tell the faces apart. The contact normal does: in the racket frame it points +x (from the blade
// to the ball) for a front hit and -x for a back hit. (From the front, only "bat" is touched in that step.)
BOOST_AUTO_TEST_CASE(a_moving_ball_touches_both_faces_the_normal_tells_them_apart) {
  const auto model = MujocoModel::FromString(moeps::mjcf::table_tennis, "table_tennis.xml");
  const mjModel* m = model->raw();
  MjData data(m);
  mjData* d = data.d;
  const int ball = GeomId(m, "ball_geom"), bat = GeomId(m, "bat"), bat_back = GeomId(m, "bat_back");
  const int racket = model->BodyId("racket");
  for (double side : {1.0, -1.0}) {  // +1: towards the front face, -1: towards the back face
    LoadKey(m, d, 0);
    const Eigen::Vector3d centre = Vec(d->xpos + 3 * racket);
    const Eigen::Vector3d x(d->xmat[9 * racket], d->xmat[9 * racket + 3], d->xmat[9 * racket + 6]);
    PlaceBall(d, centre + side * 0.1 * x);
    for (int i = 0; i < 3; ++i) d->qvel[7 + i] = -side * 2.0 * x[i];  // 2 m/s at the blade
    mj_forward(m, d);
    bool first = false;
    for (int k = 0; k < 100 && !first; ++k) {
      mj_step1(m, d);
      for (int i = 0; i < d->ncon; ++i) {
        const mjContact& c = d->contact[i];
        const int other = c.geom1 == ball ? c.geom2 : c.geom1;
        if (other != bat && other != bat_back) continue;
        first = true;
        // The normal from the racket geom to the ball (MuJoCo's points from geom1 to geom2).
        const Eigen::Vector3d n = (c.geom1 == ball ? -1.0 : 1.0) * Eigen::Vector3d(c.frame[0], c.frame[1], c.frame[2]);
        BOOST_TEST_CONTEXT((side > 0 ? "front" : "back") << " hit, contact with " << mj_id2name(m, mjOBJ_GEOM, other)) {
          BOOST_TEST(n.dot(x) * side > 0.99);
        }
      }
      if (first) {
        BOOST_TEST(InContact(d, ball, bat));  // both ways
        BOOST_TEST(InContact(d, ball, bat_back) == (side < 0));
      }
      for (int j = 0; j < 7; ++j) d->qfrc_applied[j] = d->qfrc_bias[j];
      mj_step2(m, d);
    }
    BOOST_TEST(first);
  }
}

BOOST_AUTO_TEST_SUITE_END()

#endif  // MOEPS_HAVE_MUJOCO
