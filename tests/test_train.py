"""Training: the paper's losses, a short run that learns, frozen encoder, exact resume, checkpoint errors."""

import dataclasses
import hashlib
import json
import os
import platform
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch
from synthesis_fixtures import make_dataset, tiny_profile

from streetlib.errors import StreetlibError
from streetlib.train import (
    export_model,
    load_checkpoint,
    lsgan_discriminator_loss,
    lsgan_generator_loss,
    read_losses,
    save_checkpoint,
    train_autoencoder,
    train_cgan,
)


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    return make_dataset(tmp_path_factory.mktemp("tiny") / "data")


def test_least_squares_losses_by_hand():
    d_real = torch.tensor([[1.0, 0.5], [0.0, 2.0]])
    d_fake = torch.tensor([[0.0, 1.0], [-1.0, 0.5]])
    # L_D = 1/2 mean((d_real - 1)^2) + 1/2 mean(d_fake^2)
    #     = 1/2 * (0 + 0.25 + 1 + 1) / 4 + 1/2 * (0 + 1 + 1 + 0.25) / 4 = 0.28125 + 0.28125
    assert lsgan_discriminator_loss(d_real, d_fake).item() == pytest.approx(0.5625)
    # L_G = mean((d_fake - 1)^2) = (1 + 0 + 4 + 0.25) / 4
    assert lsgan_generator_loss(d_fake).item() == pytest.approx(1.3125)
    assert lsgan_discriminator_loss(torch.ones(3), torch.zeros(3)).item() == 0.0  # a perfect D
    assert lsgan_generator_loss(torch.ones(3)).item() == 0.0  # a fooled D


@pytest.fixture(scope="module")
def trained(data, tmp_path_factory):
    """Autoencoder 40 steps, cGAN 40 steps on the tiny dataset."""
    run = tmp_path_factory.mktemp("run")
    profile = tiny_profile(data, run, ae_steps=40, cgan_steps=40)
    profile = profile.replace(train_cgan=dataclasses.replace(profile.train_cgan, sample_every=40))
    ae = train_autoencoder(profile, progress=False)
    gan = train_cgan(profile, progress=False)
    return profile, ae, gan


def test_short_run_learns_and_writes_the_documented_layout(trained):
    profile, ae, gan = trained
    run = ae.directory.parent
    for name in ("autoencoder/best.pt", "autoencoder/last.pt", "autoencoder/losses.csv", "autoencoder/config.yaml",
                 "cgan/last.pt", "cgan/losses.csv", "cgan/config.yaml", "cgan/samples/step_000040.png"):
        assert (run / name).is_file(), name
    losses = read_losses(ae.directory)
    l2 = losses["l2"].dropna()
    assert len(l2) == 40 and l2.iloc[-5:].mean() < 0.5 * l2.iloc[:5].mean()
    assert losses["heldout_l2"].notna().sum() >= 10  # every 3 steps + the end
    gan_losses = read_losses(gan.losses)
    assert list(gan_losses["step"]) == list(range(1, 41))
    first, last = gan_losses.iloc[:5].mean(), gan_losses.iloc[-5:].mean()
    # D learns to tell real from fake (L_D falls from about 0.5 for an untrained D)
    assert last["loss_d"] < first["loss_d"]
    assert last["d_real"] > last["d_fake"]


def test_trained_generator_fools_the_final_discriminator_better_than_its_start(trained):
    """L_G logged during training is against a moving D; against the final D, the trained G must do
    better than the G it started from."""
    from streetlib.nn import define_discriminator, define_generator
    from streetlib.train import heldout_batch, load_encoder, seed_everything

    profile, _, gan = trained
    models = load_checkpoint(gan.last)["models"]
    size, channels = profile.tile_size_px, profile.autoencoder.feature_channels
    seed_everything(profile.seed)  # training builds G first after seeding: the same initial weights
    start = define_generator(channels, profile.generator, size)
    final = define_generator(channels, profile.generator, size)
    final.load_state_dict(models["generator"])
    d = define_discriminator(channels, profile.discriminator, size)
    d.load_state_dict(models["discriminator"])
    encoder, _ = load_encoder(gan.last)
    batch = heldout_batch(profile, profile.data, "train")
    losses = []
    with torch.no_grad():
        features = encoder(batch["condition"])
        for g in (start, final):
            torch.manual_seed(0)  # same dropout masks for both
            fake = g.train()(features)
            scores = d.train()(torch.cat([batch["target"], fake]), torch.cat([features, features]))
            losses.append(lsgan_generator_loss(scores.chunk(2)[1]).item())
    assert losses[1] < losses[0]


def test_encoder_is_frozen_during_cgan_training(trained):
    _, ae, gan = trained
    before = load_checkpoint(ae.best, kind="autoencoder")["models"]["autoencoder"]
    after = load_checkpoint(gan.last, kind="cgan")["models"]["encoder"]
    assert after  # weights and BatchNorm statistics alike
    for key, value in after.items():
        assert torch.equal(value, before[f"encoder.{key}"]), key


def _states(path):
    payload = load_checkpoint(path)
    return payload["models"], payload["optimizers"]


def _assert_same(a, b):
    if isinstance(a, dict):
        assert a.keys() == b.keys()
        for key in a:
            _assert_same(a[key], b[key])
    elif isinstance(a, torch.Tensor):
        assert torch.equal(a, b)
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b)
        for x, y in zip(a, b):
            _assert_same(x, y)
    else:
        assert a == b


def _with_average(profile, decay):
    return profile.replace(train_cgan=dataclasses.replace(profile.train_cgan, ema_decay=decay))


def test_resume_before_the_first_checkpoint_starts_the_run_from_step_0(data, tmp_path):
    # a run killed before it wrote last.pt: the same command with --resume finishes it
    resumed, straight = (tiny_profile(data, tmp_path / name, ae_steps=4, cgan_steps=3) for name in ("resumed", "straight"))
    for profile in (resumed, straight):
        train_autoencoder(profile, progress=False)
    with pytest.warns(UserWarning, match=r"cgan/last\.pt does not exist yet .*starting from step 0"):
        train_cgan(resumed, resume=True, progress=False)
    train_cgan(straight, progress=False)
    _assert_same(_states(tmp_path / "resumed" / "cgan" / "last.pt"), _states(tmp_path / "straight" / "cgan" / "last.pt"))


