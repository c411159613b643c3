#!/usr/bin/env bash
# The main job: sets up cffdi if needed, then flies one closed-loop episode of the paper's mild
# Case 1 (the scene starts to spin 1.5 s after deployment, slowly) diagnosed by active FDI (AF:
# the MCTS planner over Effective Information), writes its summary, time series, a rendered frame
# and plots to out/main, and draws the paper's Fig. 4 panel of that case, AF beside PF, to
# out/main/comparison.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
cd "$CFFDI_REPO"
cffdi run scenarios/case1_dynamic_scene_mild.toml --method active --seed 0 --out out/main "$@"
python -m cffdi.comparison --cases 1 --severities mild --methods passive active --seed 0 \
  --out out/main/comparison
