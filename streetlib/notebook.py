"""Helpers for the paired notebooks in ``notebooks/`` and the Makefile that runs them.

Notebooks are thin drivers of :mod:`streetlib` (their figures come from
:mod:`streetlib.plot`); the tooling around them lives here:

* :func:`from_repository` -- work from the repository root, where the parameters' paths
  start, also when JupyterLab starts the kernel in ``notebooks/``;
* :func:`show` -- save a figure to ``figures/`` (PNG + PDF) and display it inline,
  whatever the matplotlib backend (the Makefile exports ``MPLBACKEND=Agg``);
* :func:`check_pairs` / :func:`sync_pairs` -- keep ``NN_name.ipynb`` and its
  jupytext percent twin ``NN_name.py`` in sync, ``.ipynb`` without outputs;
* :func:`run_notebook` -- papermill one notebook atomically: the output notebook
  appears only when every cell ran; a failing run leaves ``NAME.failed.ipynb``
  and reports the failing cell and its error;
* :func:`build_report` -- executed notebooks -> one HTML page, code hidden;
* :func:`publish_docs` -- small PNG copies of chosen figures for ``docs/``.

Command line (used by the Makefile)::

    python -m streetlib.notebook check  [NOTEBOOK_DIR]
    python -m streetlib.notebook sync   [NOTEBOOK_DIR]
    python -m streetlib.notebook run    INPUT.ipynb OUTPUT.ipynb [-p NAME VALUE]...
    python -m streetlib.notebook report OUTPUT.html EXECUTED.ipynb...
    python -m streetlib.notebook docs   FIGURES_DIR DOCS_DIR [--width PX] NAME...
"""

from __future__ import annotations

import argparse
import copy
import os
import sys
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from streetlib.atomic import atomic_path, write_text_atomic
from streetlib.tileset import spread  # noqa: F401  (the notebooks pick tiles and files with it)

__all__ = [
    "KERNEL",
    "build_report",
    "from_repository",
    "spread",
    "check_pairs",
    "notebook_pairs",
    "publish_docs",
    "run_notebook",
    "show",
    "show_table",
    "sync_pairs",
]

#: the kernel every notebook runs on; jupyter_client starts it with the running interpreter
KERNEL = "python3"
#: jupytext format of the text twin
TEXT_FORMAT = "py:percent"


# --------------------------------------------------------------------------- inside a notebook


def from_repository() -> Path:
    """Change to the repository root when the kernel runs in its ``notebooks/`` folder; returns the cwd.

    A notebook's paths (``data/sample``, ``runs/sample``) are relative to the root, where ``make``
    and papermill run it; JupyterLab starts each kernel in the notebook's own folder.
    """
    here = Path.cwd()
    if here.name == "notebooks" and (here.parent / "Makefile").is_file() and (here.parent / "streetlib").is_dir():
        os.chdir(here.parent)
    return Path.cwd()


def show(fig, name: str | None = None, *, figures_dir: str | Path | None = "figures", dpi: int = 150) -> None:
    """Save ``fig`` as ``figures_dir/name.png`` and ``.pdf``, display it inline, close it.

    With ``name`` or ``figures_dir`` None the figure is only displayed. The PNG
    that is displayed is the one written, so the notebook, the HTML report and
    ``figures/`` show the same picture.
    """
    import io

    import matplotlib.pyplot as plt

    from streetlib.plot import save_figure

    written: list[Path] = []
    if name is not None and figures_dir is not None:
        written = save_figure(fig, Path(figures_dir) / name, dpi=dpi)
        data = written[0].read_bytes()
    else:
        buffer = io.BytesIO()
        fig.savefig(buffer, format="png", dpi=dpi, bbox_inches="tight")
        data = buffer.getvalue()
    plt.close(fig)
    _display_png(data)


def show_table(table, *, caption: str | None = None, precision: int = 3) -> None:
    """Display a DataFrame (rounded floats) in a notebook, with an optional bold caption."""
    try:
        from IPython.display import Markdown, display
    except ImportError:  # pragma: no cover - outside IPython
        print(table)
        return
    if caption:
        display(Markdown(f"**{caption}**"))
    display(table.round(precision) if hasattr(table, "round") else table)


