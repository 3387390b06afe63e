#!/usr/bin/env bash
# CI d: every optional backend OFF, shared libraries: core, the stubs and the suite that such a build has
# (backend tests skip themselves; the stubs' errors are checked), and install_consumer against a shared install.
set -euo pipefail
cd "$(dirname "$0")/.."
. scripts/ci_lib.sh
ci_configure build-minimal -DCMAKE_BUILD_TYPE=Release -DBUILD_SHARED_LIBS=ON \
  -DMOEPS_WITH_NLOPT=OFF -DMOEPS_WITH_IPOPT=OFF -DMOEPS_WITH_CERES=OFF -DMOEPS_WITH_MUJOCO=OFF -DMOEPS_WITH_MPI=OFF
ci_build build-minimal
ci_ctest build-minimal
# The CLI: a missing NLopt and a missing MuJoCo are the same kind of error ("this build of moeps has no ...").
set +e
./build-minimal/moeps optimize --function sphere --dim 2 --solver nlopt --out build-minimal/ci-nlopt > build-minimal/ci-nlopt.txt 2>&1
nlopt_rc=$?
./build-minimal/moeps train --task reacher5-sparse --out build-minimal/ci-mujoco > build-minimal/ci-mujoco.txt 2>&1
mujoco_rc=$?
set -e
grep -q "not built into this moeps (NLopt" build-minimal/ci-nlopt.txt || { cat build-minimal/ci-nlopt.txt; exit 1; }
grep -q "not built into this moeps (MuJoCo" build-minimal/ci-mujoco.txt || { cat build-minimal/ci-mujoco.txt; exit 1; }
[ "$nlopt_rc" -eq "$mujoco_rc" ] && [ "$nlopt_rc" -ne 0 ] \
  || { echo "missing NLopt exits $nlopt_rc, missing MuJoCo exits $mujoco_rc: must be the same non-zero code"; exit 1; }
echo "  missing NLopt / MuJoCo: both exit $nlopt_rc with 'not built into this moeps'"
