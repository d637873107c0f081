"""The paired notebooks: in sync, without outputs, and each one runs headless on tiny parameters.

Every notebook runs through papermill (as `make reproduce` runs it) on the
sample dataset with a few training steps and one or two tiles, into a
temporary run directory, so that a broken notebook breaks `make test`. The
notebooks depend on each other like the Make stages do (03 needs 02's
autoencoder, 04-06 need 03's generator); the fixture runs each at most once.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import nbformat
import pytest

from streetlib import notebook

REPO = Path(__file__).resolve().parents[1]
NOTEBOOKS = REPO / "notebooks"

#: notebook -> the notebooks it needs first
STAGES: dict[str, tuple[str, ...]] = {
    "01_dataset": (),
    "02_autoencoder": (),
    "03_cgan": ("02_autoencoder",),
    "04_extraction": ("03_cgan",),
    "05_statistics": ("03_cgan",),
    "06_visual": ("03_cgan",),
    "07_explore": (),
}


def test_pairs_in_sync_and_without_outputs():
    problems = notebook.check_pairs(NOTEBOOKS)
    assert not problems, "\n".join(problems) + "\nrun `make sync`"


def test_check_detects_outputs_and_drift(tmp_path):
    import shutil

    shutil.copy(NOTEBOOKS / "01_dataset.ipynb", tmp_path)
    shutil.copy(NOTEBOOKS / "01_dataset.py", tmp_path)
    assert notebook.check_pairs(tmp_path) == []
    nb = nbformat.read(tmp_path / "01_dataset.ipynb", as_version=4)
    code = next(c for c in nb.cells if c.cell_type == "code")
    code.outputs = [nbformat.v4.new_output("stream", name="stdout", text="hi\n")]
    nbformat.write(nb, tmp_path / "01_dataset.ipynb")
    assert any("outputs" in p for p in notebook.check_pairs(tmp_path))
    with open(tmp_path / "01_dataset.py", "a") as f:
        f.write("\n# %%\nprint('drift')\n")
    # file times tick coarsely (a few ms): two writes in one tick have the same mtime, so make the .py newer
    newer = (tmp_path / "01_dataset.ipynb").stat().st_mtime_ns + 1_000_000_000
    os.utime(tmp_path / "01_dataset.py", ns=(newer, newer))
    assert any("differ" in p for p in notebook.check_pairs(tmp_path))
    # sync from the newer file (the .py) repairs both problems
    notebook.sync_pairs(tmp_path)
    assert notebook.check_pairs(tmp_path) == []
    assert "print('drift')" in (tmp_path / "01_dataset.ipynb").read_text()


def test_every_stage_has_a_notebook_pair():
    stems = {ipynb.stem for ipynb, py in notebook.notebook_pairs(NOTEBOOKS) if ipynb.is_file() and py.is_file()}
    assert stems <= set(STAGES), f"notebooks without a test stage: {sorted(stems - set(STAGES))}"
    assert stems >= set(STAGES), f"stages without a notebook pair: {sorted(set(STAGES) - stems)}"


def test_failing_cell_fails_the_run_and_is_reported(tmp_path, capsys):
    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {"name": notebook.KERNEL, "display_name": "Python 3", "language": "python"}
    params = nbformat.v4.new_code_cell("x = 1")
    params.metadata["tags"] = ["parameters"]
    nb.cells = [
        params,
        nbformat.v4.new_code_cell("import sys; print(sys.executable)"),
        nbformat.v4.new_code_cell("raise ValueError(f'broken on purpose {x}')"),
        nbformat.v4.new_code_cell("print('never reached')"),
    ]
    source = tmp_path / "broken.ipynb"
    nbformat.write(nb, source)
    out = tmp_path / "out" / "broken.ipynb"
    code = notebook.main(["run", str(source), str(out), "-p", "x", "7"])
    assert code == 1
    assert not out.exists(), "a failed run must not leave the stage's output (Make would think it is done)"
    failed = nbformat.read(out.with_name("broken.failed.ipynb"), as_version=4)
    printed = "".join(o.get("text", "") for c in failed.cells if c.cell_type == "code" for o in c.get("outputs", []))
    assert Path(printed.split()[0]).resolve() == Path(sys.executable).resolve(), "kernel must run the venv's interpreter"
    err = capsys.readouterr().err
    assert "raise ValueError" in err and "broken on purpose 7" in err


# --------------------------------------------------------------------------- headless runs


@pytest.fixture(scope="module")
def tiny(sample_dataset, tmp_path_factory):
    """Shared tiny parameters: the sample dataset, a fresh run directory, two tiles."""
    import yaml

    root = tmp_path_factory.mktemp("notebooks")
    # the sample profile with batches of 2 and every periodic output at step 2
    sample_profile = REPO / "configs" / "sample.yaml"
    if sample_profile.exists():  # 01_dataset needs no profile
        profile = yaml.safe_load(sample_profile.read_text())
        for phase in ("train_autoencoder", "train_cgan"):
            profile[phase].update(batch_size=2, sample_every=2, checkpoint_every=2)
        profile["train_autoencoder"]["eval_every"] = 2
        profile["loader"]["sample_tiles"] = 2
        (root / "tiny.yaml").write_text(yaml.safe_dump(profile))
    return {
        "profile": str(root / "tiny.yaml"),
        "data_dir": str(sample_dataset),
        "run_dir": str(root / "run"),
        "figures_dir": str(root / "figures"),
        "out": root / "executed",
    }


#: the tiny parameters of each notebook (a few steps, one or two tiles)
TINY_PARAMETERS: dict[str, dict] = {
    "01_dataset": {"n_tiles": 2},
    "02_autoencoder": {"steps": 2, "n_tiles": 2, "device": "cpu"},
    "03_cgan": {"steps": 2, "n_samples": 2, "n_tiles": 2, "device": "cpu"},
    "04_extraction": {"n_samples": 1, "n_tiles": 2, "device": "cpu"},
    "05_statistics": {"n_samples": 1, "n_tiles": 2, "device": "cpu"},
    "06_visual": {"n_samples": 2, "device": "cpu", "scene_bbox": "26.936,60.524,26.946,60.529"},
    "07_explore": {"bbox": "26.936,60.524,26.946,60.529", "n_layouts": 1},  # the shipped model on 0.5 km²
}

_done: dict[str, Path] = {}


def _run(name: str, tiny: dict) -> Path:
    if name in _done:
        return _done[name]
    for before in STAGES[name]:
        _run(before, tiny)
    parameters = {"data_dir": tiny["data_dir"], "figures_dir": tiny["figures_dir"], "seed": 0}
    if name == "07_explore":  # a region from the sample recipe, not the dataset
        parameters = {"figures_dir": tiny["figures_dir"], "seed": 0, "out_dir": str(tiny["out"] / "explore")}
    elif name != "01_dataset":
        parameters.update(profile=tiny["profile"], run_dir=tiny["run_dir"])
    parameters.update(TINY_PARAMETERS[name])
    out = tiny["out"] / f"{name}.ipynb"
    notebook.run_notebook(NOTEBOOKS / f"{name}.ipynb", out, parameters, cwd=REPO)
    _done[name] = out
    return out


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(STAGES))
def test_notebook_runs_headless(name, tiny):
    out = _run(name, tiny)
    nb = nbformat.read(out, as_version=4)
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []) if o.output_type == "error"]
    assert not errors
    images = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []) if "image/png" in o.get("data", {})]
    assert images, f"{name} displayed no figure"
    figures = sorted(Path(tiny["figures_dir"]).glob(f"{name}_*.png"))
    assert figures, f"{name} wrote no figure named {name}_*.png"
    for png in figures:
        assert png.with_suffix(".pdf").exists()
    if name == "07_explore":  # the app's Export ran headless
        assert (tiny["out"] / "explore" / "design_00.gpkg").is_file()


@pytest.mark.slow
def test_report_from_executed_notebooks(tiny, tmp_path):
    if "01_dataset" not in _done:
        _run("01_dataset", tiny)
    executed = sorted(_done.values())
    html = notebook.build_report([*executed, tmp_path / "99_missing.ipynb"], tmp_path / "report.html")
    text = html.read_text()
    assert "data:image/png;base64" in text
    assert "99_missing.ipynb" in text  # listed as not run
    assert "from streetlib" not in text  # inputs hidden


def test_publish_docs_downscales(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from PIL import Image

    fig, ax = plt.subplots(figsize=(12, 3))
    ax.plot([0, 1], [0, 1])
    fig.savefig(tmp_path / "wide.png", dpi=150)
    plt.close(fig)
    written = notebook.publish_docs(tmp_path, tmp_path / "docs", ["wide", "absent"], width=400)
    assert [p.name for p in written] == ["wide.png"]
    with Image.open(written[0]) as image:
        assert image.width == 400


def test_parameters_cell_names_are_documented():
    """Each notebook's parameters cell sets only plain literals papermill can override."""
    import ast

    import jupytext

    for _, py in notebook.notebook_pairs(NOTEBOOKS):
        nb = jupytext.read(py)
        cell = next(c for c in nb.cells if "parameters" in c.get("metadata", {}).get("tags", []))
        tree = ast.parse(cell.source)
        for node in tree.body:
            assert isinstance(node, ast.Assign), f"{py.name}: parameters cell must hold assignments only"
            ast.literal_eval(node.value)
        names = {t.id for node in tree.body for t in node.targets}
        assert "seed" in names and "figures_dir" in names, f"{py.name}: parameters {sorted(names)}"
        # papermill must read every line of the cell (a comment it cannot parse hides the parameter)
        import papermill

        inspected = papermill.inspect_notebook(str(py.with_suffix(".ipynb")))
        assert set(inspected) == names, f"{py.name}: papermill sees {sorted(inspected)}, the cell sets {sorted(names)}"
        json.dumps(sorted(names))


def test_make_reproduce_plans_the_seven_stages(tmp_path):
    """`make -n reproduce` into an empty output folder runs all seven notebooks, training in 02 and 03
    (planned through reproduce-unlocked, what reproduce runs once it holds the tree's lock, so that a
    reproduce running in this tree does not fail the test)."""
    import shutil
    import subprocess

    if shutil.which("make") is None:
        pytest.skip("make not installed")
    out = tmp_path / "nb"
    plan = subprocess.run(
        ["make", "-n", "-o", ".venv/.installed", "reproduce-unlocked", f"NB_OUT={out}", f"RUN_DIR={tmp_path / 'run'}"],
        cwd=REPO, capture_output=True, text=True, check=True,
    ).stdout
    runs = [line for line in plan.splitlines() if "streetlib.notebook run" in line]
    assert [line.split()[4] for line in runs] == [f"notebooks/{name}.ipynb" for name in sorted(STAGES)]
    assert "-p train True" in runs[1] and "-p train True" in runs[2]
    assert all(f"{out}/" in line for line in runs)
