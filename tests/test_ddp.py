"""Scale-out: the cGAN trains under torchrun with 2 CPU processes (gloo) and the ranks stay in sync."""

import json
import os
import subprocess
import sys

import pytest
import yaml
from synthesis_fixtures import make_dataset, tiny_profile

from streetlib.profile import profile_to_dict
from streetlib.train import load_checkpoint, train_autoencoder


@pytest.mark.slow
def test_two_process_cgan_stays_in_sync(tmp_path):
    data = make_dataset(tmp_path / "data", n_train=8, n_test=2)
    profile = tiny_profile(data, tmp_path / "run", ae_steps=2, cgan_steps=3)
    train_autoencoder(profile, progress=False)
    config = tmp_path / "profile.yaml"
    config.write_text(yaml.safe_dump(profile_to_dict(profile)))
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    command = [sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc_per_node", "2",
               "-m", "streetlib.cli", "train", "cgan", "--profile", str(config), "--quiet"]
    proc = subprocess.run(command, env=env, capture_output=True, text=True, timeout=240)
    # the failing rank's own error comes first; torchrun's summary of it last
    assert proc.returncode == 0, proc.stderr if len(proc.stderr) < 8000 else proc.stderr[:4000] + "\n...\n" + proc.stderr[-4000:]
    report = json.loads((tmp_path / "run" / "cgan" / "ddp_sync.json").read_text())
    assert report["world_size"] == 2
    # the ranks' own fingerprints (per-parameter sums), compared here rather than trusting the verdict
    first, second = report["ranks"]
    assert set(first) == set(second) >= {"generator", "discriminator"}
    for name in first:
        assert len(first[name]) == len(second[name]) > 0
        assert first[name] == pytest.approx(second[name], rel=1e-9, abs=1e-9), name
    assert report["in_sync"]
    payload = load_checkpoint(tmp_path / "run" / "cgan" / "last.pt", kind="cgan")
    assert payload["step"] == 3 and payload["world_size"] == 2
