#!/usr/bin/env bash
# The 3-D reflex walker draft (assets/controllers/reflex_3d_1.25_v3_draft.json) from the 2-D foot-flat walker, by a frontal-plane
# assistance that fades out stage by stage (WalkConfig.frontal_assist, musclewalk/envs/assist.py; the curriculum of
# Yu, Turk & Liu 2018), then four stages without it (a wider population, then 8 and 10 starts of 15 s for robustness). Each stage starts from the previous stage's best;
# --generations is the generation at which each stage's best was found, so the chain reproduces the shipped file.
# Run from the repository root with the package installed; the run folders land in runs/ (resumable: re-run).
#
#   bash assets/controllers/make_reflex_3d.sh           # the nine stages -> reflex_3d_1.25_v3_draft.json
#   bash assets/controllers/make_reflex_3d.sh --steer   # one more stage -> reflex_3d_1.25_v3_draft2.json: from the
#       v3 draft with the steering gain cy_f set to 0.15 (reflex_3d_1.25_v3_steer_start.json, parameter version 2),
#       15 starts of 10 s that move every generation (--phase-jitter), drift and foot-flat weighed more
#   bash assets/controllers/make_reflex_3d.sh --perturbed GENERATIONS [DRAWS]   # from the draft2 file: DRAWS
#       (default 6) perturbed starts of 20 s at reference phase 0.4 (--reset-noise 0.01, fresh perturbations every
#       generation), drift weighed 40 -> runs/r3d_perturbed/best.json at GENERATIONS (runs/r3d_perturbed_DRAWS
#       when DRAWS is given)
#   bash assets/controllers/make_reflex_3d.sh --perturbed-speed GENERATIONS   # from runs/r3d_perturbed_16/best.json
#       (the stage above with 16 draws, run to generation 77): the same starts, speed weighed 60 instead of 20
#       -> runs/r3d_perturbed_16_speed/best.json, copied to reflex_3d_1.25_v3_draft3.json
#   bash assets/controllers/make_reflex_3d.sh --perturbed-heel GENERATIONS   # from reflex_3d_1.25_v3_draft3.json: the
#       same starts and speed weight, the foot's pitch at heel strike below 0.1 rad charged 100 per rad (--heel-weight)
#       -> runs/r3d_perturbed_16_heel/best.json (measured, not shipped: README, draft3 section)
#   bash assets/controllers/make_reflex_3d.sh --perturbed-noise GENERATIONS   # from reflex_3d_1.25_v3_draft3.json: the
#       cost of --perturbed-heel, every excitation perturbed by Gaussian noise of sd 0.02 (--excitation-noise; draft3
#       falls within 1.3-5 s under it) -> runs/r3d_perturbed_16_noise/best.json (measured, not shipped: README)
#   bash assets/controllers/make_reflex_3d.sh --perturbed-clock GENERATIONS   # from reflex_3d_1.25_v3_draft3.json: the
#       cost of --perturbed-heel, and the hip / knee / ankle RMSE against the reference on the episode's own clock
#       charged 0.5 per deg (--clock-weight: cadence and phase drift; act evaluate's cumulative RMSE is on that clock)
#       (8 perturbed starts) -> runs/r3d_perturbed_8_clock/best.json
#   bash assets/controllers/make_reflex_3d.sh --perturbed-cadence GENERATIONS   # the same from draft3, plus the
#       mean stride time against the reference's cycle charged 50 per s (--cadence-weight: draft3 strides every
#       0.94 s against 1.145, and the clock term is flat that far out of phase) -> runs/r3d_perturbed_8_cadence
#   bash assets/controllers/make_reflex_3d.sh --v4 GENERATIONS   # draft3 retuned on musclewalk/Walk3D-v4 (v4 physics:
#       the knee muscles' moments in OpenSim's sign, no path movers; draft3 walks 20 s from 4 of its 5 perturbed
#       starts there): the cost of --perturbed-heel on 8 perturbed starts -> runs/r3d_v4/best.json
#   bash assets/controllers/make_reflex_3d.sh --v4-heel GENERATIONS   # from reflex_3d_1.25_v4_draft.json, whose one
#       flat landing in about twenty is the left foot's first, 0.1 s after the start: the --v4 cost plus the worst
#       strike's shortfall below 0.1 rad charged 200 per rad (--heel-worst-weight; the mean term barely sees one
#       strike) -> runs/r3d_v4_heel/best.json; at generation 65, reflex_3d_1.25_v4_heel.json
#   bash assets/controllers/make_reflex_3d.sh --v4-cadence STRIDE GENERATIONS   # toward the reference's cadence in
#       steps (issue 13: the walkers stride every 0.94 s, the reference every 1.145 s): the --v4-heel cost plus the
#       mean stride time against STRIDE charged 50 per s (--cadence-weight, --stride-time); STRIDE 1.0 starts from
#       reflex_3d_1.25_v4_heel.json, 1.05 / 1.1 / 1.145 from the previous stage's best -> runs/r3d_v4_cadence_STRIDE
#   bash assets/controllers/make_reflex_3d.sh --v4-shape GENERATIONS   # the gait's shape (issue 13: on its own
#       cycles the heel walker's hip flexes 12 deg less than the reference's and its hip / knee / ankle cycles are
#       16.7 deg off): the --v4-heel cost with the gait-cycle term weighed 1 per deg instead of 0.2, and the mean
#       stride time against the reference's 1.145 s charged 20 per s -> runs/r3d_v4_shape
set -euo pipefail
cost=(--env musclewalk/Walk3D-v3 --speed 1.25 --init-activation 0.05 --gait-weight 0.2 --stance-weight 30
      --lean-weight 50 --drift-weight 10 --yaw-weight 20 --flat-weight 30 --fall-survival-only --workers 2)
