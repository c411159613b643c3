#!/usr/bin/env bash
# The main job: sets up cffdi if needed, then flies one closed-loop episode of the paper's Case 2
# (the lens breaks 1.5 s after deployment, severe) diagnosed by passive FDI (PF), and writes its
# summary, time series, a rendered frame and plots, the diagnosis panel among them, to out/main.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
cd "$CFFDI_REPO"
cffdi run scenarios/case2_sensor_damage_severe.toml --method passive --seed 0 --out out/main "$@"