def test_resume_is_exact(data, tmp_path):
    # with the moving average of G on, so that it must resume exactly too
    straight = _with_average(tiny_profile(data, tmp_path / "straight", ae_steps=20, cgan_steps=10), 0.8)
    train_autoencoder(straight, progress=False)
    train_cgan(straight, progress=False)
    split = _with_average(tiny_profile(data, tmp_path / "split", ae_steps=20, cgan_steps=10), 0.8)
    train_autoencoder(split, steps=10, progress=False)
    train_autoencoder(split, resume=True, progress=False)
    train_cgan(split, steps=5, progress=False)
    train_cgan(split, resume=True, progress=False)
    for phase in ("autoencoder", "cgan"):
        a, b = _states(tmp_path / "straight" / phase / "last.pt"), _states(tmp_path / "split" / phase / "last.pt")
        _assert_same(a, b)
    steps = read_losses(tmp_path / "split" / "cgan")["step"].tolist()
    assert steps == list(range(1, 11))  # one row per step across the resume


def test_validation_during_training_keeps_the_best_and_changes_nothing_else(data, tmp_path):
    from streetlib.synthesize import load_synthesizer

    plain = tiny_profile(data, tmp_path / "plain", ae_steps=6, cgan_steps=6)
    train_autoencoder(plain, progress=False)
    train_cgan(plain, progress=False)
    validated = tiny_profile(data, tmp_path / "validated", ae_steps=6, cgan_steps=6)
    validated = validated.replace(
        train_cgan=dataclasses.replace(validated.train_cgan, validate_every=3, snapshot_every=2),
        loader=dataclasses.replace(validated.loader, validation_tiles=3),
    )
    train_autoencoder(validated, progress=False)
    gan = train_cgan(validated, progress=False)
    # scoring draws its own dropout masks and seeds: the training RNGs and so the weights are untouched
    _assert_same(load_checkpoint(tmp_path / "plain" / "cgan" / "last.pt")["models"],
                 load_checkpoint(gan.last)["models"])
    snapshots = sorted(p.name for p in (gan.directory / "snapshots").glob("*.pt"))
    assert snapshots == ["step_000002.pt", "step_000004.pt", "step_000006.pt"]
    table = read_losses(gan.directory / "validation.csv")
    assert table["step"].tolist() == [3, 6] and table["score"].notna().all()
    assert {"area_balanced_score", "junction_free_share"} <= set(table.columns)  # each area weighs the same
    # a snapshot of a validated step keeps its scores, one of another step none
    assert load_checkpoint(gan.directory / "snapshots" / "step_000006.pt")["extra"]["validation"]["score"] == \
        pytest.approx(float(table.loc[table["step"] == 6, "score"].iloc[0]), rel=1e-5)
    assert "validation" not in load_checkpoint(gan.directory / "snapshots" / "step_000004.pt")["extra"]
    best = load_checkpoint(gan.directory / "best.pt", kind="cgan")
    assert best["step"] in (3, 6) and best["extra"]["validation"]["score"] == pytest.approx(table["score"].min(), rel=1e-5)
    assert load_synthesizer(gan.directory / "best.pt").sample(
        torch.zeros(validated.encoding.channels, 32, 32), n=1).shape == (1, 32, 32)
    # the learning curve is drawn from these tables, the best and the kept step marked
    from streetlib.plot import plot_learning_curve

    kept = 3 if best["step"] == 6 else 6
    fig = plot_learning_curve(table, read_losses(gan.directory), chosen_step=kept)
    legend = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert f"best: step {best['step']}" in legend and f"shipped: step {kept}" in legend
    # runs continued from one state: one curve per run, the state drawn where it was
    from streetlib.plot import plot_validation_curves

    fig = plot_validation_curves({"a": table, "b": table.iloc[1:]}, start=(3, 0.5, 2.0), real_junctions=4.0)
    legend = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert legend == ["a", "b", "start: step 3"]
    assert [len(line.get_xdata()) for line in fig.axes[1].get_lines()][:2] == [2, 1]


def test_synthesis_uses_the_moving_average_of_g_when_trained_with_one(data, tmp_path):
    from streetlib.synthesize import load_synthesizer

    profile = _with_average(tiny_profile(data, tmp_path / "run", ae_steps=6, cgan_steps=8), 0.5)
    train_autoencoder(profile, progress=False)
    gan = train_cgan(profile, progress=False)
    payload = load_checkpoint(gan.last)
    assert payload["extra"]["ema_updates"] == 8
    models = payload["models"]
    averaged, last = models["generator_ema"], models["generator"]
    assert averaged.keys() == last.keys()
    assert any(not torch.equal(averaged[k], last[k]) for k in last if last[k].is_floating_point())

    cond = torch.rand(profile.encoding.channels, profile.tile_size_px, profile.tile_size_px)
    default, plain = load_synthesizer(gan.last), load_synthesizer(gan.last, average=False)
    for name, param in default.generator.state_dict().items():
        assert torch.equal(param, averaged[name]), name
    for name, param in plain.generator.state_dict().items():
        assert torch.equal(param, last[name]), name
    # and it draws with them: G's raw output, not a raster a barely trained G rounds to one grey
    assert (default.generate(cond, n=1, dropout=0) - plain.generate(cond, n=1, dropout=0)).abs().max() > 1e-6


def test_moving_average_decay_is_validated(data, tmp_path):
    with pytest.raises(StreetlibError, match="ema_decay must be in"):
        _with_average(tiny_profile(data, tmp_path), 1.0)


def test_bad_checkpoints_fail_with_one_line(trained, tmp_path):
    profile, ae, gan = trained
    truncated = tmp_path / "truncated.pt"
    truncated.write_bytes(gan.last.read_bytes()[:2000])
    junk = tmp_path / "junk.pt"
    junk.write_bytes(b"not a checkpoint at all")
    for path in (truncated, junk):
        with pytest.raises(StreetlibError, match="unreadable") as info:
            load_checkpoint(path)
        assert "\n" not in str(info.value)
    with pytest.raises(StreetlibError, match="not found"):
        load_checkpoint(tmp_path / "missing.pt")
    with pytest.raises(StreetlibError, match="autoencoder checkpoint, expected a cgan"):
        load_checkpoint(ae.last, kind="cgan")
    # resuming with another architecture
    other = profile.replace(generator=dataclasses.replace(profile.generator, width=16))
    with pytest.raises(StreetlibError, match="different architecture .*generator.width") as info:
        train_cgan(other, resume=True, progress=False)
    assert "\n" not in str(info.value)
    # which land counts as unknown changes no band: a model may be taught it by resuming
    from streetlib.profile import architecture

    onehot = dataclasses.replace(profile.encoding, landuse="onehot")
    assert architecture(profile.replace(encoding=dataclasses.replace(onehot, unmapped_below=0.3))) == \
        architecture(profile.replace(encoding=onehot))
    assert architecture(profile.replace(encoding=onehot)) != architecture(profile)


