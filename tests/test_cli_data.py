"""``streetlib data build`` / ``data show``: summaries, figures and one-line errors."""

from __future__ import annotations

import subprocess
import sys

import pytest

from streetlib.cli import main


def test_console_script_reports_a_bad_recipe_in_one_line(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nareas: [{name: a, osm: nowhere.osm.pbf}]\n")
    result = subprocess.run(
        [sys.executable, "-m", "streetlib.cli", "data", "build", str(bad), "--out", str(tmp_path / "o")],
        capture_output=True, text=True,
    )
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "areas[0].osm: file not found" in lines[0] and "nowhere.osm.pbf" in lines[0]
    assert not (tmp_path / "o" / "manifest.json").exists()


def test_build_prints_a_one_line_summary_and_show_writes_png_and_pdf(tmp_path, tiny_osm_xml, capsys):
    recipe = tmp_path / "r.yaml"
    recipe.write_text("name: tiny\ntile_size_px: 64\nareas: [{name: a, osm: tiny.osm}]\n")
    out = tmp_path / "ds"
    assert main(["data", "build", str(recipe), "--out", str(out), "--quiet"]) == 0
    printed = capsys.readouterr().out.strip().splitlines()
    assert printed[-1].startswith(f"{len(list((out / 'tiles').iterdir()))} tiles (")
    assert "elevation:missing" in printed[-1] and "warning: area a: no DEM" in printed[0]
    assert main(["data", "show", str(out), "--out", str(tmp_path / "fig" / "tiles.png"), "--tiles", "2"]) == 0
    assert (tmp_path / "fig" / "tiles.png").stat().st_size > 10_000
    assert (tmp_path / "fig" / "tiles.pdf").is_file()


def test_show_on_a_directory_that_is_not_a_dataset(tmp_path, capsys):
    assert main(["data", "show", str(tmp_path), "--out", str(tmp_path / "x.png")]) == 2
    assert "not a complete streetlib dataset" in capsys.readouterr().err


def test_help_lists_the_commands(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    assert "data" in capsys.readouterr().out


def test_build_can_hold_out_whole_areas(tmp_path, tiny_osm_xml, capsys):
    import json

    recipe = tmp_path / "r.yaml"
    recipe.write_text("name: tiny\ntile_size_px: 64\nareas: [{name: a, osm: tiny.osm}, {name: b, osm: tiny.osm}]\n")
    out = tmp_path / "ds"
    assert main(["data", "build", str(recipe), "--out", str(out), "--quiet", "--hold-out", "b"]) == 0
    tiles = json.loads((out / "manifest.json").read_text())["tiles"]
    assert {t["split"] for t in tiles if t["area"] == "b"} == {"test"}
    assert {t["split"] for t in tiles if t["area"] == "a"} == {"train"}
    capsys.readouterr()
    assert main(["data", "build", str(recipe), "--out", str(tmp_path / "x"), "--quiet", "--hold-out", "c"]) == 2
    error = capsys.readouterr().err.strip().splitlines()
    assert len(error) == 1 and "--hold-out" in error[0] and "test_areas" in error[0]
