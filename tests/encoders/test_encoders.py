"""The common encoder interface: shapes, normalisation, artifact round trips, mismatches, learning."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from sklearn.decomposition import PCA

from musclewalk import __version__
from musclewalk.encoders import (
    AEConfig,
    AEEncoder,
    Encoder,
    EncoderMismatchError,
    PCAEncoder,
    VAEConfig,
    VAEEncoder,
    kl_to_standard_normal,
    load_encoder,
    make_encoder,
    per_sample_mse,
    reconstruction_stats,
    vae_loss,
)
from tests.encoders._helpers import ENV_ID, LAYOUT, OBS_DIM, TINY, synthetic_observations

KINDS = ["ae", "vae", "pca"]


@pytest.mark.parametrize("kind", KINDS)
def test_shapes_and_dtypes(fitted, data, kind):
    enc = fitted[kind]
    X = data["test"]
    assert (enc.input_dim, enc.latent_dim) == (OBS_DIM, 66)
    Z = enc.encode(X)
    assert Z.shape == (80, 66) and Z.dtype == np.float32
    assert enc.encode(X.astype(np.float64)).dtype == np.float32
    Xn_hat = enc.decode(Z)
    assert Xn_hat.shape == (80, OBS_DIM) and Xn_hat.dtype == np.float32
    np.testing.assert_allclose(enc.decode(Z, raw=True), enc.denormalise(Xn_hat), rtol=1e-6)
    np.testing.assert_array_equal(enc.reconstruct(X), Xn_hat)
    assert enc.encode(X[:1]).shape == (1, 66)
    with pytest.raises(ValueError, match="2-D"):
        enc.encode(X[0])
    with pytest.raises(EncoderMismatchError, match="295 columns"):
        enc.encode(X[:, :-1])


def test_normalisation_statistics(fitted, data):
    enc = fitted["ae"]
    st = enc.standardiser
    X = data["train"].astype(np.float64)
    np.testing.assert_allclose(st.mean, X.mean(0), rtol=1e-5, atol=1e-4)
    ok = ~st.constant
    np.testing.assert_allclose(st.std[ok], X.std(0)[ok], rtol=1e-5)
    assert st.constant.tolist() == [i == 5 for i in range(OBS_DIM)]
    assert st.std[5] == 1.0  # constant column: centred only
    x = data["test"][:3].copy()
    x[:, 5] += 1e-3
    np.testing.assert_allclose(enc.normalise(x)[:, 5], 1e-3, rtol=1e-3)
    Xn = enc.normalise(data["train"])
    np.testing.assert_allclose(Xn[:, ok].mean(0), 0.0, atol=1e-4)
    np.testing.assert_allclose(Xn[:, ok].std(0), 1.0, rtol=1e-3)
    np.testing.assert_allclose(enc.denormalise(Xn), data["train"], rtol=1e-4, atol=1e-3)


@pytest.mark.parametrize("kind", KINDS)
def test_save_load_round_trip(fitted, artifacts, data, kind):
    enc, path = fitted[kind], artifacts[kind]
    loaded = load_encoder(path)
    assert type(loaded) is type(enc) and loaded.config == enc.config
    assert loaded.layout == LAYOUT and loaded.env_id == ENV_ID
    X = data["test"]
    np.testing.assert_array_equal(loaded.encode(X), enc.encode(X))
    np.testing.assert_array_equal(loaded.reconstruct(X, raw=True), enc.reconstruct(X, raw=True))
    assert load_encoder(path, expected_layout=LAYOUT, expected_input_dim=OBS_DIM, kind=kind).kind == kind

    meta = json.loads((path / "artifact.json").read_text())
    assert meta["kind"] == kind and meta["input_dim"] == OBS_DIM and meta["latent_dim"] == 66
    assert meta["layout"] == LAYOUT and meta["env_id"] == ENV_ID
    assert meta["package_version"] == __version__
    assert set(meta["metrics"]) >= {"train", "val"} and meta["metrics"]["val"]["n"] == 80
    assert sorted(p.name for p in path.iterdir()) == sorted(["artifact.json", "normalisation.npz", enc.weights_file])
    assert not [p for p in path.parent.iterdir() if p.name.startswith(".")]  # no temporary leftovers
    if kind != "pca":
        assert len(meta["history"]["train_loss"]) == len(meta["history"]["val_loss"]) == 3


def test_load_wrong_kind(artifacts):
    with pytest.raises(TypeError, match="holds a 'pca' encoder, not 'ae'"):
        load_encoder(artifacts["pca"], kind="ae")
    with pytest.raises(ValueError, match="unknown encoder kind 'nope'"):
        load_encoder(artifacts["pca"], kind="nope")
    assert isinstance(load_encoder(artifacts["pca"]), PCAEncoder)
    assert isinstance(load_encoder(artifacts["vae"], kind="vae"), VAEEncoder)


def test_encoder_load_is_a_deprecated_alias(artifacts):
    """``Encoder.load`` still works as before (any kind on ``Encoder``, its own kind on a subclass), with a
    DeprecationWarning pointing to ``load_encoder``."""
    with pytest.warns(DeprecationWarning, match="load_encoder"):
        assert isinstance(Encoder.load(artifacts["pca"]), PCAEncoder)
    with pytest.warns(DeprecationWarning), pytest.raises(TypeError, match="holds a 'pca' encoder, not 'ae'"):
        AEEncoder.load(artifacts["pca"])
    with pytest.warns(DeprecationWarning):
        vae = VAEEncoder.load(artifacts["vae"], expected_layout=LAYOUT, expected_input_dim=OBS_DIM)
    assert type(vae) is VAEEncoder
    with pytest.warns(DeprecationWarning), pytest.raises(EncoderMismatchError, match="expected 300-dim"):
        Encoder.load(artifacts["vae"], expected_input_dim=300)


def test_base_does_not_import_the_registry():
    """The kinds import base; base must not import the registry that imports them (no import circle)."""
    import ast
    import inspect

    import musclewalk.encoders.base as base

    tree = ast.parse(inspect.getsource(base))
    names = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    names |= {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    assert not {m for m in names if m and m.startswith("musclewalk.encoders.") and m.split(".")[-1] in
                ("registry", "ae", "vae", "pca", "features")}


def test_mismatch_error_is_a_layout_mismatch():
    from musclewalk.envs.layout import LayoutMismatchError

    assert issubclass(EncoderMismatchError, LayoutMismatchError) and issubclass(EncoderMismatchError, ValueError)


def test_mismatched_layout_names_both_blocks(artifacts):
    other = [dict(b) for b in LAYOUT]
    other[3] = {"name": "excitation", "start": 80, "stop": 168, "units": "1"}
    with pytest.raises(EncoderMismatchError) as err:
        load_encoder(artifacts["ae"], expected_layout=other)
    msg = str(err.value)
    assert "block 3" in msg and "'activation'" in msg and "'excitation'" in msg
    shorter = LAYOUT[:-1]
    with pytest.raises(EncoderMismatchError, match="block 5.*'muscle_force'.*<no block>"):
        load_encoder(artifacts["ae"], expected_layout=shorter)
    assert isinstance(EncoderMismatchError("x"), ValueError)


def test_layout_labels_and_objects(data, tmp_path):
    from dataclasses import asdict, dataclass

    @dataclass
    class Blk:
        name: str
        start: int
        stop: int
        units: str
        labels: tuple[str, ...]

    labelled = [
        Blk(b["name"], b["start"], b["stop"], b["units"], tuple(f"e{i}" for i in range(b["stop"] - b["start"])))
        for b in LAYOUT
    ]
    enc = make_encoder("pca", {"latent_dim": 4}, layout=labelled).fit(data["train"])
    path = enc.save(tmp_path / "p")
    assert load_encoder(path, expected_layout=LAYOUT).layout[1]["labels"][:2] == ["e0", "e1"]  # no labels: ok
    swapped = [dict(asdict(b), labels=list(b.labels)) for b in labelled]
    swapped[2]["labels"][0], swapped[2]["labels"][1] = "e1", "e0"
    with pytest.raises(EncoderMismatchError, match="block 2.*labels differ at 0: artifact 'e0', expected 'e1'"):
        load_encoder(path, expected_layout=swapped)


def test_mismatched_size(artifacts):
    with pytest.raises(EncoderMismatchError, match="takes 296-dim observations, expected 300-dim"):
        load_encoder(artifacts["vae"], expected_input_dim=300)


def test_no_layout_recorded(data, tmp_path):
    enc = make_encoder("pca", TINY["pca"]).fit(data["train"])
    enc.save(tmp_path / "p")
    assert load_encoder(tmp_path / "p", expected_input_dim=OBS_DIM).layout is None
    with pytest.raises(EncoderMismatchError, match="records no observation layout"):
        load_encoder(tmp_path / "p", expected_layout=LAYOUT)


def test_layout_must_match_training_data(data):
    with pytest.raises(EncoderMismatchError, match="layout describes 296 dims but X_train has 295"):
        make_encoder("pca", layout=LAYOUT).fit(data["train"][:, :-1])
    with pytest.raises(ValueError, match="needs keys"):
        make_encoder("pca", layout=[{"name": "q", "start": 0}])


def test_save_is_atomic_and_refuses_foreign_dirs(fitted, data, tmp_path, monkeypatch):
    enc = make_encoder("pca", TINY["pca"]).fit(data["train"])
    target = tmp_path / "enc"

    def boom(directory):
        (directory / "partial").write_text("half")
        raise KeyboardInterrupt

    monkeypatch.setattr(enc, "_save_weights", boom)
    with pytest.raises(KeyboardInterrupt):
        enc.save(target)
    assert list(tmp_path.iterdir()) == []  # neither the artifact nor the temporary dir
    monkeypatch.undo()

    enc.save(target)
    assert isinstance(load_encoder(target), PCAEncoder)
    fitted["ae"].save(target)  # replacing an artifact is allowed
    np.testing.assert_array_equal(load_encoder(target).encode(data["test"]), fitted["ae"].encode(data["test"]))
    assert [p.name for p in tmp_path.iterdir()] == ["enc"]

    foreign = tmp_path / "notes"
    foreign.mkdir()
    (foreign / "keep.txt").write_text("x")
    with pytest.raises(FileExistsError):
        enc.save(foreign)
    assert (foreign / "keep.txt").exists()


def test_unfitted_errors():
    enc = make_encoder("ae")
    with pytest.raises(RuntimeError, match="not fitted"):
        enc.encode(np.zeros((2, OBS_DIM), np.float32))
    with pytest.raises(RuntimeError, match="not fitted"):
        enc.save("/nonexistent/never")


def test_fit_rejects_bad_data(data):
    X = data["train"].copy()
    X[3, 7] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        make_encoder("pca").fit(X)
    with pytest.raises(ValueError, match="undercomplete"):
        make_encoder("ae", AEConfig(latent_dim=300)).fit(data["train"])


@pytest.mark.parametrize("kind", ["ae", "vae"])
def test_deterministic_given_seed_and_global_rng_untouched(data, kind):
    cfg = TINY[kind]
    torch.manual_seed(1234)
    before = torch.rand(3)
    torch.manual_seed(1234)
    a = make_encoder(kind, cfg).fit(data["train"])
    after = torch.rand(3)
    torch.testing.assert_close(before, after)  # fit forks the RNG
    b = make_encoder(kind, cfg).fit(data["train"])
    np.testing.assert_array_equal(a.encode(data["test"]), b.encode(data["test"]))
    assert a.history == b.history
    c = make_encoder(kind, type(cfg)(epochs=3, batch_size=64, seed=1)).fit(data["train"])
    assert not np.array_equal(a.encode(data["test"]), c.encode(data["test"]))
    assert not torch.are_deterministic_algorithms_enabled()


def test_callback_and_early_stop(data):
    seen = []

    def cb(epoch, logs):
        seen.append((epoch, sorted(logs)))
        return epoch == 1

    enc = make_encoder("vae", VAEConfig(epochs=10, batch_size=64)).fit(data["train"], data["val"], callback=cb)
    assert [e for e, _ in seen] == [0, 1]
    assert seen[0][1] == sorted(
        ["train_loss", "train_recon", "train_kl", "train_mse", "val_loss", "val_recon", "val_kl", "val_mse"]
    )
    assert len(enc.history["train_loss"]) == 2


def test_restore_best_keeps_the_lowest_validation_epoch(data):
    """With validation data the fit ends on the weights of the epoch of lowest validation loss: evaluating the
    restored model on the validation set gives that epoch's loss again (and not the last epoch's)."""
    enc = make_encoder("ae", AEConfig(epochs=12, batch_size=64, lr=3e-3)).fit(data["train"], data["val"])
    val = enc.history["val_loss"]
    best = int(enc.history["best_epoch"][0])
    assert best == int(np.argmin(val))
    assert enc.metrics["val"]["mse_mean"] == pytest.approx(val[best], rel=1e-4)
    last = make_encoder("ae", AEConfig(epochs=12, batch_size=64, lr=3e-3, restore_best=False))
    last.fit(data["train"], data["val"])
    assert last.metrics["val"]["mse_mean"] == pytest.approx(last.history["val_loss"][-1], rel=1e-4)
    assert "best_epoch" not in last.history


def test_pca_matches_sklearn_on_zscored_data(fitted, data):
    enc = fitted["pca"]
    Xn_train = enc.normalise(data["train"]).astype(np.float64)
    Xn_test = enc.normalise(data["test"]).astype(np.float64)
    same = PCA(n_components=66, svd_solver="covariance_eigh").fit(Xn_train)
    np.testing.assert_allclose(enc.encode(data["test"]), same.transform(Xn_test), atol=2e-4, rtol=1e-4)
    full = PCA(n_components=66, svd_solver="full").fit(Xn_train)
    np.testing.assert_allclose(
        enc.reconstruct(data["test"]), full.inverse_transform(full.transform(Xn_test)), atol=2e-4
    )
    expected_mse = np.mean((full.inverse_transform(full.transform(Xn_train)) - Xn_train) ** 2, axis=1)
    assert enc.metrics["train"]["mse_mean"] == pytest.approx(expected_mse.mean(), rel=1e-4)


def test_pca_whiten(data):
    enc = make_encoder("pca", {"whiten": True, "latent_dim": 8}).fit(data["train"])
    sk = PCA(n_components=8, whiten=True, svd_solver="covariance_eigh").fit(enc.normalise(data["train"]).astype(float))
    Xn = enc.normalise(data["test"]).astype(float)
    np.testing.assert_allclose(enc.encode(data["test"]), sk.transform(Xn), atol=2e-4)
    np.testing.assert_allclose(enc.reconstruct(data["test"]), sk.inverse_transform(sk.transform(Xn)), atol=2e-4)


@pytest.mark.slow
def test_ae_learns_known_3d_structure():
    """40-dim linear embedding of a 3-D gaussian plus small noise: latent 3 suffices, test MSE << 1 (variance)."""
    A = np.random.default_rng(0).normal(size=(3, 40))

    def gen(n, seed):
        r = np.random.default_rng(seed)
        return (r.normal(size=(n, 3)) @ A + 0.01 * r.normal(size=(n, 40))).astype(np.float32)

    enc = make_encoder("ae", AEConfig(latent_dim=3, n_layers=3, epochs=40, batch_size=64, lr=3e-3))
    enc.fit(gen(1500, 1), gen(300, 2))
    stats = enc.evaluate(gen(500, 3))
    assert stats.mean < 0.02, stats
    assert enc.metrics["test"]["mse_mean"] == stats.mean
    assert enc.history["val_loss"][-1] < 0.1 * enc.history["val_loss"][0]


def test_kl_hand_checked():
    mu = torch.tensor([[1.0, 0.0], [0.0, 0.0]])
    logvar = torch.tensor([[0.0, float(np.log(2.0))], [0.0, 0.0]])
    # 0.5 * [(1 + 1 - 1 - 0) + (2 + 0 - 1 - ln 2)] = 1 - ln(2)/2 ; standard normal posterior -> 0
    torch.testing.assert_close(kl_to_standard_normal(mu, logvar), torch.tensor([1.0 - float(np.log(2.0)) / 2, 0.0]))
    q = torch.distributions.Normal(mu, torch.exp(0.5 * logvar))
    p = torch.distributions.Normal(torch.zeros(2), torch.ones(2))
    torch.testing.assert_close(kl_to_standard_normal(mu, logvar), torch.distributions.kl_divergence(q, p).sum(-1))


def test_vae_loss_hand_checked():
    x = torch.zeros(2, 3)
    x_hat = torch.tensor([[1.0, 2.0, 0.0], [0.0, 0.0, 0.0]])
    mu = torch.tensor([[1.0], [0.0]])
    logvar = torch.zeros(2, 1)
    loss, recon, kl = vae_loss(x, x_hat, mu, logvar, beta=2.0, recon_reduction="sum")
    # recon: 0.5 * 5 = 2.5 and 0 -> 1.25 ; kl: 0.5 and 0 -> 0.25 ; loss = 1.25 + 2 * 0.25
    assert (recon.item(), kl.item(), loss.item()) == pytest.approx((1.25, 0.25, 1.75))
    loss, recon, _ = vae_loss(x, x_hat, mu, logvar, beta=1.0, recon_reduction="mean")
    assert (recon.item(), loss.item()) == pytest.approx((5 / 6, 5 / 6 + 0.25))


def test_vae_encode_is_posterior_mean(fitted, data):
    enc = fitted["vae"]
    mu, logvar = enc.encode_distribution(data["test"])
    np.testing.assert_allclose(enc.encode(data["test"]), mu, atol=1e-6)
    assert logvar.shape == mu.shape == (80, 66)


def test_metrics(fitted, data):
    x = np.array([[0.0, 0.0], [1.0, 3.0]])
    x_hat = np.array([[1.0, 1.0], [1.0, 1.0]])
    np.testing.assert_allclose(per_sample_mse(x, x_hat), [1.0, 2.0])
    enc = fitted["pca"]
    stats = reconstruction_stats(enc, data["test"])
    errors = np.mean((enc.reconstruct(data["test"]) - enc.normalise(data["test"])) ** 2, axis=1)
    assert (stats.mean, stats.std, stats.n) == pytest.approx((errors.mean(), errors.std(), 80), rel=1e-5)
    assert "±" in str(stats)
    val = enc.metrics["val"]
    np.testing.assert_allclose(val["mse_mean"], reconstruction_stats(enc, data["val"]).mean, rtol=1e-5)


def test_pca_error_on_unseen_observations_stays_low(fitted):
    """PCA's error on the 10-D structured data is well below the variance (1 per dim), on its training data and on
    observations it has never seen (another seed of the same process)."""
    assert fitted["pca"].metrics["train"]["mse_mean"] < 0.2
    unseen = synthetic_observations(200, seed=9)
    assert unseen.shape == (200, OBS_DIM)
    assert fitted["pca"].evaluate(unseen).mean < 0.2
