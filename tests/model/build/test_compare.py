"""mjcf_differences: every line the same, except muscle curves whose forces agree within the tolerance."""

import re

import numpy as np
import pytest

from musclewalk.model.assets import MODELS
from musclewalk.model.build.compare import mjcf_differences, muscle_force_grid

XML = MODELS["gait14dof22musc_planar"][0].read_text()


def _scale_force(line: str, factor: float) -> str:
    """Scale a muscle actuator's force (gainprm[2] and biasprm[2]) by factor: the whole curve scales."""
    def scale(m: re.Match) -> str:
        vals = m.group(2).split()
        vals[2] = repr(float(vals[2]) * factor)
        return f'{m.group(1)}="{" ".join(vals)}"'
    return re.sub(r'(gainprm|biasprm)="([^"]*)"', scale, line)


def _edit(line_pred, edit) -> tuple[str, int]:
    lines = XML.splitlines()
    n = next(i for i, line in enumerate(lines) if line_pred(line))
    lines[n] = edit(lines[n])
    return "\n".join(lines) + "\n", n + 1


def _is_soleus(line: str) -> bool:
    return '<general name="soleus_r"' in line


def test_identical_texts_have_no_differences():
    assert mjcf_differences(XML, XML) == []


def test_a_force_scaled_within_the_tolerance_passes_and_beyond_it_is_named():
    """Scaling F0 by k scales the whole curve: the difference is (k - 1) max|F| over the grid."""
    line = next(s for s in XML.splitlines() if _is_soleus(s))
    attrs = dict(re.findall(r'(\w+)="([^"]*)"', line))
    gain, bias, lr = (np.array(attrs[k].split(), dtype=float) for k in ("gainprm", "biasprm", "lengthrange"))
    peak = np.abs(muscle_force_grid(gain, bias, lr)).max() / gain[2]  # about 2.2: passive force and fvmax 1.4
    assert 1.0 < peak < 3.0
    small, _ = _edit(_is_soleus, lambda s: _scale_force(s, 1.002))  # 0.2 % x peak < 1 %
    assert mjcf_differences(XML, small, force_tol=0.01) == []
    big, n = _edit(_is_soleus, lambda s: _scale_force(s, 1.02))
    problems = mjcf_differences(XML, big, force_tol=0.01)
    assert problems == [f"line {n}: actuator soleus_r: force differs by {2 * peak:.2f} % of max isometric force "
                        "(tolerance 1.00 %)"]


def test_any_other_difference_is_named_with_its_line():
    other, n = _edit(_is_soleus, lambda s: s.replace('ctrlrange="0 1"', 'ctrlrange="0 0.9"'))
    problems = mjcf_differences(XML, other)
    assert len(problems) == 1 and problems[0].startswith(f"line {n}: ")
    mass, n = _edit(lambda s: "<inertial" in s and 'mass="' in s, lambda s: re.sub(r'mass="[^"]*"', 'mass="1"', s))
    assert [p.split(":")[0] for p in mjcf_differences(XML, mass)] == [f"line {n}"]
    assert mjcf_differences(XML, XML + "<!-- -->\n") == [f"line count {XML.count(chr(10))} != {XML.count(chr(10)) + 1}"]


def test_force_grid_is_mujocos_muscle_at_full_activation():
    """Hand check at the optimal length, v = 0: gain = -F0 (FL = FV = 1) and bias = 0 (no passive force there)."""
    # range (0.5, 1.5) on lengthrange (0.2, 0.4): L0 = 0.2 m, so len 0.3 m is L = 0.5 + 0.1 / 0.2 = 1.
    gain = np.array([0.5, 1.5, 1000.0, 1.0, 0.5, 1.6, 1.5, 1.3, 1.2])
    bias = gain.copy()
    grid = muscle_force_grid(gain, bias, np.array([0.2, 0.4]), n_lengths=3, velocities=np.array([0.0]))
    assert grid[1, 0] == pytest.approx(-1000.0, rel=1e-9)
    assert grid[0, 0] > grid[1, 0]  # L = 0.5 = lmin: no active force, and no passive force below L = 1
    assert grid[0, 0] == pytest.approx(0.0, abs=1e-9)
