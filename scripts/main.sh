#!/usr/bin/env bash
# The main job: sets up cffdi if needed, then flies one closed-loop episode of the default
# scenario and writes its summary, time series, a rendered frame and plots to out/default.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
cd "$CFFDI_REPO"
cffdi run scenarios/default.toml --seed 0 --out out/default "$@"