four=(--episode-s 10 --phases 0.0 0.25 0.5 0.75)
fifteen=(--episode-s 10 --phases 0.0 0.0667 0.1333 0.2 0.2667 0.3333 0.4 0.4667 0.5333 0.6 0.6667 0.7333 0.8 0.8667
         0.9333 --phase-jitter 0.0333)
prev=assets/controllers/reflex_2d_1.25_v2_footflat.json
stage() {  # stage NAME SEED GENERATIONS [more optimize options]
    local out="runs/r3d_$1" seed="$2" gens="$3"
    shift 3
    musclewalk control optimize "${cost[@]}" --seed "$seed" --init-params "$prev" --generations "$gens" "$@" \
        --out "$out"
    prev="$out/best.json"
}
perturbed() {  # perturbed SEED INIT OUT GENERATIONS DRAWS SIGMA0 FRONTAL_SIGMA [more optimize options]
    local seed="$1" init="$2" out="$3" gens="$4" draws="$5" sigma="$6" fsigma="$7" phases=() k
    shift 7
    for ((k = 0; k < draws; k++)); do phases+=(0.4); done
    musclewalk control optimize "${cost[@]}" --seed "$seed" --init-params "$init" \
        --sigma0 "$sigma" --frontal-sigma "$fsigma" --episode-s 20 --phases "${phases[@]}" --reset-noise 0.01 \
        --popsize 16 --drift-weight 40 --flat-weight 40 "$@" --generations "$gens" --out "$out"
}
if [[ "${1:-}" == "--perturbed" ]]; then
    if [[ -n "${3:-}" ]]; then
        perturbed $((34 + $3)) assets/controllers/reflex_3d_1.25_v3_draft2.json "runs/r3d_perturbed_$3" "$2" "$3" 0.03 0.06
    else
        perturbed 34 assets/controllers/reflex_3d_1.25_v3_draft2.json runs/r3d_perturbed "$2" 6 0.03 0.06
    fi
    exit 0
fi
if [[ "${1:-}" == "--perturbed-speed" ]]; then
    perturbed 51 runs/r3d_perturbed_16/best.json runs/r3d_perturbed_16_speed "$2" 16 0.02 0.04 --speed-weight 60
    cp runs/r3d_perturbed_16_speed/best.json assets/controllers/reflex_3d_1.25_v3_draft3.json
    exit 0
fi
if [[ "${1:-}" == "--perturbed-heel" ]]; then
    perturbed 61 assets/controllers/reflex_3d_1.25_v3_draft3.json runs/r3d_perturbed_16_heel "$2" 16 0.015 0.03 \
        --speed-weight 60 --heel-weight 100 --heel-pitch 0.1
    exit 0
fi
if [[ "${1:-}" == "--perturbed-noise" ]]; then
    perturbed 62 assets/controllers/reflex_3d_1.25_v3_draft3.json runs/r3d_perturbed_16_noise "$2" 16 0.02 0.04 \
        --speed-weight 60 --heel-weight 100 --heel-pitch 0.1 --excitation-noise 0.02
    exit 0
fi
if [[ "${1:-}" == "--perturbed-clock" ]]; then
    perturbed 64 assets/controllers/reflex_3d_1.25_v3_draft3.json runs/r3d_perturbed_8_clock "$2" 8 0.02 0.04 \
        --speed-weight 60 --heel-weight 100 --heel-pitch 0.1 --clock-weight 0.5
    exit 0
