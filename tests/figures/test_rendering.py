"""Tests of boxpush.figures.rendering: frames, the sectors they shade, GIFs and atomic writes."""

import os

import numpy as np
import pytest
from PIL import Image

from boxpush import Config, Map, Tables, encode_state, evaluate
from boxpush.figures.rendering import SECTOR_FILL, draw_frame, occupied_sectors, render_round, save_gif, save_png

CFG = Config()
BOX, GOAL = (400.0, 350.0), (800.0, 350.0)
AHEAD = ((520.0, 380.0, 25.0),)  # in sector 0 of a box heading +x
BEHIND = ((280.0, 320.0, 25.0),)  # in sector 4
EASY = Map(box_xy=(300, 350), box_angle=0.0, goal_xy=(420, 350), obstacles=((360, 520, 30),), name="easy")


def shaded(frame) -> np.ndarray:
    """Pixels of the arena painted with the occupied-sector colour (alpha 0.45 over the floor).

    The legend strip (the bottom 12% of the figure) is blanked: its key has the same colour.
    """
    fill = np.array([int(SECTOR_FILL[i : i + 2], 16) for i in (1, 3, 5)])
    floor = np.array([0xFA, 0xFA, 0xFA])
    target = 0.45 * fill + 0.55 * floor
    out = np.abs(frame.astype(float) - target).max(axis=-1) <= 3
    out[int(0.88 * len(out)) :] = False
    return out


def box_pixels(frame) -> np.ndarray:
    """Pixels painted with the box colour."""
    return np.abs(frame.astype(int) - [0xC8, 0xA1, 0x65]).max(axis=-1) <= 3


def test_frame_is_an_rgb_uint8_array_sized_by_dpi():
    """draw_frame returns (H, W, 3) uint8; half the dpi gives half the pixels each way."""
    f = draw_frame(CFG, BOX, 0.0, GOAL, AHEAD, actions=[0, 0, 2], trail=[(380, 350), BOX], title="t")
    assert f.dtype == np.uint8 and f.shape == (640, 760, 3)
    assert draw_frame(CFG, BOX, 0.0, GOAL, (), dpi=50).shape == (320, 380, 3)


def test_occupied_sectors_are_those_of_the_state_code():
    """The sectors the picture shades are the sector bits of encode_state, for any pose."""
    for angle in (0.0, 1.0, 2.5, -2.0):
        sectors, hit = occupied_sectors(CFG, BOX, angle, AHEAD + BEHIND)
        code = encode_state(BOX, angle, GOAL, AHEAD + BEHIND, CFG.detection_radius)
        assert sectors == [k for k in range(8) if code >> (5 + k) & 1] and hit.all()
    assert occupied_sectors(CFG, BOX, 0.0, ((700.0, 600.0, 20.0),))[0] == []


def test_an_occupied_sector_is_shaded_where_the_obstacle_is():
    """Pixels shaded with an obstacle ahead are plain without it; ahead shades right of the box."""
    empty = draw_frame(CFG, BOX, 0.0, GOAL, ())
    ahead = draw_frame(CFG, BOX, 0.0, GOAL, AHEAD)
    behind = draw_frame(CFG, BOX, 0.0, GOAL, BEHIND)
    assert not shaded(empty).any()
    rows, cols = np.nonzero(shaded(ahead))
    assert len(rows) > 500
    assert not np.array_equal(ahead[rows[0], cols[0]], empty[rows[0], cols[0]])
    box_col = np.nonzero(box_pixels(empty))[1].mean()
    assert cols.mean() > box_col > np.nonzero(shaded(behind))[1].mean()


def test_save_png_round_trips_through_pillow(tmp_path):
    """A saved PNG reads back as the same pixels."""
    f = draw_frame(CFG, BOX, 0.3, GOAL, AHEAD, dpi=40)
    path = save_png(f, tmp_path / "f.png")
    assert np.array_equal(np.asarray(Image.open(path).convert("RGB")), f)


def test_render_round_writes_a_gif_with_the_first_every_nth_and_last_frames(tmp_path):
    """A 23-step round drawn every 5 steps has frames at 0, 5, 10, 15, 20 and 23."""
    out = render_round(Tables.zeros("single"), EASY, path=tmp_path / "r.gif", every=5, max_steps=23, dpi=30)
    assert out["steps"] == 23 and not out["success"] and out["frames"] == 6
    with Image.open(out["path"]) as gif:
        assert gif.format == "GIF" and gif.n_frames == 6
    assert os.listdir(tmp_path) == ["r.gif"]


def test_render_round_is_round_zero_of_evaluate(tmp_path):
    """render_round pushes exactly as evaluate's test round 0 with the same seed (steps, return)."""
    config = Config(max_steps=60)
    for algo in ("single", "team"):
        tables = Tables.zeros(algo, config)
        ev = evaluate(tables, EASY, rounds=1, config=config, seed=4, batch_size=1).iloc[0]
        out = render_round(tables, EASY, config, path=tmp_path / f"{algo}.gif", seed=4, every=1000, dpi=20)
        assert (out["steps"], out["return"]) == (ev.steps, ev["return"])


@pytest.mark.parametrize("write", ["png", "gif"])
def test_a_failed_write_leaves_no_partial_file(tmp_path, monkeypatch, write):
    """When encoding fails midway the old file is untouched and no temporary file remains."""
    target = tmp_path / f"out.{write}"
    target.write_bytes(b"old")

    def broken_save(self, fp, *args, **kwargs):
        with open(fp, "wb") as fh:
            fh.write(b"partial")
        raise OSError("disk full")

    monkeypatch.setattr(Image.Image, "save", broken_save)
    frame = np.zeros((8, 8, 3), np.uint8)
    with pytest.raises(OSError, match="disk full"):
        save_png(frame, target) if write == "png" else save_gif([frame, frame], target)
    assert target.read_bytes() == b"old"
    assert os.listdir(tmp_path) == [target.name]


def test_the_first_gif_frame_shows_the_robots(tmp_path, monkeypatch):
    """The first frame of a rendered round is drawn with the robots' first actions (not none)."""
    import boxpush.figures.rendering as R

    seen = []
    real = R.draw_frame
    monkeypatch.setattr(R, "draw_frame", lambda *a, **kw: seen.append(kw.get("actions", a[5] if len(a) > 5 else None))
                        or real(*a, **kw))
    render_round(Tables.zeros("team"), EASY, path=tmp_path / "r.gif", every=1000, max_steps=5, dpi=20)
    assert seen[0] is not None and len(seen[0]) == CFG.n_robots
