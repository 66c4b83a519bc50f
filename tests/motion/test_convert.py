"""Tests for the conversion of the reference recordings to gait14dof22musc."""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest

from musclewalk.motion.convert import (
    DEFAULT_CONVERSIONS,
    GAIT14DOF22MUSC_COORDINATES,
    convert_defaults,
    imitation_data_dir,
    main,
    to_gait14dof22musc,
)
from musclewalk.motion.mot import read_mot

DATA = imitation_data_dir()
#: SHA-256 of the raw recordings as published (imitation_data/README.md names the sources and commits)
RAW_SHA256 = {
    "subject01_walk1_ik.mot": "1b58484bbee8307698dda2ac68c8ceaf50761d051dec12119188f4c358e2f42b",
    "subject_walk_armless_coordinates.mot": "a155aaf7f4dc1e87e4b0e095fbb32b6b5cc0e28acc4cef6f56df3aaf8c034e37",
}


@pytest.mark.parametrize("conv", DEFAULT_CONVERSIONS, ids=lambda c: c.target)
def test_converted_columns_and_units(conv) -> None:  # type: ignore[no-untyped-def]
    t = read_mot(DATA / conv.target)
    assert t.columns == ("time", *GAIT14DOF22MUSC_COORDINATES)
    assert t.in_degrees


@pytest.mark.parametrize("conv", DEFAULT_CONVERSIONS, ids=lambda c: c.target)
def test_knee_sign(conv) -> None:  # type: ignore[no-untyped-def]
    t = read_mot(DATA / conv.target)
    for side in "rl":
        k = t.column(f"knee_angle_{side}")
        assert -2.0 < k.max() < 2.0  # about +1 deg (treadmill) / -0.5 deg (overground): extended
        assert -75.0 < k.min() < -68.0  # about -72 deg: swing flexion is negative


def test_knee_sign_exact_values() -> None:
    over = read_mot(DATA / "subject_walk_armless_gait14dof22musc.mot").column("knee_angle_r")
    tread = read_mot(DATA / "subject01_walk1_gait14dof22musc.mot").column("knee_angle_r")
    assert over.min() == pytest.approx(-72.2, abs=0.1) and over.max() == pytest.approx(-0.5, abs=0.1)
    assert tread.min() == pytest.approx(-70.3, abs=0.1) and tread.max() == pytest.approx(1.0, abs=0.1)


def test_other_coordinates_unchanged_and_belt_speed() -> None:
    for conv in DEFAULT_CONVERSIONS:
        raw = read_mot(DATA / "raw" / conv.source)
        out = read_mot(DATA / conv.target)
        np.testing.assert_allclose(out.time, raw.time)
        for c in GAIT14DOF22MUSC_COORDINATES:
            expected = raw.column(c).copy()
            if c.startswith("knee_angle") and conv.knee_flexion_positive:
                expected = -expected
            if c == "pelvis_tx":
                expected = expected + conv.belt_speed * raw.time
            np.testing.assert_allclose(out.column(c), expected, atol=1e-8, err_msg=c)
    tread = read_mot(DATA / "subject01_walk1_gait14dof22musc.mot").column("pelvis_tx")
    raw = read_mot(DATA / "raw" / "subject01_walk1_ik.mot").column("pelvis_tx")
    assert np.ptp(raw) < 0.05 and tread[-1] - tread[0] == pytest.approx(1.13 * 3.5, abs=0.06)


def test_committed_files_are_reproducible(tmp_path: Path) -> None:
    assert convert_defaults(check=True) == []
    assert main(["--check"]) == 0


def test_raw_files_are_byte_copies() -> None:
    assert sorted(RAW_SHA256) == sorted(conv.source for conv in DEFAULT_CONVERSIONS)
    for conv in DEFAULT_CONVERSIONS:
        digest = hashlib.sha256((DATA / "raw" / conv.source).read_bytes()).hexdigest()
        assert digest == RAW_SHA256[conv.source], conv.source


def test_wrong_knee_flag_is_rejected() -> None:
    raw = read_mot(DATA / "raw" / "subject_walk_armless_coordinates.mot")
    with pytest.raises(ValueError, match="knee_flexion_positive"):
        to_gait14dof22musc(raw, knee_flexion_positive=False)
    with pytest.raises(KeyError):
        to_gait14dof22musc(raw.select(["pelvis_tx"]), knee_flexion_positive=True)
    with pytest.raises(ValueError):
        to_gait14dof22musc(raw, knee_flexion_positive=True, belt_speed=-1.0)


def test_cli_single_file(tmp_path: Path) -> None:
    out = tmp_path / "x.mot"
    assert main([str(DATA / "raw" / "subject01_walk1_ik.mot"), str(out), "--belt-speed", "1.13"]) == 0
    assert read_mot(out).columns == ("time", *GAIT14DOF22MUSC_COORDINATES)
