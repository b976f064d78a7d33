"""Every kind of bad spec gets one clear error naming the file and the field."""

import copy
import json
import subprocess
import sys
from pathlib import Path

import pytest

from cograsp_ms.paths import ASSET_DIR
from cograsp_ms.specs import SpecError, load_object, load_scene

OBJECT = json.loads((ASSET_DIR / "objects" / "rect_panel.json").read_text())
SCENE = json.loads((ASSET_DIR / "scenes" / "lab.json").read_text())


def write(tmp_path, data, name="spec.json") -> Path:
    path = tmp_path / name
    path.write_text(json.dumps(data) if not isinstance(data, str) else data)
    return path


def spec_error(tmp_path, template, loader, edit) -> str:
    """The one-line error of loading `template` after `edit`; it must start with the file."""
    data = copy.deepcopy(template)
    edit(data)
    path = write(tmp_path, data)
    with pytest.raises(SpecError) as err:
        loader(path)
    message = str(err.value)
    assert message.startswith(str(path)) and "\n" not in message
    return message


def object_error(tmp_path, edit) -> str:
    return spec_error(tmp_path, OBJECT, load_object, edit)


def scene_error(tmp_path, edit) -> str:
    return spec_error(tmp_path, SCENE, load_scene, edit)


def test_shipped_specs_load():
    for kind, loader in (("objects", load_object), ("scenes", load_scene)):
        for path in (ASSET_DIR / kind).glob("*.json"):
            loader(path.stem)


def test_carried_outline_is_one_polygon(tmp_path):
    """Handles stand on the panel, so panel and handles are one outline (the dense check
    takes its exterior); a handle just 2 mm onto the panel counts."""
    from cograsp_ms.scenario import Scenario

    for path in (ASSET_DIR / "objects").glob("*.json"):
        assert Scenario.load("train_a", path.stem, 0, 0).carried_outline.geom_type == "Polygon", path.stem
    data = copy.deepcopy(OBJECT)
    data["handles"][1]["position"] = [0.0, -0.3 - 0.013]  # radius 15 mm: 2 mm on the panel
    edge = write(tmp_path, data, "edge.json")
    assert Scenario.load("train_a", str(edge), 0, 0).carried_outline.geom_type == "Polygon"


def test_missing_field(tmp_path):
    assert "thickness: missing field" in object_error(tmp_path, lambda d: d.pop("thickness"))


def test_wrong_type(tmp_path):
    assert "mass: expected a number" in object_error(tmp_path, lambda d: d.update(mass="heavy"))


def test_non_finite_number(tmp_path):
    path = write(tmp_path, json.dumps(OBJECT).replace('"thickness": 0.02', '"thickness": NaN'))
    with pytest.raises(SpecError, match="thickness: expected a finite number"):
        load_object(path)


def test_too_few_vertices(tmp_path):
    assert "polygon: a polygon needs at least 3 vertices" in object_error(tmp_path, lambda d: d.update(polygon=[[0, 0], [1, 0]]))


def test_self_intersecting_polygon(tmp_path):
    bowtie = [[0, 0], [1, 1], [1, 0], [0, 1]]
    assert "polygon: polygon is self-intersecting" in object_error(tmp_path, lambda d: d.update(polygon=bowtie))


def test_clockwise_polygon(tmp_path):
    assert "counter-clockwise" in object_error(tmp_path, lambda d: d.update(polygon=d["polygon"][::-1]))


def test_handle_off_the_perimeter(tmp_path):
    message = object_error(tmp_path, lambda d: d["handles"][3].update(position=[0.0, 0.0]))
    assert "handles[3].position" in message and "boundary" in message


def test_duplicate_handles(tmp_path):
    message = object_error(tmp_path, lambda d: d["handles"].append(copy.deepcopy(d["handles"][0])))
    assert "handles[10].position: duplicates handles[0]" in message


def test_too_heavy(tmp_path):
    assert "mass: 1.6 kg exceeds the payload of 3 arms (1.5 kg)" in object_error(tmp_path, lambda d: d.update(mass=1.6))


def test_an_object_for_three_robots_needs_three_handles(tmp_path):
    message = object_error(tmp_path, lambda d: d.update(mass=1.2, handles=d["handles"][:2]))
    assert "handles: a 1.2 kg object needs 3 robots, so at least 3 handles, got 2" in message


def test_table_overlapping_wall(tmp_path):
    message = scene_error(tmp_path, lambda d: d["tables"][0].update(centre=[3.9, 1.0]))
    assert "tables[0].centre: table overlaps a wall" in message


def test_table_outside_bounds(tmp_path):
    message = scene_error(tmp_path, lambda d: d["tables"][0].update(centre=[9.0, 2.0]))
    assert "tables[0].centre: table lies (partly) outside the bounds" in message


def test_no_free_room_across_the_corridor(tmp_path):
    def occupy_other_side(d):
        d["tables"].append({"centre": [6.0, 2.0], "yaw": 0.0, "size": [0.8, 0.6], "height": 0.28})

    assert "no free room on the other side" in scene_error(tmp_path, occupy_other_side)


def test_not_json(tmp_path):
    path = write(tmp_path, "{not json")
    with pytest.raises(SpecError, match="not valid JSON"):
        load_scene(path)


def test_unknown_name():
    with pytest.raises(SpecError, match="unknown scene name"):
        load_scene("no_such_scene")


def test_cli_reports_bad_spec_with_exit_code_2(tmp_path):
    data = copy.deepcopy(OBJECT)
    data["handles"][0]["radius"] = -1
    bad = write(tmp_path, data, "bad_object.json")
    out_png = tmp_path / "show.png"
    cli = Path(sys.executable).with_name("cograsp")
    run = subprocess.run([str(cli), "show", "--scene", "lab", "--object", str(bad), "--out", str(out_png)], capture_output=True, text=True)
    assert run.returncode == 2
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and str(bad) in lines[0] and "handles[0].radius" in lines[0]
    assert not out_png.exists()
