"""Kill commands at random moments and check that nothing half-written is left looking whole.

    .venv/bin/python benchmarks/kill_soak.py --kills 20            # every command, 20 kills each
    .venv/bin/python benchmarks/kill_soak.py --kills 3 --command design --json out.json   # what the test runs

For each command: one uninterrupted run gives the reference outputs and the run's duration T.
Then ``--kills`` times: a fresh output folder (training: a copy of the run before the phase), the
command started and sent SIGKILL after a uniform random delay in [0, T); every visible file it
left (not a ``.``-hidden temporary) must be whole: byte-identical to the reference's file of the
same name where the format is deterministic (GeoTIFF, CSV, GeoJSON, JSON, NPZ, PNG), readable
otherwise (GeoPackage, Shapefile, PDF, checkpoints), and a training log (appended row by row)
only complete rows. Then the same command is run again (training
with ``--resume``) and must finish with the reference's outputs. One line per command:
kills, how many left partial output, how many files were checked, failures.

Commands: ``data build`` (the sample recipe), ``design`` (1 km² of Kouvola, one layout of the
shipped model), ``export`` (the sample run's checkpoint; needs ``make reproduce`` first) and
``train cgan`` (the sample profile for a few steps from the sample run's autoencoder, checkpoint
every 2 steps; resume is exact on one process, so the resumed run's ``last.pt`` equals the
uninterrupted one's weights).
"""

from __future__ import annotations

import argparse
import filecmp
import json
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
STREETLIB = str(Path(sys.executable).parent / "streetlib")
DETERMINISTIC = {".tif", ".csv", ".geojson", ".json", ".npz", ".png", ".txt"}
#: logs appended row by row during training (not atomic by design): whole means every row complete
LOGS = {"losses.csv", "validation.csv"}
BBOX = "26.935,60.525,26.953,60.534"


def commands(work: Path) -> dict[str, dict]:
    """name -> how to run it into an output folder, and how to rerun it after a kill."""
    sample_run = ROOT / "runs" / "sample"
    profile = work / "tiny_sample.yaml"
    profile.write_text(
        f"extends: {ROOT / 'configs' / 'sample.yaml'}\n"
        "train_cgan: {steps: 6, batch_size: 2, checkpoint_every: 2, sample_every: 0, validate_every: 0}\n")
    return {
        "data build": {"run": lambda out: [STREETLIB, "data", "build", str(ROOT / "data_recipes" / "sample.yaml"),
                                           "--out", str(out), "--quiet", "--workers", "1"]},
        "design": {"run": lambda out: [STREETLIB, "design", "--recipe", str(ROOT / "data_recipes" / "sample.yaml"),
                                       "--area", "kouvola", "--bbox", BBOX, "-n", "1", "--out", str(out), "--quiet"]},
        "export": {"run": lambda out: [STREETLIB, "export", str(sample_run / "cgan" / "last.pt"), "--out",
                                       str(out / "model.pt")],
                   "needs": sample_run / "cgan" / "last.pt"},
        "train cgan": {"run": lambda out: [STREETLIB, "train", "cgan", "--profile", str(profile), "--data",
                                           str(ROOT / "data" / "sample"), "--run", str(out), "--quiet",
                                           "--autoencoder", str(sample_run / "autoencoder" / "best.pt")],
                       "rerun": ["--resume"], "needs": sample_run / "autoencoder" / "best.pt",
                       "compare": lambda ref, out: _same_weights(ref / "cgan" / "last.pt", out / "cgan" / "last.pt")},
    }


def _same_weights(a: Path, b: Path) -> bool:
    import torch

    left, right = torch.load(a, weights_only=True), torch.load(b, weights_only=True)
    return left["step"] == right["step"] and all(
        torch.equal(left["models"][net][k], right["models"][net][k]) for net in left["models"] for k in left["models"][net])


def _visible(folder: Path) -> list[Path]:
    return sorted(p for p in folder.rglob("*") if p.is_file() and not any(part.startswith(".") for part in p.relative_to(folder).parts))


def _twin(path: Path, out: Path, reference: Path) -> Path:
    return reference / path.relative_to(out)


