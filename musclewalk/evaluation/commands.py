"""``musclewalk act evaluate``, ``musclewalk act render`` and ``musclewalk compare``."""

from __future__ import annotations

import argparse


def add_act_evaluation_commands(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Register ``act evaluate`` and ``act render``."""


def add_compare_command(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Register the top-level ``compare``."""
