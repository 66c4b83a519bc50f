"""``musclewalk see ...`` commands (phase 1)."""

from __future__ import annotations

import argparse


def add_see_commands(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Register ``see collect``, ``see fit`` and ``see report``."""
