"""Recipe validation: one clear line per mistake, naming the key or the path."""

from __future__ import annotations

import pytest

from streetlib.errors import StreetlibError
from streetlib.recipe import PAPER_HIGHWAY_TYPES, load_recipe


def write(tmp_path, text):
    path = tmp_path / "recipe.yaml"
    path.write_text(text)
    return path


def test_sample_recipe_loads_and_resolves_package_files(repo=None):
    from tests.conftest import REPO

    recipe = load_recipe(REPO / "data_recipes" / "sample.yaml")
    assert recipe.tile_size_px == 128 and recipe.resolution_m == 5.0
    assert recipe.highway_types == PAPER_HIGHWAY_TYPES
    assert all(area.osm.endswith(".osm.pbf") for area in recipe.areas)


def test_relative_paths_resolve_against_the_recipe(tmp_path, tiny_osm_xml):
    recipe = load_recipe(write(tmp_path, "name: t\nareas:\n  - name: a\n    osm: tiny.osm\n"))
    assert recipe.areas[0].osm == str(tiny_osm_xml)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("name: t\nareas: [{name: a, osm: tiny.osm}]\ntile_sise_px: 64\n", "unknown key 'tile_sise_px'"),
        ("name: t\nareas: [{name: a, osmm: tiny.osm}]\n", "unknown key 'areas[0].osmm'"),
        ("name: t\nareas: [{name: a, osm: tiny.osm}]\ntile_size_px: big\n", "'tile_size_px' must be an integer"),
        ("name: t\nareas: [{name: a, osm: tiny.osm}]\nresolution_m: [5]\n", "'resolution_m' must be a number"),
        ("name: t\nareas: [{name: a, osm: tiny.osm}]\ntile_size_px: 100\n", "multiple of 8"),
        ("name: t\nareas: [{name: a, osm: tiny.osm}]\nsplit: {method: random}\n", "'split.method' must be one of"),
        ("name: t\nareas: [{name: a, osm: tiny.osm}]\nsplit: {method: areas, test_areas: [b]}\n", "needs test_areas"),
        ("name: t\nareas: [{name: a, osm: tiny.osm}]\nsplit: {method: areas, test_areas: [a]}\n", "some but not all"),
        ("name: t\nareas: [{name: a, osm: tiny.osm}, {name: b, osm: tiny.osm}]\n"
         "split: {method: areas, test_areas: [a], validation_areas: [a]}\n", "also test ['a']"),
        ("name: t\nareas: [{name: a, osm: tiny.osm}]\nsplit: {validation_areas: [a]}\n", "needs split method 'areas'"),
        ("name: t\nareas: [{name: a, osm: tiny.osm}]\nbuilt_up_reach_m: -1\n", "built_up_reach_m must be >= 0"),
        ("name: t\nareas: [{name: a, osm: missing.pbf}]\n", "areas[0].osm: file not found"),
        ("name: t\nareas: [{name: a, bbox: [10, 5, 9, 6]}]\n", "bbox must be (west, south, east, north)"),
        ("name: t\nareas: [{name: a}]\n", "needs 'osm', 'place' or 'bbox'"),
        ("areas: [{name: a, osm: tiny.osm}]\n", "missing required key 'name'"),
        ("name: t\nareas: [{name: a, osm: tiny.osm}\n", "not valid YAML"),
        ("name: t\nareas: [{name: a, osm: pkg:nonexistent_pkg_xyz/data.pbf}]\n", "not installed"),
    ],
)
def test_bad_recipes_fail_with_one_line_naming_the_problem(tmp_path, tiny_osm_xml, text, message):
    with pytest.raises(StreetlibError) as error:
        load_recipe(write(tmp_path, text))
    assert message in str(error.value)
    assert "\n" not in str(error.value)
    assert "recipe.yaml" in str(error.value)


def test_missing_recipe_file(tmp_path):
    with pytest.raises(StreetlibError, match="recipe file not found"):
        load_recipe(tmp_path / "nope.yaml")
