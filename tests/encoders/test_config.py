"""Layer-width rule, defaults and the resulting torch modules."""

from __future__ import annotations

import pytest
from torch import nn

from musclewalk.encoders import AEConfig, PCAConfig, VAEConfig, layer_widths, make_encoder


def test_layer_widths_study_default_by_hand():
    # n_i = 66 * (296/66) ** ((6 - i) / 5): 296, 219.24, 162.39, 120.29, 89.10, 66 -> rounded to nearest.
    assert layer_widths(296, 66, 6) == [296, 219, 162, 120, 89, 66]


def test_layer_widths_small_cases():
    assert layer_widths(100, 10, 3) == [100, 32, 10]  # 10 * sqrt(10) = 31.62
    assert layer_widths(40, 3, 2) == [40, 3]
    assert layer_widths(8, 8, 4) == [8, 8, 8, 8]
    with pytest.raises(ValueError):
        layer_widths(296, 66, 1)
    with pytest.raises(ValueError):
        layer_widths(0, 66, 6)


def test_study_defaults():
    ae, vae, pca = AEConfig(), VAEConfig(), PCAConfig()
    for cfg in (ae, vae):
        assert (cfg.latent_dim, cfg.n_layers, cfg.activation, cfg.lr, cfg.epochs) == (66, 6, "elu", 1e-3, 750)
        assert cfg.batch_size == 256 and cfg.seed == 0 and cfg.std_floor == 1e-6
    assert vae.beta == 1.0 and vae.recon_reduction == "sum"
    assert pca.latent_dim == 66


@pytest.mark.parametrize(
    "bad",
    [{"latent_dim": 0}, {"n_layers": 1}, {"activation": "tanh"}, {"lr": 0.0}, {"batch_size": 0}, {"std_floor": 0.0}],
)
def test_config_validation(bad):
    with pytest.raises(ValueError):
        AEConfig(**bad)


def _linear_shapes(module: nn.Module) -> list[tuple[int, int]]:
    return [(m.in_features, m.out_features) for m in module.modules() if isinstance(m, nn.Linear)]


def test_ae_modules_follow_widths():
    model = make_encoder("ae")._build(296)
    assert _linear_shapes(model["encoder"]) == [(296, 296), (296, 219), (219, 162), (162, 120), (120, 89), (89, 66)]
    assert _linear_shapes(model["decoder"]) == [(66, 89), (89, 120), (120, 162), (162, 219), (219, 296), (296, 296)]
    # an activation after every linear module but the last of each half
    assert [type(m).__name__ for m in model["encoder"]][-2:] == ["ELU", "Linear"]
    assert sum(isinstance(m, nn.ELU) for m in model["encoder"]) == 5
    assert sum(isinstance(m, nn.ELU) for m in model["decoder"]) == 5


def test_vae_modules_follow_widths():
    model = make_encoder("vae")._build(296)
    enc = model["encoder"]
    assert _linear_shapes(enc.trunk) == [(296, 296), (296, 219), (219, 162), (162, 120), (120, 89)]
    assert _linear_shapes(enc.mu) == [(89, 66)] and _linear_shapes(enc.logvar) == [(89, 66)]
    assert isinstance(enc.trunk[-1], nn.ELU)
    assert _linear_shapes(model["decoder"])[0] == (66, 89)


def test_make_encoder_config_checks():
    assert make_encoder("vae", {"beta": 0.5}).config == VAEConfig(beta=0.5)
    with pytest.raises(TypeError):
        make_encoder("ae", VAEConfig())
    with pytest.raises(ValueError, match="unknown encoder kind"):
        make_encoder("gan")
    with pytest.raises(ValueError, match=r"unknown AEConfig field\(s\) \['betta'\]"):
        make_encoder("ae", {"betta": 1.0})
