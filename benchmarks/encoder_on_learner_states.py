"""Phase-1 encoders measured on the states a cloned learner visits, not only on their own test split (issue 13).

A PPO run with ``--demonstrations`` saves its DAgger aggregate in ``RUN/demonstrations.npz``: round 0 is the
demonstrator's own episodes, rounds 1.. the states the cloned policy reached (with its exploration noise) and the
demonstrator labelled. An encoder fitted on the walker's clean episodes alone has never seen those states; if it
maps them far off its code manifold, the policy that reads its code cannot act there. This script prints, per
encoder artifact, the reconstruction MSE (z-scored units, the encoder's own normalisation, mean over rows) on

- ``demonstrator``: round 0 of the aggregate;
- ``learner``: rounds 1 and later (the learner's states);

next to the encoder's own test MSE (its artifact's ``metrics.test``), and the ratio learner / test.

    python benchmarks/encoder_on_learner_states.py RUN/demonstrations.npz ENCODER_DIR [ENCODER_DIR ...]

The aggregate's observations may carry trailing entries the encoders leave unencoded (the phase block); only the
first ``input_dim`` columns are encoded.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from musclewalk.encoders.registry import load_encoder
from musclewalk.training.demonstrations import Demonstrations


def learner_rows(demos: Demonstrations) -> tuple[np.ndarray, np.ndarray]:
    """Boolean masks (n,) of the demonstrator's rows (round 0) and the learner's (rounds >= 1)."""
    row_round = np.repeat(demos.rounds, demos.episode_lengths)
    return row_round == 0, row_round >= 1


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("demonstrations", help="a run's demonstrations.npz (its DAgger aggregate)")
    ap.add_argument("encoders", nargs="+", help="encoder artifact directories")
    a = ap.parse_args()
    demos = Demonstrations.load(a.demonstrations)
    demo_rows, learner = learner_rows(demos)
    print(f"{a.demonstrations}: {int(demo_rows.sum())} demonstrator rows, {int(learner.sum())} learner rows "
          f"(rounds 1-{demos.last_round})")
    print("| encoder | kind | own test MSE | demonstrator MSE | learner MSE | learner / test |")
    print("|---|---|---|---|---|---|")
    for d in a.encoders:
        enc = load_encoder(d)
        x = demos.observations[:, :enc.input_dim]
        t = float(enc.metrics.get("test", {}).get("mse_mean", float("nan")))
        dm = float(enc.reconstruction_errors(x[demo_rows]).mean())
        lm = float(enc.reconstruction_errors(x[learner]).mean())
        print(f"| {Path(d).name} | {enc.kind} | {t:.4f} | {dm:.4f} | {lm:.4f} | {lm / t:.1f} |")


if __name__ == "__main__":
    main()
