"""Thread counts of the numerical libraries.

On a 2-core machine torch's default of one thread per core collides with anything else running (the env
stepping, a second process): measured here, a small AE fit ran 10x slower with 2 threads than with 1 while a
training run used the other core. musclewalk's jobs therefore run torch with one thread by default.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator


@contextlib.contextmanager
def torch_threads(n: int) -> Iterator[None]:
    """Run with ``torch.set_num_threads(n)`` (n > 0; 0 leaves torch alone), restoring the old count after."""
    import torch

    old = torch.get_num_threads()
    if n > 0:
        torch.set_num_threads(n)
    try:
        yield
    finally:
        torch.set_num_threads(old)
