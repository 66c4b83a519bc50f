import json
import math

import numpy as np
import pytest

from musclewalk.control import params as P
from musclewalk.control.params import ReflexParams


def test_tables_have_osim_rl_sizes_and_unique_names():
    assert len(P.specs(2)) == 37 and len(P.specs(3)) == 47  # osim-rl's 37 / 45, and musclewalk's 2 steering
    assert len(set(P.names(3))) == 47
    assert P.names(3)[:37] == P.names(2) and P.names(3)[45:] == ("ch_f", "cy_f")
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
    assert x3.shape == (47,) and np.all(x3[:37] == 2.0) and np.all(x3[37:45] == 1.0) and np.all(x3[45:] == 0.0)
    assert np.all(P.extend(ReflexParams(3, x3), 2) == 2.0)


def test_version_1_3d_file_loads_with_steering_off_and_version_2_needs_it(tmp_path):
    x = P.nominal(3)
    x[:45] = 1.5
    raw = ReflexParams(3, x, "musclewalk/Walk3D-v3").to_dict()
    assert raw["version"] == 2 and set(raw["params"]) >= {"ch_f", "cy_f"}
    v1 = {**raw, "version": 1, "params": {k: v for k, v in raw["params"].items() if k not in ("ch_f", "cy_f")}}
    p1 = ReflexParams.from_dict(v1)
    assert p1.values["ch_f"] == 0.0 and p1.values["cy_f"] == 0.0 and np.all(p1.multipliers[:45] == 1.5)
    with pytest.raises(ValueError, match=r"missing \['ch_f', 'cy_f'\]"):
        ReflexParams.from_dict({**v1, "version": 2}, "f.json")
    with pytest.raises(ValueError, match="f.json: field 'version' must be one of"):
        ReflexParams.from_dict({**raw, "version": 3}, "f.json")


def test_steering_nominal_is_off_and_bounds_allow_both_signs():
    sp = {s.name: s for s in P.STEERING}
    assert [s.nominal for s in P.STEERING] == [0.0, 0.0]
    assert sp["cy_f"].bounds[0] < 0 < sp["cy_f"].bounds[1] and sp["cy_f"].unit == "1/s"
    lo, hi = P.bounds(3)
    assert np.all(lo <= P.nominal(3)) and np.all(P.nominal(3) <= hi)
