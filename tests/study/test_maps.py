"""Tests of boxpush.study.maps: the pre-registered test map families."""

import math

import pytest

import boxpush
from boxpush import Config, ConfigError
from boxpush.study import maps


def test_committed_families_are_exactly_what_the_generator_draws(tmp_path):
    """Regenerating every family from the fixed seed gives byte-identical files (no drift)."""
    maps.write_families(tmp_path)
    for name in (*maps.FAMILY_NAMES, maps.HELDOUT, maps.VALIDATION, maps.DYNAMIC):
        assert (tmp_path / f"{name}.json").read_bytes() == (maps.FAMILIES_DIR / f"{name}.json").read_bytes(), name


def test_families_have_the_preregistered_sizes_and_contents():
    """fig6 alone, a 4 x 3 ladder, 24 random 11-obstacle maps, 10 maps per obstacle count."""
    fam = boxpush.test_maps()
    assert list(fam) == [*maps.FAMILY_NAMES, "heldout", "validation", "dynamic"]
    assert fam["fig6"] == [boxpush.fig6_map()]
    assert len(fam["ladder"]) == 12 and fam["ladder"][0].obstacles == boxpush.fig6_map().obstacles
    assert len(fam["random11"]) >= 20 and all(len(m.obstacles) == 11 for m in fam["random11"])
    counts = [len(m.obstacles) for m in fam["obstacles"]]
    assert sorted(set(counts)) == [0, 3, 6, 11, 15] and all(counts.count(n) == 10 for n in set(counts))
    for m in fam["random11"] + fam["obstacles"]:
        assert 679.8 <= math.dist(m.box_xy, m.goal_xy) <= 700.2  # [680, 700], coordinates rounded to 0.1
        m.check(Config())


def test_the_heldout_family_is_40_maps_half_blocked_from_its_own_seed():
    """heldout: 20 blocked and 20 open 11-obstacle maps, start-goal in [680, 700], drawn from HELDOUT_SEED,
    none of them a random11 map, and outside version 1's multiverse (not in FAMILY_NAMES)."""
    held, cfg = boxpush.test_maps()["heldout"], Config()
    assert len(held) == 40 and maps.HELDOUT_SEED == 20261217 and "heldout" not in maps.FAMILY_NAMES
    assert all(maps.on_line(m) for m in held if "blocked" in m.name)
    assert all(maps.corridor_open(m, cfg) and not maps.on_line(m) for m in held if "-open-" in m.name)
    assert sum("blocked" in m.name for m in held) == 20
    assert all(len(m.obstacles) == 11 and 679.8 <= math.dist(m.box_xy, m.goal_xy) <= 700.2 for m in held)
    seen = {(m.box_xy, m.goal_xy) for m in boxpush.test_maps()["random11"]}
    assert not any((m.box_xy, m.goal_xy) in seen for m in held)


def test_random11_is_half_blocked_half_open():
    """Half of random11 has an obstacle across the start-goal segment, half a clear corridor."""
    r11, cfg = boxpush.test_maps()["random11"], Config()
    blocked = [m for m in r11 if "blocked" in m.name]
    opened = [m for m in r11 if "open" in m.name]
    assert len(blocked) == len(opened) == len(r11) // 2
    assert all(maps.on_line(m) for m in blocked)
    assert all(maps.corridor_open(m, cfg) and not maps.on_line(m) for m in opened)


def test_ladder_moves_the_online_obstacles_off_the_line_and_scales_radii():
    """fig6's obstacles 0 and 5 cross the line; at shift 60 neither does; radii scale by 0.6."""
    fig6 = boxpush.fig6_map()
    assert maps.on_line(fig6) == [0, 5]
    by_name = {m.name: m for m in boxpush.test_maps()["ladder"]}
    far = by_name["fig6-shift60-r1"]
    assert maps.on_line(far) == []
    assert [o[:2] for i, o in enumerate(far.obstacles) if i not in (0, 5)] == \
           [o[:2] for i, o in enumerate(fig6.obstacles) if i not in (0, 5)]
    small = by_name["fig6-shift0-r0.6"]
    assert [o[2] for o in small.obstacles] == [round(o[2] * 0.6, 1) for o in fig6.obstacles]


def test_a_broken_family_file_is_one_clear_error(tmp_path):
    """A family file that is not JSON (and where it breaks), holds a bad map, or is missing, raises
    ConfigError naming the file."""
    bad = tmp_path / "x.json"
    bad.write_text("{not json")
    with pytest.raises(ConfigError, match=r"x.json: not a valid map family file: not valid JSON \(.* line 1 column 2"):
        maps.load_family(bad)
    bad.write_text('{"maps": [{"name": "no box"}]}')
    with pytest.raises(ConfigError, match="x.json: "):
        maps.load_family(bad)
    with pytest.raises(ConfigError, match="no such"):
        maps.load_family(tmp_path / "missing.json")


def test_the_validation_family_is_20_maps_apart_from_every_test_family():
    """validation: 10 blocked and 10 open 11-obstacle maps from VALIDATION_SEED, none a random11 or held-out map."""
    fam = boxpush.test_maps()
    valid = fam["validation"]
    assert len(valid) == 20 and sum("blocked" in m.name for m in valid) == 10 and maps.VALIDATION_SEED == 20261218
    assert all(maps.on_line(m) for m in valid if "blocked" in m.name)
    seen = {(m.box_xy, m.goal_xy) for f in ("random11", "heldout") for m in fam[f]}
    assert not any((m.box_xy, m.goal_xy) in seen for m in valid)


def test_the_dynamic_family_is_20_maps_apart_from_every_other_family():
    """dynamic: 10 blocked and 10 open 11-obstacle maps from DYNAMIC_SEED, none a map of another family."""
    fam = boxpush.test_maps()
    dyn = fam["dynamic"]
    assert len(dyn) == 20 and sum("blocked" in m.name for m in dyn) == 10 and maps.DYNAMIC_SEED == 20261224
    assert all(maps.on_line(m) for m in dyn if "blocked" in m.name)
    seen = {(m.box_xy, m.goal_xy) for f in ("random11", "heldout", "validation") for m in fam[f]}
    assert not any((m.box_xy, m.goal_xy) in seen for m in dyn)