def soak(name: str, spec: dict, kills: int, work: Path, rng: random.Random) -> dict:
    reference = work / f"{name.replace(' ', '_')}_reference"
    started = time.perf_counter()
    done = subprocess.run(spec["run"](reference), capture_output=True, text=True)
    duration = time.perf_counter() - started
    if done.returncode:
        raise SystemExit(f"{name}: the uninterrupted run failed: {done.stderr.strip().splitlines()[-1:]}")
    result = {"command": name, "kills": kills, "seconds": round(duration, 1), "left_partial": 0, "files_checked": 0,
              "failures": []}
    for k in range(kills):
        out = work / f"{name.replace(' ', '_')}_{k}"
        process = subprocess.Popen(spec["run"](out), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(rng.uniform(0, duration))
        process.send_signal(signal.SIGKILL)
        process.wait()
        left = _visible(out) if out.exists() else []
        result["left_partial"] += bool(left)
        for path in left:
            result["files_checked"] += 1
            twin = _twin(path, out, reference)
            if path.name in LOGS:
                ok = _complete_rows(path)
            elif path.suffix in DETERMINISTIC and twin.is_file():
                ok = filecmp.cmp(path, twin, shallow=False)
            else:
                ok = whole_file(path)
            if not ok:
                result["failures"].append(f"kill {k}: {path.relative_to(out)} is not whole")
        again = subprocess.run(spec["run"](out) + spec.get("rerun", []), capture_output=True, text=True)
        if again.returncode:
            result["failures"].append(f"kill {k}: the rerun failed: {again.stderr.strip().splitlines()[-1:]}")
            continue
        compare = spec.get("compare")
        if compare is not None:
            same = compare(reference, out)
        else:
            same = all(filecmp.cmp(p, _twin(p, out, reference), shallow=False)
                       for p in _visible(out) if p.suffix in DETERMINISTIC and p.name not in LOGS
                       and _twin(p, out, reference).is_file())
            same = same and {p.relative_to(out) for p in _visible(out)} == {p.relative_to(reference) for p in _visible(reference)}
        if not same:
            result["failures"].append(f"kill {k}: the rerun differs from the uninterrupted run")
        shutil.rmtree(out, ignore_errors=True)
    return result


def _complete_rows(path: Path) -> bool:
    text = path.read_text()
    lines = text.splitlines()
    return not lines or (text.endswith("\n") and all(line.count(",") == lines[0].count(",") for line in lines))


def whole_file(path: Path) -> bool:
    """Whether a file a command left reads back whole (``tests/test_faults.py`` uses it too)."""
    try:
        if path.suffix in (".gpkg", ".shp"):
            import pyogrio

            for layer, _ in pyogrio.list_layers(path):
                pyogrio.read_info(path, layer=layer)
        elif path.suffix == ".tif":
            import rasterio

            with rasterio.open(path) as raster:
                raster.read()
        elif path.suffix == ".png":
            from PIL import Image

            Image.open(path).load()
        elif path.suffix == ".json":
            json.loads(path.read_text())
        elif path.suffix == ".pt":
            import torch

            torch.load(path, weights_only=True)
        elif path.suffix == ".pdf":
            return path.read_bytes().rstrip().endswith(b"%%EOF")
        return True
    except Exception:  # noqa: BLE001 - unreadable is the finding
        return False


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--kills", type=int, default=20)
    parser.add_argument("--command", action="append", help="data build, design, export or train cgan (default: all)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", help="write the results here")
    args = parser.parse_args()
    rng = random.Random(args.seed)
    results = []
    with tempfile.TemporaryDirectory(prefix="streetlib-soak-") as tmp:
        work = Path(tmp)
        specs = commands(work)
        for name in args.command or list(specs):
            spec = specs[name]
            if "needs" in spec and not spec["needs"].exists():
                print(f"{name}: skipped, needs {spec['needs']} (make reproduce)")
                continue
            result = soak(name, spec, args.kills, work, rng)
            results.append(result)
            print(f"{name}: {result['kills']} kills over a {result['seconds']} s run, {result['left_partial']} left "
                  f"files, {result['files_checked']} files checked, {len(result['failures'])} failures"
                  + "".join(f"\n  {f}" for f in result["failures"]))
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
