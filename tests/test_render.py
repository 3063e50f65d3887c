"""Rendering (docs/scenes.md#rendering): RGB arrays of both cells, PNG output, the CLI, the no-GL
error."""

from __future__ import annotations

import dataclasses
import json
import struct
import zlib

import numpy as np
import pytest

from assemblyzoo.cli import main
from assemblyzoo.envs import rendering
from assemblyzoo.envs.chair import viewer as chair_viewer
from assemblyzoo.envs.wing import viewer as wing_viewer
from assemblyzoo.envs.wing.geometry import wing_cell


def read_png(path) -> np.ndarray:
    """Decode the PNGs that ``write_png`` writes (8-bit RGB, filter 0)."""
    raw = open(path, "rb").read()
    assert raw[:8] == b"\x89PNG\r\n\x1a\n"
    w, h = struct.unpack(">II", raw[16:24])
    data, pos = b"", 8
    while pos < len(raw):
        n = struct.unpack(">I", raw[pos:pos + 4])[0]
        if raw[pos + 4:pos + 8] == b"IDAT":
            data += raw[pos + 8:pos + 8 + n]
        pos += 12 + n
    rows = np.frombuffer(zlib.decompress(data), dtype=np.uint8).reshape(h, 1 + 3 * w)
    assert np.all(rows[:, 0] == 0)
    return rows[:, 1:].reshape(h, w, 3)


def assert_picture(img: np.ndarray, h: int, w: int) -> None:
    assert img.dtype == np.uint8 and img.shape == (h, w, 3)
    assert img.std() > 10.0  # not blank
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 50


def test_wing_render__is_a_non_blank_rgb_array():
    assert_picture(wing_viewer.render(width=160, height=120), 120, 160)


def test_chair_render__is_a_non_blank_rgb_array_and_differs_between_operations():
    home = chair_viewer.render("chair", width=160, height=120)
    done = chair_viewer.render("chair", op=-1, width=160, height=120,
                               rng=np.random.default_rng(0))
    assert_picture(home, 120, 160)
    assert_picture(done, 120, 160)
    assert np.abs(home.astype(int) - done.astype(int)).mean() > 1.0


def test_write_png__round_trips(tmp_path):
    img = np.random.default_rng(0).integers(0, 256, size=(7, 5, 3), dtype=np.uint8)
    rendering.write_png(str(tmp_path / "x.png"), img)
    assert np.array_equal(read_png(tmp_path / "x.png"), img)
    with pytest.raises(ValueError):
        rendering.write_png(str(tmp_path / "y.png"), img[..., 0])


@pytest.mark.parametrize("cell", ["wing", "chair", "stairs-2", "grid-1"])
def test_cli_render__writes_a_png(tmp_path, cell):
    out = tmp_path / f"{cell}.png"
    argv = ["render", cell, "--width", "96", "--height", "72", "--out", str(out)]
    if cell != "wing":
        argv += ["--op", "-1"]
    assert main(argv) == 0
    assert_picture(read_png(out), 72, 96)


def test_cli_render__wing_at_a_schedule_time(tmp_path):
    cell = wing_cell(1)
    robots = [{"name": r.name, "base": list(r.base), "reach": r.reach, "side": r.side}
              for r in cell.robots]
    sched = {"meta": {"coa": 1},  # no holes with elements: the mock wing of COA 1
             "cell": {"robots": robots, "d_ee": 2.0, "alpha": 1.5, "holes": []}, "tasks": [],
             "robots": [{"name": r["name"], "timeline": [
                 {"kind": "task", "task": 0, "start": 0.0, "end": 10.0,
                  "x": r["base"][0] - 2.0, "y": 4.0, "radius": 0.0}]} for r in robots],
             "metrics": {}}
    path = tmp_path / "s.json"
    path.write_text(json.dumps(sched))
    a, b = tmp_path / "a.png", tmp_path / "b.png"
    common = ["render", "wing", "--schedule", str(path), "--width", "96", "--height", "72"]
    assert main([*common, "--time", "5", "--out", str(a)]) == 0
    assert main([*common, "--time", "50", "--out", str(b)]) == 0  # finished: arms parked
    assert not np.array_equal(read_png(a), read_png(b))


def test_cli_render__rejects_bad_input(tmp_path, capsys):
    assert main(["render", "table", "--out", str(tmp_path / "t.png")]) == 2
    assert "unknown task" in capsys.readouterr().err
    assert main(["render", "chair"]) == 2  # no --out, no --video


def test_render__without_a_gl_backend_names_the_fix(monkeypatch):
    monkeypatch.setattr(rendering, "_BACKEND_AT_IMPORT", "")
    monkeypatch.delenv("DISPLAY", raising=False)
    scene_model = wing_viewer.build_wing_scene().model
    with pytest.raises(rendering.RenderError, match="MUJOCO_GL=egl"):
        rendering.make_renderer(scene_model, 64, 48)


def test_render_video__replays_a_schedule(tmp_path):
    pytest.importorskip("imageio_ffmpeg")
    cell = wing_cell(1)
    robots = [{"name": r.name, "base": list(r.base), "reach": r.reach, "side": r.side}
              for r in cell.robots]
    sched = {"meta": {"coa": 1}, "cell": {"robots": robots}, "robots": [
        {"name": r["name"], "timeline": [
            {"kind": "task", "task": 0, "start": 0.0, "end": 5.0, "x": r["base"][0],
             "y": 3.0, "radius": 0.0},
            {"kind": "repair", "task": None, "start": 5.0, "end": 10.0, "x": None,
             "y": None, "radius": 0.0}]} for r in robots]}
    out = tmp_path / "replay.mp4"
    assert wing_viewer.render_video(sched, str(out), n_frames=4, width=96, height=64) == 4
    assert out.stat().st_size > 0


def test_cli_render__a_custom_cell_schedule_is_drawn_in_its_own_cell(tmp_path):
    """Issue 26 item 2: ``render wing --schedule`` drew every schedule in the mock wing."""
    from assemblyzoo.envs.wing.custom_cell import cell_to_dict
    from assemblyzoo.envs.wing.scene import build_wing_scene

    doc = cell_to_dict(wing_cell(4))
    doc["name"] = "moved"
    for h in doc["holes"]:
        h["x"] += 3.0
    for r in doc["robots"]:
        r["base"] = [r["base"][0] + 3.0, r["base"][1]]
    cell_file, sched_file, png = tmp_path / "c.json", tmp_path / "s.json", tmp_path / "a.png"
    cell_file.write_text(json.dumps(doc))
    assert main(["schedule", "wing", "--cell-file", str(cell_file), "--out", str(sched_file)]) == 0
    assert main(["render", "wing", "--schedule", str(sched_file), "--time", "100", "--width",
                 "96", "--height", "72", "--out", str(png)]) == 0
    sched = json.loads(sched_file.read_text())
    own = wing_viewer.scene_for_schedule(sched)
    assert np.array_equal(read_png(png), wing_viewer.render(own, sched, 100.0, width=96,
                                                            height=72))
    mock = build_wing_scene(cell=dataclasses.replace(wing_cell(4), robots=own.cell.robots))
    assert not np.array_equal(read_png(png), wing_viewer.render(mock, sched, 100.0, width=96,
                                                                height=72))
