import copy
import json

import numpy as np
import pytest

from assemblyzoo.cli import main
from assemblyzoo.envs.wing.custom_cell import cell_from_dict, cell_to_dict, load_cell
from assemblyzoo.envs.wing.export import check_schedule_dict
from assemblyzoo.envs.wing.geometry import wing_cell
from assemblyzoo.errors import CellSchemaError, ScenarioError

BASE = cell_to_dict(wing_cell(4))


def _with(mutate):
    doc = copy.deepcopy(BASE)
    mutate(doc)
    return doc


@pytest.mark.parametrize("mutate, field", [
    (lambda d: d["holes"][2].pop("x"), "holes[2]"),
    (lambda d: d["holes"][2].update(service_time="30"), "holes[2].service_time"),
    (lambda d: d["holes"][2].update(service_time=-3.0), "holes[2].service_time"),
    (lambda d: d["holes"][2].update(x=float("nan")), "holes[2].x"),
    (lambda d: d["holes"][2].update(drill="fast"), "holes[2]"),
    (lambda d: d.update(colour="red"), "(root)"),
    (lambda d: d["holes"][2].update(tool="1 in"), "holes[2].tool"),
    (lambda d: d["holes"][3].update(id=d["holes"][2]["id"]), "holes[3].id"),
    (lambda d: d["robots"][1].update(side="bottom"), "robots"),
    (lambda d: d["robots"][0].update(reach=0), "robots[0].reach"),
    (lambda d: d["robots"][0].update(base=[1.0]), "robots[0].base"),
    (lambda d: d.update(holes=[]), "holes"),
])
def test_custom_cell__bad_file_is_rejected_naming_the_field(mutate, field):
    with pytest.raises(CellSchemaError) as e:
        cell_from_dict(_with(mutate))
    assert e.value.field == field


def test_custom_cell__round_trips_the_mock_wing():
    cell = cell_from_dict(copy.deepcopy(BASE))
    ref = wing_cell(4)
    assert np.array_equal(cell.hole_id, ref.hole_id) and np.allclose(cell.x, ref.x)
    assert [r.name for r in cell.robots] == [r.name for r in ref.robots]


def test_custom_cell__not_json_is_an_error(tmp_path):
    p = tmp_path / "cell.json"
    p.write_text("holes: []")
    with pytest.raises(CellSchemaError, match="not valid JSON"):
        load_cell(p)


def test_custom_cell__schedules_from_the_cli(tmp_path):
    small = copy.deepcopy(BASE)
    small["name"] = "sparse-wing"
    small["holes"] = small["holes"][::5]
    src = tmp_path / "cell.json"
    src.write_text(json.dumps(small))
    out = tmp_path / "sched.json"
    assert main(["schedule", "wing", "--cell-file", str(src), "--seed", "1", "--out",
                 str(out)]) == 0
    doc = json.loads(out.read_text())
    report = check_schedule_dict(doc)
    assert report["holes_missing"] == [] and report["separation_violations"] == 0
    assert len(doc["cell"]["holes"]) == len(small["holes"])


def test_custom_cell__unschedulable_layout_names_the_constraint(tmp_path):
    short = copy.deepcopy(BASE)
    short["holes"] = [h for h in short["holes"] if h["x"] <= 20.0]
    src = tmp_path / "cell.json"
    src.write_text(json.dumps(short))
    with pytest.raises(ScenarioError, match="Constraint"):  # --debug: the error itself
        main(["--debug", "schedule", "wing", "--cell-file", str(src), "--out",
              str(tmp_path / "s.json")])
