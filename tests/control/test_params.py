import json
import math

import numpy as np
import pytest

from musclewalk.control import params as P
from musclewalk.control.params import ReflexParams


def test_tables_have_osim_rl_sizes_and_unique_names():
    assert len(P.specs(2)) == 37 and len(P.specs(3)) == 45
    assert len(set(P.names(3))) == 45
    assert P.names(3)[:37] == P.names(2)
    with pytest.raises(ValueError, match="dimension must be 2 or 3"):
        P.specs(4)


def test_nominal_physical_values():
    v = P.physical(3, P.nominal(3))
    assert v["c0"] == pytest.approx(math.radians(75))          # 55 deg + 20 deg
    assert v["knee_sw_tgt"] == pytest.approx(math.radians(140))
    assert v["knee_tgt"] == pytest.approx(math.radians(175))
    assert v["ankle_tgt"] == pytest.approx(math.radians(80))
    assert v["c0_f"] == pytest.approx(math.radians(90))
    assert v["cv"] == pytest.approx(math.radians(2))
    assert v["HFL_3_PG"] == 2.0 and v["GLU_6_DG"] == pytest.approx(0.1) and v["SOL_1_FG"] == pytest.approx(1.2)
    x = P.nominal(2)
    x[P.names(2).index("c0")] = 0.0
    assert P.physical(2, x)["c0"] == pytest.approx(math.radians(55))


def test_bounds_contain_nominal():
    lo, hi = P.bounds(3)
    assert np.all(lo <= 1) and np.all(hi >= 1) and np.all(lo < hi)


def test_file_round_trip(tmp_path):
    x = np.linspace(0.5, 1.5, 37)
    p = ReflexParams(2, x, "musclewalk/Walk2D-v1", {"init_activation": 0.1}, 1.25, {"seed": 3})
    path = p.save(tmp_path / "p.json")
    q = ReflexParams.load(path)
    assert np.array_equal(q.multipliers, x) and q.env_kwargs == {"init_activation": 0.1} and q.target_speed == 1.25
    assert q.provenance == {"seed": 3}
    assert not list(tmp_path.glob(".*"))  # no temporary file left


@pytest.mark.parametrize("edit, match", [
    (lambda d: d.update(format="x"), "field 'format'"),
    (lambda d: d.update(dimension=4), "field 'dimension' must be 2 or 3, got 4"),
    (lambda d: d["params"].pop("c0"), r"missing \['c0'\]"),
    (lambda d: d["params"].update(bogus=1.0), r"unknown \['bogus'\]"),
    (lambda d: d["params"].update(cv="fast"), "params.cv must be a finite number, got 'fast'"),
])
def test_bad_files_name_the_field(tmp_path, edit, match):
    d = ReflexParams.nominal(2).to_dict()
    edit(d)
    f = tmp_path / "bad.json"
    f.write_text(json.dumps(d))
    with pytest.raises(ValueError, match=match) as e:
        ReflexParams.load(f)
    assert "bad.json" in str(e.value)


def test_missing_file_and_wrong_shape(tmp_path):
    with pytest.raises(FileNotFoundError, match="nope.json"):
        ReflexParams.load(tmp_path / "nope.json")
    with pytest.raises(ValueError, match="37 parameters"):
        ReflexParams(2, np.ones(45))
    with pytest.raises(ValueError, match=r"not finite: \['theta_tgt'\]"):
        ReflexParams(2, np.r_[np.nan, np.ones(36)])


def test_extend_2d_to_3d_and_back():
    p = ReflexParams(2, np.full(37, 2.0))
    x3 = P.extend(p, 3)
    assert x3.shape == (45,) and np.all(x3[:37] == 2.0) and np.all(x3[37:] == 1.0)
    assert np.all(P.extend(ReflexParams(3, x3), 2) == 2.0)
