#!/usr/bin/env bash
# Issue 12's time-to-find test for the 3-D walk: from the nominal parameters (all ones) to a 3-D walker on the
# perturbed protocol (reference phase 0.4, reset noise 0.01) within 60 minutes of wall time on 2 cores, each stage
# stopped by its --max-minutes (no stage is stopped by hand), each starting from the previous stage's best:
#
#   stage 0  2-D from nominal (the command of reflex_2d_1.25_v2_from_nominal.json: 3 starts of 10 s, 100 generations)
#   stage 1-4  3-D with the frontal-plane assistance of the curriculum at 0.5, 0.25, 0.1, 0.04
#            (WalkConfig.frontal_assist), 8 perturbed starts of 10 s at phase 0.4
#   stage 5  3-D without assistance, the same starts
#   stage 6  16 perturbed starts of 20 s at phase 0.4, drift, foot-flat, speed and heel-strike terms weighed up
#            (the cost of make_reflex_3d.sh --perturbed-heel)
#
# Measured 2026-12-22 (assets/controllers/README.md, "The 60-minute test"): the walk is lost between assistance 0.25 and
# 0.1, and the run was stopped after stage 5 (34.5 min of evaluation), its best falling within 5 s: the test is not met.
#
# Run from the repository root with the package installed; run folders land in runs/f3d_* (resumable: re-run).
#
#   bash assets/controllers/make_reflex_3d_fast.sh [RUNS_PREFIX]   # default runs/f3d
#
# --v4: the same test on v4 physics (musclewalk/Walk3D-v4), straight from the 2-D walker without assistance:
#
#   stage 0  the 2-D chain from nominal, make_reflex_2d_v4.sh (its three stages reproduce reflex_2d_1.25_v4.json
#            bit for bit; 9.7 min of wall time measured on the idle machine, 2026-12-25). With --from-2d-file the
#            chain is not run again: its output, the committed file, is used, and its measured minutes are counted.
#   stage 1  3-D from that walker, its frontal-plane parameters at their nominal values and searched with wide steps
#            (the prototype: a 3-D walk of 25 s after 17 min this way), 8 perturbed starts of 10 s
#   stage 2  8 perturbed starts of 20 s, with the heel-strike and drift terms of make_reflex_3d.sh --v4-heel
#
# Measured 2026-12-25 with --from-2d-file (assets/controllers/README.md, "The 60-minute test"): after stage 1's 20 min
# the best survives 4.1 s of 10 on average; stage 2 was not run. The test is not met this way either.
#
#   bash assets/controllers/make_reflex_3d_fast.sh --v4 [--from-2d-file] [RUNS_PREFIX]   # default runs/f3d4
set -euo pipefail
v4=0 from_file=0
if [[ "${1:-}" == "--v4" ]]; then v4=1; shift; fi
if [[ $v4 == 1 && "${1:-}" == "--from-2d-file" ]]; then from_file=1; shift; fi
env=musclewalk/Walk3D-v3
if [[ $v4 == 1 ]]; then env=musclewalk/Walk3D-v4; fi
cost=(--env "$env" --speed 1.25 --init-activation 0.05 --gait-weight 0.2 --stance-weight 30
      --lean-weight 50 --drift-weight 10 --yaw-weight 20 --flat-weight 30 --fall-survival-only --workers 2)
eight=(--episode-s 10 --phases 0.4 0.4 0.4 0.4 0.4 0.4 0.4 0.4 --reset-noise 0.01)
sixteen=(--episode-s 20 --phases 0.4 0.4 0.4 0.4 0.4 0.4 0.4 0.4 0.4 0.4 0.4 0.4 0.4 0.4 0.4 0.4 --reset-noise 0.01)
start=$(date +%s)
stage() {  # stage NAME SEED MINUTES [more optimize options]
    local name="$1" out="${pre}_$1" seed="$2" mins="$3"
    shift 3
    musclewalk control optimize "${cost[@]}" --seed "$seed" --init-params "$prev" --generations 1000 \
        --max-minutes "$mins" "$@" --out "$out"
    prev="$out/best.json"
    echo "stage $name done after $(( ($(date +%s) - start) / 60 )) min of wall time"
}
if [[ $v4 == 1 ]]; then
    pre="${1:-runs/f3d4}"
    if [[ $from_file == 1 ]]; then
        prev=assets/controllers/reflex_2d_1.25_v4.json
        echo "stage 0: the committed output of make_reflex_2d_v4.sh (9.7 min measured)"
    else
        bash assets/controllers/make_reflex_2d_v4.sh
        prev=runs/r2d_v4_heel/best.json
        echo "stage 0 done after $(( ($(date +%s) - start) / 60 )) min of wall time"
    fi
    #     name       seed min  CMA-ES step sizes and starts
    stage free        81  20  --sigma0 0.05 --frontal-sigma 0.3 "${eight[@]}" --popsize 16
    stage perturbed   82  25  --sigma0 0.03 --frontal-sigma 0.06 --episode-s 20 --phases 0.4 0.4 0.4 0.4 0.4 0.4 0.4 \
        0.4 --reset-noise 0.01 --popsize 16 --drift-weight 40 --flat-weight 40 --speed-weight 60 --heel-weight 100 \
        --heel-pitch 0.1 --heel-worst-weight 200
    echo "all stages after $(( ($(date +%s) - start) / 60 )) min of wall time: $prev"
    exit 0
fi
pre="${1:-runs/f3d}"
musclewalk control optimize --env Walk2D --speed 1.25 --seed 5 --sigma0 0.15 --popsize 16 --max-minutes 15 \
    --episode-s 10 --phases 0.0 0.4 0.8 --init-activation 0.05 --lean-weight 50 --stance-weight 30 \
    --gait-weight 0.2 --flat-weight 30 --workers 2 --out "${pre}_2d"
prev="${pre}_2d/best.json"
#     name       seed min  assistance             CMA-ES step sizes
stage assist_0.5  71  4    --frontal-assist 0.5   --sigma0 0.08 --frontal-sigma 0.3  "${eight[@]}" --popsize 16
stage assist_0.25 72  5    --frontal-assist 0.25  --sigma0 0.06 --frontal-sigma 0.2  "${eight[@]}" --popsize 16
stage assist_0.1  73  6    --frontal-assist 0.1   --sigma0 0.06 --frontal-sigma 0.2  "${eight[@]}" --popsize 16
stage assist_0.04 74  5    --frontal-assist 0.04  --sigma0 0.05 --frontal-sigma 0.15 "${eight[@]}" --popsize 16
stage free        75  8                           --sigma0 0.05 --frontal-sigma 0.15 "${eight[@]}" --popsize 16
stage perturbed   76  20                          --sigma0 0.03 --frontal-sigma 0.06 "${sixteen[@]}" --popsize 16 \
    --drift-weight 40 --flat-weight 40 --speed-weight 60 --heel-weight 100 --heel-pitch 0.1
echo "all stages after $(( ($(date +%s) - start) / 60 )) min of wall time: $prev"
