#!/usr/bin/env bash
# Issue 12's time-to-find test for the 3-D walk on v4 physics (musclewalk/Walk3D-v4), from the nominal parameters:
#
#   stage 0  the 2-D chain from nominal, make_reflex_2d_v4.sh (its three stages reproduce reflex_2d_1.25_v4.json
#            bit for bit; 9.7 min of wall time measured on the idle machine, 2026-12-25). With --from-2d-file the
#            chain is not run again: its output, the committed file, is used, and its measured minutes are counted.
#   stage 1  3-D straight from that walker, no frontal assistance: its frontal-plane parameters at their nominal
#            values and searched with wide steps (the prototype: a 3-D walk of 25 s after 17 min this way),
#            8 perturbed starts of 10 s at reference phase 0.4 (reset noise 0.01)
#   stage 2  8 perturbed starts of 20 s, with the heel-strike and drift terms of make_reflex_3d.sh --v4-heel
#
# Measured 2026-12-25 with --from-2d-file (assets/controllers/README.md, "The 60-minute test"): after stage 1's 20 min
# the best survives 4.1 s of 10 on average; stage 2 was not run. The test is not met this way.
#
# Each stage stops at its --max-minutes; none is stopped by hand. Run from the repository root with the package
# installed; run folders land in runs/f3d4_* (resumable: re-run).
#
#   bash assets/controllers/make_reflex_3d_fast_v4.sh [--from-2d-file] [RUNS_PREFIX]   # default runs/f3d4
set -euo pipefail
from_file=0
if [[ "${1:-}" == "--from-2d-file" ]]; then from_file=1; shift; fi
pre="${1:-runs/f3d4}"
cost=(--env musclewalk/Walk3D-v4 --speed 1.25 --init-activation 0.05 --gait-weight 0.2 --stance-weight 30
      --lean-weight 50 --drift-weight 10 --yaw-weight 20 --flat-weight 30 --fall-survival-only --workers 2)
eight=(--phases 0.4 0.4 0.4 0.4 0.4 0.4 0.4 0.4 --reset-noise 0.01)
start=$(date +%s)
if [[ $from_file == 1 ]]; then
    prev=assets/controllers/reflex_2d_1.25_v4.json
    echo "stage 0: the committed output of make_reflex_2d_v4.sh (9.7 min measured)"
else
    bash assets/controllers/make_reflex_2d_v4.sh
    prev=runs/r2d_v4_heel/best.json
    echo "stage 0 done after $(( ($(date +%s) - start) / 60 )) min of wall time"
fi
stage() {  # stage NAME SEED MINUTES [more optimize options]
    local name="$1" out="${pre}_$1" seed="$2" mins="$3"
    shift 3
    musclewalk control optimize "${cost[@]}" --seed "$seed" --init-params "$prev" --generations 1000 \
        --max-minutes "$mins" "$@" --out "$out"
    prev="$out/best.json"
    echo "stage $name done after $(( ($(date +%s) - start) / 60 )) min of wall time"
}
#     name       seed min  CMA-ES step sizes and starts
stage free        81  20  --sigma0 0.05 --frontal-sigma 0.3 --episode-s 10 "${eight[@]}" --popsize 16
stage perturbed   82  25  --sigma0 0.03 --frontal-sigma 0.06 --episode-s 20 "${eight[@]}" --popsize 16 \
    --drift-weight 40 --flat-weight 40 --speed-weight 60 --heel-weight 100 --heel-pitch 0.1 --heel-worst-weight 200
echo "all stages after $(( ($(date +%s) - start) / 60 )) min of wall time: $prev"
