"""Faults tried in subprocesses: a killed build, a full disk, two writers of one folder.

Each case ends in a correct result or in one line that names the problem, with nothing left
that looks complete but is not. docs/development.md, "Faults", has the table.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from streetlib.atomic import atomic_path, locked
from streetlib.errors import StreetlibError

ROOT = Path(__file__).resolve().parents[1]
STREETLIB = str(Path(sys.executable).parent / "streetlib")
SAMPLE = str(ROOT / "data_recipes" / "sample.yaml")
sys.path.insert(0, str(ROOT / "benchmarks"))
from kill_soak import whole_file  # noqa: E402  (the soak's own check of what a killed command left)


def _children(pid: int) -> list[int]:
    try:
        return [int(c) for c in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]
    except OSError:
        return []


def _alive(pid: int) -> bool:
    try:
        state = next(line for line in Path(f"/proc/{pid}/status").read_text().splitlines() if line.startswith("State:"))
    except (OSError, StopIteration):
        return False
    return "zombie" not in state  # a zombie has ended; its new parent has not reaped it yet


@pytest.mark.slow
@pytest.mark.skipif(not Path(f"/proc/{os.getpid()}/task/{os.getpid()}/children").is_file(),
                    reason="needs Linux /proc/PID/task/PID/children to find the workers")
def test_a_killed_build_takes_its_workers_with_it(tmp_path):
    build = subprocess.Popen([STREETLIB, "data", "build", SAMPLE, "--out", str(tmp_path / "d"), "--workers", "2", "--quiet"],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120
        while len(workers := _children(build.pid)) < 2 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert len(workers) >= 2, "the build never started its two workers"
    finally:
        build.send_signal(signal.SIGKILL)
        build.wait()
    deadline = time.monotonic() + 20
    while any(map(_alive, workers)) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not any(map(_alive, workers)), f"orphaned workers still running: {[w for w in workers if _alive(w)]}"
    assert not (tmp_path / "d" / "manifest.json").exists()  # the killed build does not look complete


def test_two_builds_into_one_folder_refuse_the_second_and_the_first_completes(tmp_path):
    out = tmp_path / "d"
    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys, time; from streetlib.atomic import locked\n"
         f"with locked({str(out)!r}, what='data build'):\n    print('held', flush=True); time.sleep(60)"],
        stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        second = subprocess.run([STREETLIB, "data", "build", SAMPLE, "--out", str(out), "--quiet"],
                                capture_output=True, text=True, timeout=120)
    finally:
        holder.kill()
        holder.wait()
    assert second.returncode == 2
    line = second.stderr.strip()
    assert "\n" not in line and f"{out} is in use by another data build (pid {holder.pid})" in line
    assert not (out / "tiles").exists()  # the second touched nothing
    # the lock ends with its holder, even a killed one: the next build runs
    done = subprocess.run([STREETLIB, "data", "build", SAMPLE, "--out", str(out), "--quiet"],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert json.loads((out / "manifest.json").read_text())["tiles"]


def test_two_trainings_on_one_run_directory_refuse_the_second(tmp_path):
    from streetlib.train import train_autoencoder

    run = tmp_path / "run"
    with locked(run / "autoencoder", what="training"):
        # the lock is taken before any data is read: the second call fails at once, naming the folder
        with pytest.raises(StreetlibError, match=r"run/autoencoder is in use by another training \(pid \d+\)"):
            train_autoencoder(ROOT / "configs" / "sample.yaml", data=tmp_path / "nothing", run=run, progress=False)


def test_two_trainings_started_together_through_the_cli_one_trains_the_other_is_one_line(tmp_path):
    import yaml
    from synthesis_fixtures import make_dataset, tiny_profile

    from streetlib.profile import profile_to_dict

    data, run = make_dataset(tmp_path / "data"), tmp_path / "run"
    profile = tmp_path / "tiny.yaml"
    # far more steps than the test waits for: whichever takes the folder first still holds it when the other asks
    profile.write_text(yaml.safe_dump(profile_to_dict(tiny_profile(data, run, ae_steps=1_000_000))))
    both = [subprocess.Popen([STREETLIB, "train", "autoencoder", "--profile", str(profile), "--quiet"],
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    try:
        deadline = time.monotonic() + 240
        while all(p.poll() is None for p in both) and time.monotonic() < deadline:
            time.sleep(0.2)
        refused = [p for p in both if p.poll() is not None]
        assert len(refused) == 1, "neither training ended: the second was not refused"
        training = next(p for p in both if p is not refused[0])
        assert refused[0].returncode == 2
        line = refused[0].stderr.read().strip()
        assert "\n" not in line and f"autoencoder is in use by another training (pid {training.pid})" in line
        assert training.poll() is None  # the first goes on training, undisturbed
    finally:
        for p in both:
            p.kill()
            p.wait()


@pytest.fixture()
def small_disk(tmp_path):
    """A 3 MB tmpfs mounted for the test (needs root and mount; skipped elsewhere)."""
    if os.geteuid() != 0 or shutil.which("mount") is None:
        pytest.skip("needs root to mount a size-limited tmpfs")
    mount = tmp_path / "small"
    mount.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=3m", "tmpfs", str(mount)], capture_output=True).returncode:
        pytest.skip("cannot mount a tmpfs here (no CAP_SYS_ADMIN)")
    yield mount
    subprocess.run(["umount", "-l", str(mount)], check=False)


def test_a_full_disk_is_one_line_naming_the_file_and_nothing_looks_complete(small_disk):
    build = subprocess.run([STREETLIB, "data", "build", SAMPLE, "--out", str(small_disk / "d"), "--quiet", "--workers", "1"],
                           capture_output=True, text=True, timeout=300)
    assert build.returncode == 2
    line = build.stderr.strip().splitlines()[-1]
    assert line.startswith("streetlib: error: no space left on the device to write ") and str(small_disk) in line
    assert "Traceback" not in build.stderr
    assert not (small_disk / "d" / "manifest.json").exists()
    assert not list((small_disk / "d").rglob("*.tmp*"))  # no temporary leftovers either


def test_a_checkpoint_that_does_not_fit_keeps_the_previous_one(small_disk):
    import torch

    from streetlib.train.checkpoint import save_checkpoint

    last = small_disk / "run" / "last.pt"
    save_checkpoint(last, {"kind": "cgan", "step": 1, "models": {"w": {"x": torch.zeros(10)}}})
    with pytest.raises(StreetlibError, match=f"no space left on the device to write {last}"):
        save_checkpoint(last, {"kind": "cgan", "step": 2, "models": {"w": {"x": torch.zeros(2_000_000)}}})  # 8 MB
    assert torch.load(last, weights_only=True)["step"] == 1  # the previous one, whole
    assert not list(last.parent.glob("*.tmp*"))


def _fill(disk: Path, leave_bytes: int) -> None:
    stat = os.statvfs(disk)
    (disk / "filler").write_bytes(b"\0" * max(0, stat.f_bavail * stat.f_frsize - leave_bytes))


@pytest.mark.parametrize("command, room_bytes", [("design", 48_000), ("design", 400_000), ("export", 48_000)])
def test_design_and_export_on_a_full_disk_are_one_line_and_leave_only_whole_files(small_disk, tmp_path, command,
                                                                                   room_bytes):
    if command == "design":
        args = ["design", "--recipe", SAMPLE, "--area", "kouvola", "--bbox", "26.935,60.525,26.953,60.534", "-n", "1",
                "--out", str(small_disk / "out"), "--quiet"]
    else:
        from synthesis_fixtures import make_dataset, tiny_profile

        from streetlib.train import train_autoencoder, train_cgan

        profile = tiny_profile(make_dataset(tmp_path / "data"), tmp_path / "run", ae_steps=2, cgan_steps=2)
        train_autoencoder(profile, progress=False)
        args = ["export", str(train_cgan(profile, progress=False).last), "--out", str(small_disk / "out" / "model.pt")]
    _fill(small_disk, room_bytes)  # room for none or some of the files, not for all of them
    done = subprocess.run([STREETLIB, *args], capture_output=True, text=True, timeout=300)
    assert done.returncode == 2, done.stderr
    line = done.stderr.strip().splitlines()[-1]
    assert line.startswith("streetlib: error: no space left on the device to write ") and str(small_disk) in line
    assert "Traceback" not in done.stderr
    left = [p for p in (small_disk / "out").rglob("*") if p.is_file()] if (small_disk / "out").exists() else []
    assert not [p for p in left if p.name.startswith(".") or ".tmp" in p.name]  # no temporary leftovers
    assert all(map(whole_file, left)), [p.name for p in left if not whole_file(p)]  # what is there is whole
    if command == "export":
        assert not left  # no model file at all


def test_atomic_path_turns_any_writer_s_full_disk_into_one_line(tmp_path):
    import errno

    class WrappedFull(RuntimeError):  # how torch and GDAL report it: their own exception, the OSError inside
        pass

    for raised in (OSError(errno.ENOSPC, "No space left on device"), WrappedFull("write failed: No space left on device")):
        with pytest.raises(StreetlibError, match="no space left on the device to write .*x.bin"):
            with atomic_path(tmp_path / "x.bin") as tmp:
                tmp.write_bytes(b"partial")
                raise raised
        assert not (tmp_path / "x.bin").exists() and not list(tmp_path.iterdir())
    with pytest.raises(ValueError, match="other"):  # anything else passes through unchanged
        with atomic_path(tmp_path / "x.bin"):
            raise ValueError("other")


def test_a_writer_that_fails_without_saying_why_on_a_full_disk_is_the_same_line(small_disk):
    _fill(small_disk, 0)
    with pytest.raises(StreetlibError, match=r"no space left on the device to write .*x.shp \(\d+ KiB free; "
                                             r"the writer said: Cannot write feature\)"):
        with atomic_path(small_disk / "x.shp"):
            raise RuntimeError("Cannot write feature")  # GDAL's shapefile driver on a full disk
    (small_disk / "filler").unlink()
    with pytest.raises(RuntimeError, match="Cannot write feature"):  # with room left it is not the disk
        with atomic_path(small_disk / "x.shp"):
            raise RuntimeError("Cannot write feature")


@pytest.mark.skipif(shutil.which("flock") is None or shutil.which("make") is None, reason="needs make and flock(1)")
def test_a_second_make_reproduce_in_one_tree_ends_at_once_with_a_line(tmp_path):
    lock = ROOT / "outputs" / ".reproduce.lock"
    lock.parent.mkdir(exist_ok=True)
    holder = subprocess.Popen(["flock", str(lock), "sleep", "60"])
    try:
        deadline = time.monotonic() + 10
        while subprocess.run(["flock", "-n", str(lock), "true"]).returncode == 0 and time.monotonic() < deadline:
            time.sleep(0.05)  # until the holder has it
        second = subprocess.run(["make", "--no-print-directory", "reproduce"], cwd=ROOT, capture_output=True, text=True,
                                timeout=60)
    finally:
        holder.kill()
        holder.wait()
    assert second.returncode != 0
    assert "another make reproduce is running in this tree" in second.stderr
    assert "papermill" not in second.stdout + second.stderr  # it started nothing


@pytest.mark.slow
def test_design_killed_at_random_moments_leaves_only_whole_files_and_reruns_to_the_same_result(tmp_path):
    # the 20-kill soak of every command is benchmarks/kill_soak.py; three kills of design here
    report = tmp_path / "soak.json"
    subprocess.run([sys.executable, str(ROOT / "benchmarks" / "kill_soak.py"), "--kills", "3", "--command", "design",
                    "--json", str(report)], check=True, capture_output=True, timeout=600)
    (result,) = json.loads(report.read_text())
    assert result["kills"] == 3 and result["failures"] == []
