#!/usr/bin/env bash
# CI a: Release with the default compiler (gcc), every backend that is installed, the whole suite, including
# ctest install_consumer (install, then tests/consumer and every example built against it with no flags).
set -euo pipefail
cd "$(dirname "$0")/.."
. scripts/ci_lib.sh
ci_configure build -DCMAKE_BUILD_TYPE=Release
ci_build build
grep -A8 "features have been enabled" build.log | sed 's/^/  /' || true
ci_ctest build