def _display_png(data: bytes) -> None:
    try:
        from IPython import get_ipython
        from IPython.display import Image, display
    except ImportError:  # pragma: no cover
        return
    if get_ipython() is not None:
        display(Image(data=data, format="png"))


# --------------------------------------------------------------------------- pairs


def notebook_pairs(directory: str | Path = "notebooks") -> list[tuple[Path, Path]]:
    """``(ipynb, py)`` for every notebook stem in ``directory`` (either file may be missing)."""
    directory = Path(directory)
    stems = sorted({p.stem for p in directory.glob("[0-9][0-9]_*.ipynb")} | {p.stem for p in directory.glob("[0-9][0-9]_*.py")})
    return [(directory / f"{s}.ipynb", directory / f"{s}.py") for s in stems]


def _cells(nb) -> list[tuple[str, str, tuple[str, ...]]]:
    return [
        (c.cell_type, c.source.strip(), tuple(sorted(c.get("metadata", {}).get("tags", []))))
        for c in nb.cells
    ]


def _has_outputs(nb) -> list[int]:
    return [
        i
        for i, c in enumerate(nb.cells)
        if c.cell_type == "code" and (c.get("outputs") or c.get("execution_count") is not None)
    ]


def check_pairs(directory: str | Path = "notebooks") -> list[str]:
    """Problems with the notebook pairs in ``directory``; an empty list means all is well.

    A problem is: a stem with only one of the two files, an ``.ipynb`` whose
    code cells carry outputs or execution counts, a pair whose cells (type,
    source, tags) differ, or a notebook without exactly one ``parameters`` cell.
    """
    import jupytext

    problems = []
    pairs = notebook_pairs(directory)
    if not pairs:
        problems.append(f"no notebooks in {directory}")
    for ipynb, py in pairs:
        if not ipynb.exists() or not py.exists():
            missing = ipynb if not ipynb.exists() else py
            problems.append(f"{missing}: missing (run `make sync`)")
            continue
        nb_ipynb = jupytext.read(ipynb)
        nb_py = jupytext.read(py, fmt=TEXT_FORMAT)
        dirty = _has_outputs(nb_ipynb)
        if dirty:
            problems.append(f"{ipynb}: outputs in cells {dirty} (run `make sync`)")
        a, b = _cells(nb_ipynb), _cells(nb_py)
        if a != b:
            where = next((i for i, (x, y) in enumerate(zip(a, b)) if x != y), min(len(a), len(b)))
            problems.append(f"{ipynb} and {py.name} differ from cell {where} on (run `make sync`)")
        tagged = [i for i, c in enumerate(nb_py.cells) if "parameters" in c.get("metadata", {}).get("tags", [])]
        if len(tagged) != 1:
            problems.append(f"{py}: {len(tagged)} cells tagged 'parameters', need exactly 1")
    return problems


def _strip(nb):
    import hashlib

    nb = copy.deepcopy(nb)
    for i, cell in enumerate(nb.cells):
        # ids from position and content, so syncing from the .py (which has none) changes nothing
        cell["id"] = hashlib.sha1(f"{i}:{cell.cell_type}:{cell.source}".encode()).hexdigest()[:8]
        if cell.cell_type == "code":
            cell.outputs = []
            cell.execution_count = None
        cell.get("metadata", {}).pop("papermill", None)
        cell.get("metadata", {}).pop("execution", None)
    for key in ("papermill", "widgets"):
        nb.metadata.pop(key, None)
    return nb


