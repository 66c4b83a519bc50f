"""``musclewalk act train`` (phase 2)."""

from __future__ import annotations

import argparse


def add_act_training_commands(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Register ``act train``."""
