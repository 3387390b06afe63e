// The MuJoCo-independent part of rollouts/mujoco_env.h.
#include "moeps/rollouts/mujoco_env.h"

namespace moeps {

const char* SimStatusName(SimStatus status) {
  switch (status) {
    case SimStatus::kOk: return "ok";
    case SimStatus::kNonFinite: return "non-finite";
    case SimStatus::kWarning: return "warning";
    case SimStatus::kVelocityBound: return "velocity-bound";
    case SimStatus::kError: return "error";
  }
  return "?";
}

}  // namespace moeps