def test_a_state_dict_of_another_architecture_fails_clearly(trained):
    from streetlib.nn import define_generator
    from streetlib.train import load_weights

    profile, _, gan = trained
    state = load_checkpoint(gan.last)["models"]["generator"]
    other = define_generator(4, dataclasses.replace(profile.generator, width=16), profile.tile_size_px)
    with pytest.raises(StreetlibError, match="do not fit this architecture"):
        load_weights(other, state, path=gan.last, name="generator")


def test_sigterm_checkpoints_and_stops(data, tmp_path):
    profile = tiny_profile(data, tmp_path / "run", ae_steps=100000)
    import yaml

    from streetlib.profile import profile_to_dict

    config = tmp_path / "profile.yaml"
    config.write_text(yaml.safe_dump(profile_to_dict(profile)))
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "streetlib.cli", "train", "autoencoder", "--profile", str(config), "--quiet"],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
    )
    csv = tmp_path / "run" / "autoencoder" / "losses.csv"
    deadline = time.time() + 60
    while time.time() < deadline and (not csv.exists() or len(csv.read_text().splitlines()) < 4):
        time.sleep(0.2)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err.decode()[-500:]
    payload = load_checkpoint(tmp_path / "run" / "autoencoder" / "last.pt")
    assert payload["step"] >= 3
    rows = read_losses(csv)["step"].max()
    assert payload["step"] == rows  # the checkpoint holds the last logged step


def test_export_keeps_what_sampling_needs_in_half_precision(trained, tmp_path, monkeypatch):
    import streetlib.models as models
    from streetlib.synthesize import load_synthesizer

    profile, _, gan = trained
    recipe = tmp_path / "recipe.yaml"
    recipe.write_text("name: tiny\n")
    out = export_model(gan.last, tmp_path / "models" / "tiny.pt", recipe=recipe, notes={"machine": "test"})
    shipped = torch.load(out, weights_only=True)
    assert set(shipped["models"]) == {"encoder", "generator"}
    assert all(v.dtype == torch.float16 for v in shipped["models"]["generator"].values() if v.is_floating_point())
    assert shipped["extra"]["recipe_sha256"] == hashlib.sha256(b"name: tiny\n").hexdigest()
    assert shipped["extra"]["source_step"] == 40 and shipped["extra"]["machine"] == "test"
    assert platform.release() not in json.dumps(shipped["extra"])  # the exporting machine's kernel stays private
    assert out.stat().st_size < gan.last.stat().st_size / 2
    # a name in streetlib/models resolves like a path; fp16 weights draw what the fp32 ones draw
    monkeypatch.setattr(models, "MODELS_DIR", out.parent)
    assert models.available() == ["tiny"]
    cond = torch.rand(profile.encoding.channels, 32, 32, generator=torch.Generator().manual_seed(0))
    full, half = load_synthesizer(gan.last), load_synthesizer("tiny")
    torch.testing.assert_close(half.generate(cond, n=2, seed=1), full.generate(cond, n=2, seed=1), rtol=0, atol=2e-2)
    with pytest.raises(StreetlibError, match="no shipped model named 'nope'"):
        load_synthesizer("nope")


def test_export_of_a_snapshot_keeps_its_validation_row(trained, tmp_path):
    import shutil

    _, _, gan = trained
    run = tmp_path / "run" / "cgan"
    (run / "snapshots").mkdir(parents=True)
    snapshot = run / "snapshots" / "step_000040.pt"
    shutil.copy(gan.last, snapshot)
    (run / "validation.csv").write_text("step,seconds,score,explained_share\n20,1.0,0.9,\n40,2.0,0.5,0.96\n")
    shipped = torch.load(export_model(snapshot, tmp_path / "tiny.pt"), weights_only=True)
    assert shipped["extra"]["validation"] == {"step": 40.0, "seconds": 2.0, "score": 0.5, "explained_share": 0.96}