def sync_pairs(directory: str | Path = "notebooks") -> list[Path]:
    """Bring each pair in sync from its newer file and strip the ``.ipynb`` outputs.

    The inputs come from whichever file of the pair was modified last (so an
    edit in Jupyter or in a text editor both win); both files are rewritten
    only when their content changes. Returns the files written.
    """
    import jupytext
    from jupytext.config import load_jupytext_config

    # jupytext.toml (found upwards from the directory) decides the text header, as for `jupytext --sync`
    config = load_jupytext_config(str(Path(directory).resolve()))
    written = []
    for ipynb, py in notebook_pairs(directory):
        sources = [p for p in (ipynb, py) if p.exists()]
        newest = max(sources, key=lambda p: p.stat().st_mtime_ns)
        nb = jupytext.read(newest, fmt=TEXT_FORMAT if newest.suffix == ".py" else None)
        nb = _strip(nb)
        nb.metadata.setdefault("kernelspec", {"name": KERNEL, "display_name": "Python 3 (ipykernel)", "language": "python"})
        nb.metadata.setdefault("jupytext", {})["formats"] = f"ipynb,{TEXT_FORMAT}"
        for path, fmt in ((ipynb, "ipynb"), (py, TEXT_FORMAT)):
            text = jupytext.writes(nb, fmt=fmt, config=config)
            if not text.endswith("\n"):
                text += "\n"
            if not path.exists() or path.read_text() != text:
                write_text_atomic(path, text)  # a kill mid-write must not truncate someone's notebook
                written.append(path)
    return written


# --------------------------------------------------------------------------- running


def run_notebook(
    input_path: str | Path,
    output_path: str | Path,
    parameters: Mapping[str, Any] | None = None,
    *,
    cwd: str | Path | None = None,
    log_output: bool = False,
    timeout_s: float | None = None,
) -> Path:
    """Execute ``input_path`` with papermill into ``output_path``, atomically.

    The executed notebook is written to a temporary file and renamed on
    success, so a file at ``output_path`` always means a complete run (Make
    relies on it). On failure the partial notebook is kept as
    ``NAME.failed.ipynb`` beside ``output_path`` and papermill's
    ``PapermillExecutionError`` (failing cell, exception, traceback) is raised.
    """
    import papermill

    input_path, output_path = Path(input_path), Path(output_path)
    failed = output_path.with_name(f"{output_path.stem}.failed.ipynb")
    failed.unlink(missing_ok=True)
    with atomic_path(output_path) as partial:
        try:
            papermill.execute_notebook(
                str(input_path),
                str(partial),
                parameters=dict(parameters or {}),
                kernel_name=KERNEL,
                cwd=str(cwd) if cwd is not None else None,
                log_output=log_output,
                progress_bar=False,
                execution_timeout=timeout_s,
            )
        except BaseException:
            if partial.exists():  # kept for reading: it shows the failing cell
                os.replace(partial, failed)
            raise
    return output_path


def _parse_value(text: str) -> Any:
    import yaml

    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


# --------------------------------------------------------------------------- report and docs


def build_report(notebooks: Sequence[str | Path], output: str | Path, *, title: str = "streetlib: reproduction report") -> Path:
    """Concatenate executed notebooks into one HTML page with code cells hidden.

    Markdown, figures, tables and printed text are kept; papermill's injected
    parameter cells are dropped. Notebooks that do not exist are listed as
    missing at the top.
    """
    import nbformat
    from nbconvert import HTMLExporter

    merged = nbformat.v4.new_notebook()
    merged.metadata["kernelspec"] = {"name": KERNEL, "display_name": "Python 3", "language": "python"}
    merged.metadata["language_info"] = {"name": "python"}
    merged.metadata["title"] = title
    present = [Path(p) for p in notebooks if Path(p).exists()]
    missing = [str(p) for p in notebooks if not Path(p).exists()]
    intro = f"# {title}\n\nExecuted notebooks: " + ", ".join(f"`{p.name}`" for p in present)
    if missing:
        intro += "\n\n**Not run yet:** " + ", ".join(f"`{m}`" for m in missing)
    merged.cells.append(nbformat.v4.new_markdown_cell(intro))
    for path in present:
        nb = nbformat.read(path, as_version=4)
        for cell in nb.cells:
            tags = cell.get("metadata", {}).get("tags", [])
            if "injected-parameters" in tags:
                continue
            if cell.cell_type == "code":
                cell.outputs = [o for o in cell.get("outputs", []) if not _is_noise(o)]
            merged.cells.append(cell)
    exporter = HTMLExporter(template_name="lab")
    exporter.exclude_input = True
    exporter.exclude_input_prompt = True
    exporter.exclude_output_prompt = True
    body, _ = exporter.from_notebook_node(merged)
    output = Path(output)
    write_text_atomic(output, body)
    return output


