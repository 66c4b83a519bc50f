"""Torch building blocks shared by the encoders: MLPs, the z-score layer and frozen copies of networks."""

from __future__ import annotations

import copy
from collections.abc import Sequence

import numpy as np
import torch
from torch import nn

ACTIVATIONS: dict[str, type[nn.Module]] = {"elu": nn.ELU, "relu": nn.ReLU}


def mlp(dims: Sequence[int], activation: str, activate_last: bool = False) -> nn.Sequential:
    """``Linear(dims[0], dims[1]), act, ..., Linear(dims[-2], dims[-1])`` (+ act if ``activate_last``)."""
    layers: list[nn.Module] = []
    for k, (a, b) in enumerate(zip(dims[:-1], dims[1:])):
        layers.append(nn.Linear(a, b))
        if k < len(dims) - 2 or activate_last:
            layers.append(ACTIVATIONS[activation]())
    return nn.Sequential(*layers)


class Standardise(nn.Module):
    """``(x - mean) / std`` with fixed buffers; x: (n, I) raw units -> (n, I) z-scored (dimensionless)."""

    mean: torch.Tensor
    std: torch.Tensor

    def __init__(self, mean: np.ndarray, std: np.ndarray) -> None:
        super().__init__()
        self.register_buffer("mean", torch.as_tensor(np.asarray(mean, dtype=np.float32)).clone())
        self.register_buffer("std", torch.as_tensor(np.asarray(std, dtype=np.float32)).clone())

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return (x - self.mean) / self.std


class FrozenLinear(nn.Module):
    """``y = x W^T + b`` with fixed ``W`` (out, in) and ``b`` (out,), parameters with ``requires_grad=False``.

    Deliberately not an ``nn.Linear``: policy initialisers that re-initialise every ``nn.Linear`` they find
    (stable-baselines3's ``ortho_init`` walks the features extractor) then leave the trained weights alone.
    """

    def __init__(self, weight: torch.Tensor, bias: torch.Tensor | None) -> None:
        super().__init__()
        self.weight = nn.Parameter(weight.detach().clone().float(), requires_grad=False)
        self.bias = None if bias is None else nn.Parameter(bias.detach().clone().float(), requires_grad=False)

    @property
    def in_features(self) -> int:
        return int(self.weight.shape[1])

    @property
    def out_features(self) -> int:
        return int(self.weight.shape[0])

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return nn.functional.linear(x, self.weight, self.bias)

    def extra_repr(self) -> str:
        return f"in_features={self.in_features}, out_features={self.out_features}, frozen"


def _replace_linears(module: nn.Module) -> None:
    for name, child in module.named_children():
        if isinstance(child, nn.Linear):
            setattr(module, name, FrozenLinear(child.weight, child.bias))
        else:
            _replace_linears(child)


class FrozenModule(nn.Module):
    """Wraps a network that stays in eval mode whatever ``train()`` is called with."""

    def __init__(self, net: nn.Module) -> None:
        super().__init__()
        self.net = net
        self.train(False)

    def train(self, mode: bool = True) -> FrozenModule:
        """Ignores ``mode``: the wrapped network always runs in eval mode."""
        super().train(False)
        return self

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(x)


def freeze(module: nn.Module) -> FrozenModule:
    """A CPU float32 deep copy of ``module`` with every ``nn.Linear`` made a :class:`FrozenLinear`, no
    parameter requiring grad, locked in eval mode. The original is untouched."""
    net = copy.deepcopy(module).to(device="cpu", dtype=torch.float32)
    if isinstance(net, nn.Linear):
        net = FrozenLinear(net.weight, net.bias)
    else:
        _replace_linears(net)
    for p in net.parameters():
        p.requires_grad_(False)
    return FrozenModule(net)
