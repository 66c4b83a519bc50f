import json

import numpy as np

from musclewalk.control.params import ReflexParams
from musclewalk.control.policy import Policy
from musclewalk.control.reflex import ReflexController
from musclewalk.datasets import policies
from musclewalk.datasets.collect import DATASET_FILE, CollectConfig, collect, load_dataset, make_policy


def test_policy_is_re_exported_from_its_old_place():
    assert policies.Policy is Policy


def test_see_collect_with_a_reflex_policy(tmp_path):
    f = ReflexParams.nominal(2, env_kwargs={"init_activation": 0.1}).save(tmp_path / "reflex.json")
    cfg = CollectConfig(policy=f"reflex:{f}", episodes=2, max_episode_steps=15, episodes_per_shard=1,
                        progress=False, reset_noise_scale=0.0)
    pol = make_policy(cfg)
    assert isinstance(pol, ReflexController) and pol.env_id == "musclewalk/Walk2D-v2"
    assert pol.env_kwargs == {"init": "reference", "init_activation": 0.1, "reset_noise_scale": 0.0}
    collect(cfg, tmp_path / "ds")
    ds = load_dataset(tmp_path / "ds")
    meta = json.loads((tmp_path / "ds" / DATASET_FILE).read_text())
    assert meta["env"]["id"] == "musclewalk/Walk2D-v2" and meta["policy"]["kind"] == "reflex"
    assert meta["policy"]["dimension"] == 2 and len(meta["policy"]["params"]) == 37
    # the model starts at activation 0.1 (the reflexes' force feedback needs it) and the controller acted
    act = ds.layout["muscle_activation"].slice
    first = ds.observations[ds.step == 0]
    assert np.allclose(first[:, act], 0.1, atol=1e-6)
    assert ds.observations.shape[0] == 2 * 16
