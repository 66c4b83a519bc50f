#!/usr/bin/env bash
# The 2-D reflex walker of the v4 physics (assets/controllers/reflex_2d_1.25_v4.json, musclewalk/Walk2D-v4: the knee
# muscles' moments in OpenSim's sign, no path movers) from the nominal parameters, in three control-optimize stages:
#   1. from nominal (all ones): the cost of reflex_2d_1.25_v2_from_nominal.json, seed 6 (100 generations); it walks
#      30 s from 5 of 5 phases but swings the knee to 79 deg (target 45-70);
#   2. the knee term (--knee-weight 1 beyond 65 deg): knee peak 61 deg, heel strike first on 82-100 % of strikes;
#   3. the heel-strike term of the 3-D walkers (--heel-weight 100 --heel-pitch 0.1) on top.
# Each stage starts from the previous stage's best. Run from the repository root with the package installed; the run
# folders land in runs/ (resumable: re-run).
#
#   bash assets/controllers/make_reflex_2d_v4.sh      # -> runs/r2d_v4_heel/best.json, copied to reflex_2d_1.25_v4.json
set -euo pipefail
cost=(--env musclewalk/Walk2D-v4 --speed 1.25 --popsize 16 --episode-s 10 --phases 0.0 0.4 0.8 --init-activation 0.05
      --lean-weight 50 --stance-weight 30 --gait-weight 0.2 --flat-weight 30 --workers 2)
musclewalk control optimize "${cost[@]}" --seed 6 --sigma0 0.15 --max-minutes 15 --out runs/r2d_v4_nominal
musclewalk control optimize "${cost[@]}" --seed 8 --init-params runs/r2d_v4_nominal/best.json --sigma0 0.05 \
    --generations 40 --knee-weight 1 --knee-peak-max 65 --out runs/r2d_v4_knee65
musclewalk control optimize "${cost[@]}" --seed 9 --init-params runs/r2d_v4_knee65/best.json --sigma0 0.04 \
    --generations 40 --knee-weight 1 --knee-peak-max 65 --heel-weight 100 --heel-pitch 0.1 --out runs/r2d_v4_heel
cp runs/r2d_v4_heel/best.json assets/controllers/reflex_2d_1.25_v4.json