fi
if [[ "${1:-}" == "--perturbed-cadence" ]]; then
    perturbed 65 assets/controllers/reflex_3d_1.25_v3_draft3.json runs/r3d_perturbed_8_cadence "$2" 8 0.03 0.06 \
        --speed-weight 60 --heel-weight 100 --heel-pitch 0.1 --clock-weight 0.5 --cadence-weight 50
    exit 0
fi
if [[ "${1:-}" == "--v4" ]]; then
    perturbed 66 assets/controllers/reflex_3d_1.25_v3_draft3.json runs/r3d_v4 "$2" 8 0.03 0.06 \
        --speed-weight 60 --heel-weight 100 --heel-pitch 0.1 --env musclewalk/Walk3D-v4
    exit 0
fi
if [[ "${1:-}" == "--v4-heel" ]]; then
    perturbed 68 assets/controllers/reflex_3d_1.25_v4_draft.json runs/r3d_v4_heel "$2" 8 0.02 0.04 \
        --speed-weight 60 --heel-weight 100 --heel-pitch 0.1 --heel-worst-weight 200 --env musclewalk/Walk3D-v4
    exit 0
fi
if [[ "${1:-}" == "--v4-cadence" ]]; then
    case "$2" in
        1.0) init=assets/controllers/reflex_3d_1.25_v4_heel.json; seed=69 ;;
        1.05) init=runs/r3d_v4_cadence_1.0/best.json; seed=70 ;;
        1.1) init=runs/r3d_v4_cadence_1.05/best.json; seed=71 ;;
        1.145) init=runs/r3d_v4_cadence_1.1/best.json; seed=72 ;;
        *) echo "--v4-cadence STRIDE: one of 1.0 1.05 1.1 1.145, got $2" >&2; exit 2 ;;
    esac
    perturbed "$seed" "$init" "runs/r3d_v4_cadence_$2" "$3" 8 0.02 0.04 --speed-weight 60 --heel-weight 100 \
        --heel-pitch 0.1 --heel-worst-weight 200 --cadence-weight 50 --stride-time "$2" --env musclewalk/Walk3D-v4
    exit 0
fi
if [[ "${1:-}" == "--v4-shape" ]]; then
    perturbed 73 assets/controllers/reflex_3d_1.25_v4_heel.json runs/r3d_v4_shape "$2" 8 0.02 0.04 --speed-weight 60 \
        --heel-weight 100 --heel-pitch 0.1 --heel-worst-weight 200 --gait-weight 1 --cadence-weight 20 \
        --stride-time 1.145 --env musclewalk/Walk3D-v4
    exit 0
fi
if [[ "${1:-}" == "--steer" ]]; then
    prev=assets/controllers/reflex_3d_1.25_v3_steer_start.json
    stage steer    33  139   --sigma0 0.03 --frontal-sigma 0.06 "${fifteen[@]}" --popsize 24 --drift-weight 40 \
        --flat-weight 40
    cp "$prev" assets/controllers/reflex_3d_1.25_v3_draft2.json
    exit 0
fi
#     name         seed gens  assistance              CMA-ES step sizes                 starts, population
stage assist_0.5    21   12   --frontal-assist 0.5    --sigma0 0.08 --frontal-sigma 0.3  "${four[@]}" --popsize 16
stage assist_0.25   22    4   --frontal-assist 0.25   --sigma0 0.08 --frontal-sigma 0.3  "${four[@]}" --popsize 16
stage assist_0.1    23   62   --frontal-assist 0.1    --sigma0 0.08 --frontal-sigma 0.3  "${four[@]}" --popsize 16
stage assist_0.04   24   35   --frontal-assist 0.04   --sigma0 0.06 --frontal-sigma 0.2  "${four[@]}" --popsize 16
stage assist_0.015  25    3   --frontal-assist 0.015  --sigma0 0.05 --frontal-sigma 0.15 "${four[@]}" --popsize 16
stage free          26   34                           --sigma0 0.05 --frontal-sigma 0.15 "${four[@]}" --popsize 16
stage free_pop32    27   57                           --sigma0 0.08 --frontal-sigma 0.15 "${four[@]}" --popsize 32
stage robust        28   54                       --sigma0 0.05 --frontal-sigma 0.1 --episode-s 15 \
    --phases 0.0 0.125 0.25 0.375 0.5 0.625 0.75 0.875 --popsize 24
stage robust10      29   49                       --sigma0 0.04 --frontal-sigma 0.08 --episode-s 15 \
    --phases 0.0 0.1 0.2 0.3 0.4 0.5 0.6 0.7 0.8 0.9 --popsize 24
cp "$prev" assets/controllers/reflex_3d_1.25_v3_draft.json