def test_the_export_command_writes_what_the_function_writes(trained, tmp_path):
    # streetlib export as a user types it, against export_model called directly
    _, _, gan = trained
    recipe = tmp_path / "recipe.yaml"
    recipe.write_text("name: tiny\n")
    done = subprocess.run([str(Path(sys.executable).parent / "streetlib"), "export", str(gan.last), "--out",
                           str(tmp_path / "cli.pt"), "--recipe", str(recipe), "--machine", "test"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    cli = torch.load(tmp_path / "cli.pt", weights_only=True)
    direct = torch.load(export_model(gan.last, tmp_path / "direct.pt", recipe=recipe, notes={"machine": "test"}),
                        weights_only=True)
    assert cli["extra"]["machine"] == "test" and cli["extra"]["recipe_sha256"] == direct["extra"]["recipe_sha256"]
    for net in ("encoder", "generator"):
        assert all(torch.equal(cli["models"][net][k], direct["models"][net][k]) for k in direct["models"][net])


def _snapshots_of_one_run(gan, directory, shifts):
    """Copies of the run's last checkpoint at successive steps, G (as export reads it) moved by each shift."""
    payload = load_checkpoint(gan.last)
    key = "generator_ema" if "generator_ema" in payload["models"] else "generator"
    paths = []
    for i, shift in enumerate(shifts):
        moved = {k: v + shift if v.is_floating_point() else v for k, v in payload["models"][key].items()}
        path = directory / f"step_{41 + i:06d}.pt"
        save_checkpoint(path, {**payload, "step": 41 + i, "models": {**payload["models"], key: moved}})
        paths.append(path)
    return payload["models"][key], paths


def test_an_averaged_export_ships_the_mean_of_the_snapshots_g(trained, tmp_path):
    from streetlib.synthesize import load_synthesizer

    profile, _, gan = trained
    weights, paths = _snapshots_of_one_run(gan, tmp_path, (0.0, 0.5, 1.0))
    shipped = torch.load(export_model(paths[::-1], tmp_path / "mean.pt"), weights_only=True)
    for name, tensor in weights.items():
        if tensor.is_floating_point():
            torch.testing.assert_close(shipped["models"]["generator"][name].float(), tensor + 0.5, atol=2e-3, rtol=1e-3)
    assert shipped["extra"]["averaged_steps"] == [41, 42, 43] and shipped["step"] == 43
    assert shipped["extra"]["validation"] == {}  # no snapshot's score stands for the mean
    cond = torch.rand(profile.encoding.channels, 32, 32, generator=torch.Generator().manual_seed(0))
    assert load_synthesizer(tmp_path / "mean.pt").generate(cond, n=1, seed=0).shape[-2:] == (32, 32)


def test_averaging_refuses_snapshots_of_two_runs_and_one_snapshot(trained, tmp_path):
    _, _, gan = trained
    _, paths = _snapshots_of_one_run(gan, tmp_path, (0.0, 0.5))
    other = load_checkpoint(paths[1])
    save_checkpoint(paths[1], {**other, "config": {**other["config"], "name": "another_run"}})
    with pytest.raises(StreetlibError, match="one run only"):
        export_model(paths, tmp_path / "mean.pt")
    with pytest.raises(StreetlibError, match="at least two snapshots"):
        export_model(paths[:1], tmp_path / "mean.pt")
    assert not (tmp_path / "mean.pt").exists()
    done = subprocess.run([str(Path(sys.executable).parent / "streetlib"), "export", str(paths[0]), str(gan.last),
                           "--out", str(tmp_path / "cli.pt")], capture_output=True, text=True, timeout=120)
    assert done.returncode != 0 and "--average" in done.stderr and "Traceback" not in done.stderr


@pytest.mark.parametrize("optimizer", [False, True])
def test_a_committed_resume_state_continues_the_run(trained, tmp_path, optimizer):
    from streetlib.train import export_resume_state

    profile, _, gan = trained
    state = export_resume_state(gan.last, tmp_path / "resume.pt", optimizer=optimizer)
    assert state.stat().st_size < gan.last.stat().st_size
    payload = torch.load(state, weights_only=True)
    assert payload["step"] == 40 and set(payload["models"]) == {"encoder", "generator", "discriminator"}
    assert all(v.dtype == torch.float16 for v in payload["models"]["generator"].values() if v.is_floating_point())
    run = tmp_path / "next_session"
    (run / "cgan").mkdir(parents=True)
    state.rename(run / "cgan" / "last.pt")
    more = profile.replace(run=str(run), train_cgan=dataclasses.replace(profile.train_cgan, steps=44))
    if optimizer:
        result = train_cgan(more, resume=True, progress=False)
    else:
        with pytest.warns(UserWarning, match="no optimizer state"):
            result = train_cgan(more, resume=True, progress=False)
    assert result.step == 44 and read_losses(result.losses)["step"].tolist() == [41, 42, 43, 44]


def test_resuming_from_a_best_checkpoint_puts_the_schedule_where_its_step_is(trained, tmp_path):
    from streetlib.profile import Optim

    profile, _, gan = trained
    payload = load_checkpoint(gan.last)
    payload.update(optimizers={}, schedulers={})  # as best.pt keeps it
    run = tmp_path / "from_best"
    (run / "cgan").mkdir(parents=True)
    torch.save(payload, run / "cgan" / "last.pt")
    linear = Optim(schedule="linear", decay_from=20)
    more = profile.replace(run=str(run), train_cgan=dataclasses.replace(profile.train_cgan, steps=44, optim=linear))
    with pytest.warns(UserWarning, match="no optimizer state"):
        result = train_cgan(more, resume=True, progress=False)
    lrs = read_losses(result.losses)["lr"].tolist()
    # linear from step 20 to 0 at step 44: the rates of steps 41..44 (read before each step's decay)
    assert lrs == pytest.approx([2e-4 * (44 - s) / 24 for s in range(40, 44)], rel=1e-5)


def test_a_topology_term_can_join_the_generator_loss(data, tmp_path):
    from streetlib.train.losses import cldice_loss, soft_skeleton

    line = torch.zeros(1, 1, 32, 32)
    line[..., 15:18, 2:30] = 1.0
    assert torch.equal(soft_skeleton(line)[0, 0].nonzero()[:, 0].unique(), torch.tensor([16]))  # the centre row
    broken = line.clone()
    broken[..., :, 14:18] = 0.0
    assert cldice_loss(line, line).item() == pytest.approx(0.0, abs=1e-6)
    assert cldice_loss(broken, line).item() > 0.05  # a gap costs topology
    profile = tiny_profile(data, tmp_path / "run", ae_steps=4, cgan_steps=4)
    profile = profile.replace(train_cgan=dataclasses.replace(profile.train_cgan, cldice_weight=1.0))
    train_autoencoder(profile, progress=False)
    losses = read_losses(train_cgan(profile, progress=False).losses)
    assert losses["cldice"].between(0, 1).all() and len(losses) == 4


def test_a_resume_with_a_changed_schedule_follows_the_profile(trained, tmp_path):
    # the run's own last.pt holds a scheduler whose decay ends at step 30; the profile now ends it at 28
    from streetlib.profile import Optim
    from streetlib.train.loop import LinearDecay

    profile, _, gan = trained
    run = tmp_path / "changed"
    (run / "cgan").mkdir(parents=True)
    payload = load_checkpoint(gan.last)
    old = torch.optim.lr_scheduler.LambdaLR(torch.optim.Adam([torch.zeros(1)], lr=2e-4), LinearDecay(20, 30))
    payload.update(step=24, schedulers={"generator": old.state_dict(), "discriminator": old.state_dict()})
    torch.save(payload, run / "cgan" / "last.pt")
    linear = Optim(schedule="linear", decay_from=20)
    changed = profile.replace(run=str(run), train_cgan=dataclasses.replace(profile.train_cgan, steps=28, optim=linear))
    result = train_cgan(changed, resume=True, progress=False)
    lrs = read_losses(result.losses)["lr"].tolist()
    assert lrs == pytest.approx([2e-4 * (28 - s) / 8 for s in range(24, 28)], rel=1e-5)


def test_a_network_with_new_parts_starts_from_a_trained_one_at_its_step(trained, tmp_path):
    from streetlib.synthesize import load_synthesizer

    profile, _, gan = trained
    bigger = profile.replace(
        run=str(tmp_path / "bigger"),
        generator=dataclasses.replace(profile.generator, latent_channels=2, condition_bands=True),
        discriminator=dataclasses.replace(profile.discriminator, scales=2),
        train_cgan=dataclasses.replace(profile.train_cgan, steps=43, feature_matching_weight=1.0,
                                       feature_matching_pool=True, diversity_weight=1.0, diversity_cap=0.5),
    )
    result = train_cgan(bigger, init_from=gan.last, progress=False)
    losses = read_losses(result.losses)
    assert losses["step"].tolist() == [41, 42, 43]
    assert (losses["feature_matching"] > 0).all() and (losses["diversity"] >= 0).all()
    before, after = load_checkpoint(gan.last)["models"], load_checkpoint(result.last)["models"]
    assert torch.equal(before["encoder"]["input.0.weight"], after["encoder"]["input.0.weight"])  # the same frozen A
    assert any(k.startswith("coarse.") for k in after["discriminator"]) and "latent.project.weight" in after["generator"]
    # G reads the encoded bands beside F_s: its input conv gained their channels
    assert after["generator"]["input.0.weight"].shape[1] == before["generator"]["input.0.weight"].shape[1] + \
        profile.encoding.channels
    # a latent code makes two seeds' layouts of one condition set differ even without dropout
    synth = load_synthesizer(result.last)
    from streetlib.tileset import load_manifest, read_tile, tile_ids

    tile = read_tile(profile.data, tile_ids(load_manifest(profile.data), "test")[0])
    first = synth.generate(tile, n=1, dropout=0.0, seed=0)
    assert torch.equal(first, synth.generate(tile, n=1, dropout=0.0, seed=0))
    assert not torch.equal(first, synth.generate(tile, n=1, dropout=0.0, seed=1))
    # an exported model has no D: G starts from it, D afresh
    exported = export_model(result.last, tmp_path / "exported.pt")
    again = train_cgan(bigger.replace(run=str(tmp_path / "from_export"),
                                      train_cgan=dataclasses.replace(bigger.train_cgan, steps=44)),
                       init_from=exported, progress=False)
    assert read_losses(again.losses)["step"].tolist() == [44]
    # the paper's G cannot start from one with a latent code and more inputs: it lacks their weights
    with pytest.raises(StreetlibError, match="can only be started from one it extends"):
        train_cgan(profile.replace(run=str(tmp_path / "smaller")), init_from=result.last, progress=False)


def test_a_street_share_input_reaches_g_and_is_refused_by_a_model_without_one(trained, tmp_path):
    from streetlib.synthesize import load_synthesizer
    from streetlib.tileset import load_manifest, read_tile, tile_ids

    profile, _, gan = trained
    asked = profile.replace(
        run=str(tmp_path / "asked"),
        generator=dataclasses.replace(profile.generator, street_share_input=True),
        train_cgan=dataclasses.replace(profile.train_cgan, steps=43, street_share_dropout=0.5),
    )
    result = train_cgan(asked, init_from=gan.last, progress=False)
    before, after = load_checkpoint(gan.last)["models"], load_checkpoint(result.last)["models"]
    assert after["generator"]["input.0.weight"].shape[1] == before["generator"]["input.0.weight"].shape[1] + 2
    synth = load_synthesizer(result.last)
    tile = read_tile(profile.data, tile_ids(load_manifest(profile.data), "test")[0])
    untold = synth.generate(tile, n=1, dropout=0.0)
    assert torch.equal(untold, synth.generate(tile, n=1, dropout=0.0, street_share=None))
    assert not torch.equal(untold, synth.generate(tile, n=1, dropout=0.0, street_share=0.3))
    with pytest.raises(StreetlibError, match="share of the tile's pixels, 0..1"):
        synth.generate(tile, n=1, street_share=30.0)
    with pytest.raises(StreetlibError, match="not trained with a street share input"):
        load_synthesizer(gan.last).generate(tile, n=1, street_share=0.3)
    # streetlib design asks the same share of a region, and refuses it before writing anything
    from streetlib.design import RegionConditions, design_region, synthesize_region

    region = RegionConditions(landuse=tile.landuse, population=tile.population, elevation=tile.elevation,
                              transform=tile.transform, crs=tile.crs)
    told = synthesize_region(synth, region, dropout=0.0, street_share=0.3, progress=False)
    assert not np.array_equal(told, synthesize_region(synth, region, dropout=0.0, progress=False))
    for model, share, message in ((load_synthesizer(gan.last), 0.3, "not trained with a street share input"),
                                  (synth, 1.5, "0..1")):
        with pytest.raises(StreetlibError, match=message):
            design_region(model, region, tmp_path / "refused", n=1, street_share=share, progress=False)
        assert not (tmp_path / "refused").exists()


def test_diversity_term_needs_a_latent_code(data, tmp_path):
    profile = tiny_profile(data, tmp_path / "run")
    with pytest.raises(StreetlibError, match="diversity_weight needs generator.latent_channels"):
        profile.replace(train_cgan=dataclasses.replace(profile.train_cgan, diversity_weight=1.0))


def test_feature_matching_and_diversity_by_hand():
    from streetlib.train.losses import diversity_ratio, feature_matching_loss

    real, fake = torch.zeros(2, 3, 4, 4), torch.full((2, 3, 4, 4), 0.5)
    coarse_real, coarse_fake = torch.ones(2, 1, 2, 2), torch.full((2, 1, 2, 2), 2.0)
    # scale 0: |0.5 - 0| = 0.5; scale 1: |2 - 1| = 1; mean over the two blocks
    assert feature_matching_loss([[torch.cat([real, fake])], [torch.cat([coarse_real, coarse_fake])]]).item() == \
        pytest.approx(0.75)
    a, b = -torch.ones(1, 1, 4, 4), -torch.ones(1, 1, 4, 4)
    b[..., :2, :] = 1.0  # half the pixels move by 2: mean |a - b| = 1
    z1, z2 = torch.zeros(1, 2, 2, 2), torch.full((1, 2, 2, 2), 4.0)
    assert diversity_ratio(a, b, z1, z2).item() == pytest.approx(0.25)
    assert diversity_ratio(a, a, z1, z2).item() == 0.0  # a G that ignores z


def test_density_term_counts_street_per_cell_not_where_it_lies():
    from streetlib.train.losses import density_loss

    real = -torch.ones(1, 1, 32, 32)
    real[..., 3, :16] = 1.0  # one street row in the left cells
    moved = -torch.ones(1, 1, 32, 32)
    moved[..., 9, :16] = 1.0  # the same street 6 px away, inside the same 16 px cells
    assert density_loss(moved, real, 16).item() == 0.0  # where it lies in a cell does not count
    assert density_loss(moved, real, 4).item() > 0  # it does with finer cells
    empty = -torch.ones(1, 1, 32, 32)
    # the top-left cell holds 16 of its 256 px of street, the other three none: (1/16) / 4
    assert density_loss(empty, real, 16).item() == pytest.approx(1 / 64)
    fake = empty.clone().requires_grad_()
    density_loss(fake, real, 16).backward()
    assert (fake.grad[..., :16, :16] < 0).all()  # more street anywhere in that cell lowers the loss
    assert (fake.grad[..., 16:, :] == 0).all() and (fake.grad[..., :16, 16:] == 0).all()


def test_density_term_is_logged_and_checked(trained, tmp_path):
    profile, ae, _ = trained
    with pytest.raises(StreetlibError, match=r"density_cell_px \(24\) must divide tile_size_px"):
        profile.replace(train_cgan=dataclasses.replace(profile.train_cgan, density_weight=1.0, density_cell_px=24))
    dense = profile.replace(run=str(tmp_path / "dense"),
                            train_cgan=dataclasses.replace(profile.train_cgan, steps=2, density_weight=5.0, density_cell_px=8),
                            discriminator=dataclasses.replace(profile.discriminator, input_blur_px=1.0))
    losses = read_losses(train_cgan(dense, autoencoder=ae.best, progress=False).losses)
    assert (losses["density"] > 0).all() and (losses["density"] <= 1).all()
    with pytest.raises(StreetlibError, match="input_noise and input_blur_px must be >= 0"):
        profile.replace(discriminator=dataclasses.replace(profile.discriminator, input_blur_px=-1.0))


def test_junction_term_counts_branches_not_street(trained, tmp_path):
    from streetlib.train.losses import junction_loss, junction_share

    def layout(rows=(), cols=()):
        y = -torch.ones(1, 1, 48, 48)
        for r in rows:
            y[..., r:r + 3, :] = 1.0
        for c in cols:
            y[..., :, c:c + 3] = 1.0
        return y

    parallel, crossing = layout(rows=(10, 30)), layout(rows=(10,), cols=(30,))  # as much street, no junction / one
    four_crossings = layout(rows=(10, 30), cols=(10, 30))
    dotted = parallel.clone()
    dotted[..., 16, ::4] = 1.0  # marks between the streets, joined to neither
    shares = [float(junction_share((y + 1) / 2, 5)) for y in (parallel, crossing, four_crossings, dotted)]
    assert shares[0] == 0.0 and 0 < shares[1] < shares[2] and shares[3] == 0.0
    assert shares[2] == pytest.approx(4 * shares[1], rel=0.05)  # each crossing counts alike
    fake = parallel.clone().requires_grad_()
    junction_loss(fake, crossing, 5).backward()
    assert fake.grad.abs().sum() == 0  # a junction-free layout gets no pull from its straight strokes
    fake = four_crossings.clone().requires_grad_()
    junction_loss(fake, crossing, 5).backward()
    assert fake.grad.abs().sum() > 0
    one, two = -torch.ones(1, 1, 96, 96), -torch.ones(1, 1, 96, 96)
    for y, corners in ((one, [0]), (two, [0, 48])):  # two has twice the street, branched alike
        for c in corners:
            y[..., c + 20:c + 23, c + 4:c + 44] = 1.0
            y[..., c + 4:c + 44, c + 20:c + 23] = 1.0
    assert float(junction_loss(one, two, 5)) > 0
    assert float(junction_loss(one, two, 5, per_street=True)) == pytest.approx(0.0, abs=1e-6)
    fake = one.clone().requires_grad_()
    junction_loss(fake, -torch.ones(1, 1, 96, 96), 5, per_street=True).backward()
    assert fake.grad.abs().sum() > 0  # held per street pixel, a branched layout is still pulled
    with pytest.raises(StreetlibError, match="junction_reach_px >= 2"):
        trained[0].replace(train_cgan=dataclasses.replace(trained[0].train_cgan, junction_weight=1.0, junction_reach_px=1))
    profile, ae, _ = trained
    branched = profile.replace(run=str(tmp_path / "junctions"),
                               train_cgan=dataclasses.replace(profile.train_cgan, steps=2, junction_weight=5.0,
                                                                   junction_per_street=True))
    losses = read_losses(train_cgan(branched, autoencoder=ae.best, progress=False).losses)
    assert (losses["junctions"] >= 0).all() and losses["junctions"].notna().all()


def test_dead_end_count_sees_cut_streets_and_marks():
    from streetlib.train.losses import dead_end_share

    grid = -torch.ones(1, 1, 64, 64)
    for c in (16, 44):
        grid[..., c:c + 3, 8:56] = 1.0
        grid[..., 8:56, c:c + 3] = 1.0
    broken = grid.clone()
    broken[..., 16:19, 26:34] = -1.0  # one street cut: two more ends
    dots = grid.clone()
    dots[..., 30, 4:60:6] = 1.0  # marks too short to run anywhere: ends on both sides
    shares = [float(dead_end_share((y + 1) / 2, 5)) for y in (grid, broken, dots)]
    assert shares[0] < shares[1] and shares[2] > shares[0]
    # the grid's eight ends and the cut's two each count about alike
    assert shares[1] - shares[0] == pytest.approx(shares[0] / 4, rel=0.3)
    across = -torch.ones(1, 1, 64, 64)
    across[..., 30:33, :] = 1.0  # one street through the tile: ends at both borders, none inside
    assert float(dead_end_share((across + 1) / 2, 5)) > 0
    assert float(dead_end_share((across + 1) / 2, 5, border_ends=False)) == 0.0


def test_bridge_term_joins_pieces_that_nearly_meet(trained, tmp_path):
    from streetlib.train.losses import bridge_loss, bridge_mask

    real = -torch.ones(1, 1, 64, 64)
    real[..., 30:33, 4:60] = 1.0  # one street across
    near = real.clone()
    near[..., 30:33, 28:34] = -1.0  # cut 6 px wide: two pieces that nearly meet
    far = -torch.ones(1, 1, 64, 64)
    far[..., 10:13, 4:60] = 1.0
    far[..., 50:53, 4:30] = 1.0  # a second street 37 px away: apart, as streets that meet beyond the tile
    fake = near.clone().requires_grad_()
    bridge_loss(fake, real, 12).backward()
    gap = fake.grad[..., 28:35, 28:34]
    assert gap.lt(0).sum() >= 12 and fake.grad[..., :20, :].abs().sum() == 0  # pulls the gap to street, only it
    assert float(bridge_loss(far, real, 12)) == 0.0
    assert float(bridge_loss(near, near, 12)) == 0.0  # the real tile is in the same two pieces: nothing to join
    layout = ((near + 1) / 2)[0, 0].numpy()
    assert not bridge_mask(layout, 5).any() and bridge_mask(layout, 12)[30:33, 28:34].any(axis=0).all()
    with pytest.raises(StreetlibError, match="bridge_reach_px must be a distance >= 1"):
        trained[0].replace(train_cgan=dataclasses.replace(trained[0].train_cgan, bridge_weight=1.0, bridge_reach_px=0.0))
    profile, ae, _ = trained
    joined = profile.replace(run=str(tmp_path / "bridges"),
                             train_cgan=dataclasses.replace(profile.train_cgan, steps=2, bridge_weight=5.0))
    losses = read_losses(train_cgan(joined, autoencoder=ae.best, progress=False).losses)
    assert (losses["bridges"] >= 0).all() and losses["bridges"].notna().all()


def test_water_term_charges_street_on_water_the_real_tile_keeps_dry(trained, tmp_path):
    from streetlib import legend
    from streetlib.encoding import encode_conditions, landuse_mask
    from streetlib.train.losses import water_loss

    profile, ae, _ = trained
    landuse = torch.zeros(2, 32, 32, dtype=torch.uint8)
    landuse[:, :, 16:] = legend.WATER  # a river over the right half
    flat = torch.zeros(2, 32, 32)
    water = landuse_mask(encode_conditions(landuse, flat, flat, encoding=profile.encoding), legend.WATER,
                         profile.encoding).unsqueeze(1)
    assert water.shape == (2, 1, 32, 32) and water[..., 16:].all() and not water[..., :16].any()
    real = -torch.ones(2, 1, 32, 32)
    real[..., 15:18, :] = 1.0  # a street that crosses the river on a bridge
    fake = real.clone()
    fake[..., 4:7, 16:] = 1.0  # and one along it, on the water
    fake.requires_grad_()
    water_loss(fake, real, water).backward()
    assert float(water_loss(real, real, water)) == 0.0  # the real bridge is free
    assert fake.grad[..., 4:7, 16:].gt(0).all()  # pushed off the water
    assert fake.grad[..., 15:18, :].eq(0).all() and fake.grad[..., :16].eq(0).all()  # the bridge and dry land: no pull
    with pytest.raises(StreetlibError, match="bridge and water weights must be >= 0"):
        profile.replace(train_cgan=dataclasses.replace(profile.train_cgan, water_weight=-1.0))
    dry = profile.replace(run=str(tmp_path / "water"), train_cgan=dataclasses.replace(profile.train_cgan, steps=2, water_weight=5.0))
    losses = read_losses(train_cgan(dry, autoencoder=ae.best, progress=False).losses)
    assert (losses["water"] >= 0).all() and losses["water"].notna().all()


def test_told_density_term_charges_only_the_items_told_their_share(trained, tmp_path):
    profile, ae, _ = trained
    with pytest.raises(StreetlibError, match="told_density_weight needs generator.street_share_input"):
        profile.replace(train_cgan=dataclasses.replace(profile.train_cgan, density_weight=1.0, told_density_weight=3.0))
    asked = profile.replace(generator=dataclasses.replace(profile.generator, street_share_input=True))
    with pytest.raises(StreetlibError, match="and train_cgan.density_weight > 0"):
        asked.replace(train_cgan=dataclasses.replace(profile.train_cgan, told_density_weight=3.0))
    logged = {}
    for untold in (0.0, 1.0):
        run = asked.replace(run=str(tmp_path / f"untold_{untold}"), train_cgan=dataclasses.replace(
            profile.train_cgan, steps=2, density_weight=1.0, density_cell_px=8, told_density_weight=3.0,
            street_share_dropout=untold))
        logged[untold] = read_losses(train_cgan(run, autoencoder=ae.best, progress=False).losses)
    # every item told: the extra term is the street-share term itself; none told: it is nothing
    assert np.allclose(logged[0.0]["told_density"], logged[0.0]["density"], rtol=1e-5)
    assert (logged[0.0]["told_density"] > 0).all() and (logged[1.0]["told_density"] == 0).all()


def test_per_street_diversity_does_not_reward_more_streets_as_such():
    from streetlib.train.losses import diversity_ratio, street_disagreement

    def layout(*rows):
        y = -torch.ones(2, 1, 16, 16)
        y[:, :, list(rows), :] = 1.0
        return y

    z1, z2 = torch.zeros(2, 1, 2, 2), torch.ones(2, 1, 2, 2)
    one, other = layout(4, 12), layout(12)  # one street in common, one not
    twice, other_twice = layout(4, 5, 12, 13), layout(12, 13)  # twice the streets, the same overlap
    assert street_disagreement(one, other).tolist() == pytest.approx([1 / 3, 1 / 3])
    assert torch.allclose(street_disagreement(twice, other_twice), street_disagreement(one, other))
    assert diversity_ratio(twice, other_twice, z1, z2) == pytest.approx(2 * diversity_ratio(one, other, z1, z2))
    assert street_disagreement(one, one).tolist() == [0.0, 0.0]
    assert torch.allclose(street_disagreement(layout(4), layout(12)), torch.ones(2))  # nothing in common


def test_per_street_diversity_trains_and_is_checked(trained, tmp_path):
    profile, ae, _ = trained
    latent = profile.replace(run=str(tmp_path / "latent"),
                             generator=dataclasses.replace(profile.generator, latent_channels=2),
                             train_cgan=dataclasses.replace(profile.train_cgan, steps=2, diversity_weight=1.0,
                                                            diversity_cap=0.6, diversity_per_street=True))
    losses = read_losses(train_cgan(latent, autoencoder=ae.best, progress=False).losses)
    assert ((losses["diversity"] >= 0) & (losses["diversity"] <= 1)).all()
    with pytest.raises(StreetlibError, match="at most 1 with diversity_per_street"):
        latent.replace(train_cgan=dataclasses.replace(latent.train_cgan, diversity_cap=1.5))


def test_blurred_strokes_keep_their_mass_and_lose_their_exact_values():
    from streetlib.train.losses import gaussian_blur

    stroke = -torch.ones(1, 1, 16, 16)
    stroke[..., 7:10, :] = 1.0  # a 3 px street
    blurred = gaussian_blur(stroke, 1.0)
    assert torch.equal(gaussian_blur(stroke, 0.0), stroke)
    assert blurred.sum().item() == pytest.approx(stroke.sum().item(), abs=1e-3)  # what the street weighs stays
    values = blurred[0, 0, :, 0]
    assert ((values > -0.99) & (values < 0.99)).sum() >= 4  # its edges are soft, like G's


def test_widened_inputs_start_as_the_network_they_extend(trained):
    from streetlib.nn import define_generator
    from streetlib.train.checkpoint import load_matching

    profile, _, gan = trained
    state = load_checkpoint(gan.last)["models"]["generator"]
    wider = profile.replace(generator=dataclasses.replace(profile.generator, condition_bands=True))
    g = define_generator(wider.generator_input_channels, wider.generator, profile.tile_size_px).eval()
    assert load_matching(g, state, path="x", name="generator") == ["input.0.weight"]
    plain = define_generator(profile.generator_input_channels, profile.generator, profile.tile_size_px).eval()
    plain.load_state_dict(state)
    f = torch.randn(2, profile.autoencoder.feature_channels, 4, 4)
    bands = torch.randn(2, profile.encoding.channels, 4, 4)
    with torch.no_grad():  # zeros for the new input channels: the same output whatever they hold
        assert torch.allclose(g(torch.cat([f, bands], 1)), plain(f), atol=1e-6)


def test_landuse_dropout_erases_the_land_use_of_populated_tiles_only(data, tmp_path):
    from streetlib.encoding import N_LANDUSE_CODES
    from streetlib.legend import PARKLAND, WATER
    from streetlib.profile import Encoding, Loader
    from streetlib.tileset import TileDataset
    from streetlib.train.data import TrainItems

    tiles = TileDataset(data, "train", augment=False, cache=False)
    encoding = Encoding(landuse="onehot", unmapped_below=0.3)
    base = tiny_profile(data, tmp_path, encoding=encoding)
    kept = TrainItems(tiles, base, 5.0, augment=True)
    erased = TrainItems(tiles, dataclasses.replace(base, loader=Loader(landuse_dropout=1.0)), 5.0, augment=True)
    never = TrainItems(tiles, dataclasses.replace(base, loader=Loader(landuse_dropout=0.0)), 5.0, augment=True)
    landuse = slice(-N_LANDUSE_CODES, None)
    for index in range(len(tiles)):
        a, b, c = kept[index, 3], erased[index, 3], never[index, 3]
        assert torch.equal(a["condition"], c["condition"])  # 0 changes no batch
        assert torch.equal(a["target"], b["target"]) and torch.equal(a["condition"][:-N_LANDUSE_CODES], b["condition"][:-N_LANDUSE_CODES])
        bands = b["condition"][landuse]
        still = [k for k in range(N_LANDUSE_CODES) if bands[k].any()]
        assert set(still) <= {WATER, PARKLAND}  # residential, commercial ... are gone: unknown land
        assert a["condition"][landuse][1].any()  # the fixture's tiles are residential where people live


def test_any_angle_items_are_turned_tiles_drawn_from_their_key(sample_dataset, tmp_path):
    from streetlib.profile import Encoding, Loader
    from streetlib.tileset import TileDataset, augment_array
    from streetlib.train.data import TrainItems

    tiles = TileDataset(sample_dataset, "train", augment=False, cache=True)
    base = tiny_profile(sample_dataset, tmp_path, encoding=Encoding(landuse="onehot"))
    turned = TrainItems(tiles, dataclasses.replace(base, loader=Loader(any_angle=True)), 5.0, augment=True)
    right = TrainItems(tiles, base, 5.0, augment=True)
    oblique = 0
    for index in range(len(tiles)):
        item = turned[index, 1]
        assert torch.equal(item["target"], turned[index, 1]["target"])  # a pure function of (tile, epoch)
        assert torch.equal(item["condition"], turned[index, 1]["condition"])
        streets = tiles[index]["streets"].numpy()
        variants = [augment_array(streets, k=k, flip=f) for k in range(4) for f in (False, True)]
        street = (item["target"][0] > 0).numpy()
        if not any(np.array_equal(street, v > 127) for v in variants):
            oblique += 1
        else:  # an item the neighbours could not turn is the one right angles give
            assert torch.equal(item["target"], right[index, 1]["target"])
    assert oblique > len(tiles) // 4


def test_any_angle_on_a_dataset_without_its_stride_is_one_clear_error(data, tmp_path):
    from streetlib.profile import Loader
    from streetlib.tileset import TileDataset
    from streetlib.train.data import TrainItems

    profile = tiny_profile(data, tmp_path, loader=Loader(any_angle=True))
    items = TrainItems(TileDataset(data, "train", cache=False), profile, 5.0, augment=True)
    with pytest.raises(StreetlibError, match="stride"):
        items[0, 0]


def test_soft_targets_keep_the_streets_and_soften_only_the_background(data, tmp_path):
    from streetlib.encoding import target_to_streets
    from streetlib.profile import Loader
    from streetlib.quality import STREET_THRESHOLD
    from streetlib.tileset import TileDataset
    from streetlib.train.data import TrainItems

    tiles = TileDataset(data, "train", augment=False, cache=False)
    base = tiny_profile(data, tmp_path)
    binary = TrainItems(tiles, base, 5.0, augment=True)
    soft = TrainItems(tiles, dataclasses.replace(base, loader=Loader(target_reach_px=2.0)), 5.0, augment=True)
    for index in range(len(tiles)):
        a, b = binary[index, 2]["target"], soft[index, 2]["target"]
        street = a > 0
        assert street.any() and torch.equal(b[street], a[street])  # the streets are the same pixels, at 1
        background = b[~street]
        assert background.max() < 0 and background.min() == -1  # soft next to a street, -1 from 2 px on
        assert (background > -1).any()
        assert np.array_equal(target_to_streets(b) > STREET_THRESHOLD, target_to_streets(a) > STREET_THRESHOLD)
    with pytest.raises(StreetlibError, match="target_reach_px"):
        tiny_profile(data, tmp_path, loader=Loader(target_reach_px=-1.0))


def test_landuse_dropout_needs_unknown_land(data, tmp_path):
    from streetlib.profile import Loader

    with pytest.raises(StreetlibError, match="unmapped_below"):
        tiny_profile(data, tmp_path, loader=Loader(landuse_dropout=0.5))
    with pytest.raises(StreetlibError, match="landuse_dropout must be in"):
        tiny_profile(data, tmp_path, loader=Loader(landuse_dropout=1.5))