#: stderr lines that say nothing to a reader of the report
_NOISE = ("TqdmWarning: IProgress not found", "from .autonotebook import tqdm as notebook_tqdm")


def _is_noise(output) -> bool:
    if output.get("output_type") != "stream" or output.get("name") != "stderr":
        return False
    lines = [line for line in output.get("text", "").splitlines() if line.strip()]
    return bool(lines) and all(any(n in line for n in _NOISE) for line in lines)


def publish_docs(figures_dir: str | Path, docs_dir: str | Path, names: Iterable[str], *, width: int = 900) -> list[Path]:
    """Copy ``figures_dir/NAME.png`` to ``docs_dir/NAME.png`` at most ``width`` px wide.

    Missing figures are skipped (with a message on stderr). Returns the files written.
    """
    from PIL import Image

    figures_dir, docs_dir = Path(figures_dir), Path(docs_dir)
    docs_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for name in names:
        source = figures_dir / f"{name}.png"
        if not source.exists():
            print(f"publish_docs: {source} missing, skipped", file=sys.stderr)
            continue
        with Image.open(source) as image:
            image = image.convert("RGB")
            if image.width > width:
                image = image.resize((width, round(image.height * width / image.width)), Image.LANCZOS)
            target = docs_dir / f"{name}.png"
            # a 256-colour palette keeps figures (flat colours, text) sharp at a fraction of the size
            image.quantize(colors=256, method=Image.Quantize.FASTOCTREE).save(target, optimize=True)
        written.append(target)
    return written


# --------------------------------------------------------------------------- command line


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m streetlib.notebook", description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("check", help="fail if a pair is out of sync or an .ipynb has outputs")
    p.add_argument("directory", nargs="?", default="notebooks")
    p = sub.add_parser("sync", help="sync pairs from the newer file and strip outputs")
    p.add_argument("directory", nargs="?", default="notebooks")
    p = sub.add_parser("run", help="papermill one notebook atomically")
    p.add_argument("input")
    p.add_argument("output")
    p.add_argument("-p", "--parameter", nargs=2, action="append", default=[], metavar=("NAME", "VALUE"))
    p.add_argument("--log-output", action="store_true", help="stream cell output while running")
    p = sub.add_parser("report", help="executed notebooks -> one HTML page, code hidden")
    p.add_argument("output")
    p.add_argument("notebooks", nargs="+")
    p = sub.add_parser("docs", help="small PNG copies of figures for docs/")
    p.add_argument("figures_dir")
    p.add_argument("docs_dir")
    p.add_argument("names", nargs="+")
    p.add_argument("--width", type=int, default=900)
    args = parser.parse_args(argv)

    if args.command == "check":
        problems = check_pairs(args.directory)
        for problem in problems:
            print(problem, file=sys.stderr)
        return 1 if problems else 0
    if args.command == "sync":
        for path in sync_pairs(args.directory):
            print(f"wrote {path}")
        problems = check_pairs(args.directory)
        for problem in problems:
            print(problem, file=sys.stderr)
        return 1 if problems else 0
    if args.command == "run":
        import papermill

        parameters = {name: _parse_value(value) for name, value in args.parameter}
        print(f"papermill {args.input} -> {args.output} {parameters}", file=sys.stderr, flush=True)
        try:
            run_notebook(args.input, args.output, parameters, log_output=args.log_output)
        except papermill.PapermillExecutionError as error:
            failed = Path(args.output).with_name(f"{Path(args.output).stem}.failed.ipynb")
            print(f"\n{args.input} failed in cell {error.exec_count} (executed notebook: {failed})", file=sys.stderr)
            print("--- cell ---\n" + str(error.source).strip(), file=sys.stderr)
            print(f"--- error ---\n{error.ename}: {error.evalue}", file=sys.stderr)
            print("\n".join(error.traceback), file=sys.stderr)
            return 1
        return 0
    if args.command == "report":
        print(f"wrote {build_report(args.notebooks, args.output)}")
        return 0
    if args.command == "docs":
        for path in publish_docs(args.figures_dir, args.docs_dir, args.names, width=args.width):
            print(f"wrote {path}")
        return 0
    return 2  # pragma: no cover


if __name__ == "__main__":
    sys.exit(main())
