"""Tests of boxpush.engine.world: the pymunk physics of pushing, friction and collisions."""

import numpy as np
import pytest

from boxpush import ACTION_LAYOUT, Config, Map, Worlds, action_geometry, random_map
from boxpush.engine import RESULTS_VERSION
from boxpush.engine.world import push_wrench

OPEN = Map(box_xy=(475, 350), box_angle=0.3, goal_xy=(800, 600))


def run(actions, config, steps=20, scene=OPEN):
    """Push with the same actions (B, n) for `steps` steps; return displacement and turn."""
    actions = np.asarray(actions)
    w = Worlds(config, len(actions), max_obstacles=len(scene.obstacles))
    for k in range(len(actions)):
        w.place(k, scene)
    for _ in range(steps):
        w.push(actions)
    return w.box_xy - np.asarray(scene.box_xy), w.box_angle - scene.box_angle


def test_one_robot_cannot_move_the_box():
    """A lone robot, whatever its action, neither translates nor turns the box."""
    d, turn = run(np.arange(6)[:, None], Config(n_robots=1))
    assert np.abs(d).max() < 1e-9 and np.abs(turn).max() < 1e-12


def test_two_robots_translate_both_ways_along_both_axes():
    """a1+a1, a2+a2, a3+a4, a5+a6 move the box forward, back, left and right of its axis."""
    d, turn = run([[0, 0], [1, 1], [2, 3], [4, 5]], Config(n_robots=2))
    c, s = np.cos(OPEN.box_angle), np.sin(OPEN.box_angle)
    local = np.column_stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]])
    signs = np.sign(np.round(local, 9))
    assert signs.tolist() == [[1, 0], [-1, 0], [0, 1], [0, -1]]
    assert np.abs(local).max() > 5


def test_push_through_face_centre_translates_without_turning():
    """Two robots at the centre of a short face move the box without any rotation."""
    d, turn = run([[0, 0], [1, 1]], Config(n_robots=2))
    assert np.all(np.hypot(*d.T) > 5) and np.abs(turn).max() < 1e-12


def test_off_centre_pushes_turn_the_box_both_ways():
    """a3+a6 turns counter-clockwise, a4+a5 clockwise, without moving the centre."""
    d, turn = run([[2, 5], [3, 4]], Config(n_robots=2))
    assert turn[0] > 0.01 and turn[1] < -0.01
    assert np.abs(d).max() < 1e-9


def test_three_robots_push_faster_than_two():
    """More robots pushing the same way move the box further per step."""
    d2, _ = run([[0, 0]], Config(n_robots=2))
    d3, _ = run([[0, 0, 0]], Config(n_robots=3))
    assert np.hypot(*d3[0]) > 2 * np.hypot(*d2[0])


def test_action_layout_is_on_the_box_faces_pointing_inwards():
    """Every contact point lies on a face and every push points into the box."""
    c = Config()
    points, dirs = action_geometry(c)
    half = np.array(c.box_size) / 2
    on_face = np.isclose(np.abs(points), half).any(axis=1)
    assert on_face.all() and ACTION_LAYOUT.shape == (6, 5)
    assert np.all((points * dirs).sum(axis=1) < 0)
    f, t = push_wrench(np.array([[2, 5], [3, 4]]), c)
    assert np.allclose(f, 0) and t[0] == 2 * c.l * c.push_force and t[1] == -t[0]


def test_box_stays_in_arena_and_out_of_obstacles_under_random_actions():
    """Random pushes never carry the box through a wall or into an obstacle.

    pymunk resolves a new contact after it happens, so a box may overlap a wall or an
    obstacle by at most one push's travel (under 3.5 units) before it is pushed back.
    """
    c = Config()
    B = 16
    w = Worlds(c, B)
    rng = np.random.default_rng(0)
    for k in range(B):
        w.place(k, random_map(rng, c))
    W, H = c.arena_size
    hx, hy = np.array(c.box_size) / 2
    for _ in range(1500):
        a = rng.integers(0, 6, (B, 3))
        a[:, 1] = a[:, 0]  # pairs of robots push together so the box moves
        w.push(a)
        corners = w.box_corners()
        assert corners[..., 0].min() > -3.5 and corners[..., 0].max() < W + 3.5
        assert corners[..., 1].min() > -3.5 and corners[..., 1].max() < H + 3.5
        obs = w.obstacles
        dx, dy = obs[..., 0] - w.box_xy[:, None, 0], obs[..., 1] - w.box_xy[:, None, 1]
        cos, sin = np.cos(w.box_angle)[:, None], np.sin(w.box_angle)[:, None]
        lx, ly = cos * dx + sin * dy, -sin * dx + cos * dy
        gap = np.hypot(lx - np.clip(lx, -hx, hx), ly - np.clip(ly, -hy, hy)) - obs[..., 2]
        inside = (np.abs(lx) < hx) & (np.abs(ly) < hy)
        assert not inside.any()
        assert np.nan_to_num(gap, nan=1.0).min() > -3.5


def test_random_maps_are_valid_and_seeded():
    """random_map draws scenes that pass Map.check, the same ones for the same seed."""
    c = Config()
    a = [random_map(np.random.default_rng(5), c) for _ in range(2)]
    assert a[0] == a[1]
    rng = np.random.default_rng(1)
    for _ in range(50):
        m = random_map(rng, c)
        m.check(c)
        assert np.hypot(*np.subtract(m.box_xy, m.goal_xy)) >= c.min_start_goal_distance
        assert c.n_obstacles_train[0] <= len(m.obstacles) <= c.n_obstacles_train[1]


def test_worlds_in_one_space_do_not_interact():
    """A world's box moves the same whether its neighbour pushes or rests."""
    c = Config()
    d1, t1 = run([[0, 0, 2], [1, 1, 1]], c)
    d2, t2 = run([[0, 0, 2], [0, 0, 0]], c)
    assert d1[0] == pytest.approx(d2[0]) and t1[0] == pytest.approx(t2[0])


# sha256 of the logs and tables below, computed with main's engine before the speed work, on
# conftest.RECORDED_ON (skipped elsewhere): the engine's speed-ups must not change a bit.
ENGINE_DIGEST = "6be0bce264bd34ad79a7825be464bf66609894cd0dbfd8dddae7e7d8d8390217"


@pytest.mark.digest
@pytest.mark.skipif(RESULTS_VERSION != 1, reason="results version 1's digest (version 2: tests/test_golden.py)")
def test_engine_results_are_bit_identical_to_the_pinned_engine():
    """Short training runs (both algorithms, batches 1 and 10) and their test rounds hash as before the speed work."""
    import hashlib

    import boxpush
    from boxpush.evaluation import evaluate

    h = hashlib.sha256()
    for algo in ("single", "team"):
        for batch in (1, 10):
            config = Config(max_steps=300, sync_rounds=4)
            res = boxpush.train(algo, list(range(batch)), 6, config)
            h.update(res.log.to_csv(index=False).encode())
            h.update(np.ascontiguousarray(res.tables.q).tobytes())
            for name in ("tau", "visits"):
                if name in res.tables.arrays:
                    h.update(np.ascontiguousarray(res.tables.arrays[name]).tobytes())
            ev = evaluate(res.tables, None, 2, config.replace(max_steps=200))
            h.update(ev.drop(columns="contact_steps", errors="ignore").to_csv(index=False).encode())  # issue 9's column
    assert h.hexdigest() == ENGINE_DIGEST


def test_body_io_reads_and_writes_what_pymunk_batch_does():
    """Worlds' fixed-buffer batch I/O, and the public one of BOXPUSH_FUSED=0, read the poses pymunk.batch reads
    and set what it sets."""
    import pymunk.batch as pb

    from boxpush.engine import chipmunk

    config = Config()
    w = Worlds(config, 5, one_space_per_world=False)
    rng = np.random.default_rng(3)
    for k in range(5):
        w.place(k, random_map(rng, config))
    for _ in range(30):
        w.push(rng.integers(0, 6, (5, 3)))
    io = w.batch_io()
    buf = pb.Buffer()
    pb.get_space_bodies(w.space, io["get_fields"], buf)
    ref = np.frombuffer(buf.float_buf(), dtype=np.float64).reshape(6, -1)
    for _ in range(3):  # repeated reads stay in place and equal
        assert np.array_equal(io["ios"][0].read(), ref)
    io["torque"][:] = np.arange(5.0)
    io["ios"][0].write()
    assert [b.torque for b in w.boxes] == [0.0, 1.0, 2.0, 3.0, 4.0]
    public = chipmunk.PublicBodyIO(w.space, io["set_fields"], io["records"], io["get_fields"], 6)
    assert np.array_equal(public.read(), ref)
    io["torque"][:] = np.arange(5.0)[::-1]
    public.write()
    assert [b.torque for b in w.boxes] == [4.0, 3.0, 2.0, 1.0, 0.0]


def test_body_io_of_one_space_per_world_reads_and_writes_each_space():
    """With one Space per world, world k's batch I/O reads what pymunk.batch reads of its own Space, into
    row k of the pose buffer, and sets its own box's fields only."""
    import pymunk.batch as pb

    config = Config()
    w = Worlds(config, 4, one_space_per_world=True)
    assert w.space is None and len(w.spaces) == 4 and not w.offsets.any()
    rng = np.random.default_rng(3)
    for k in range(4):
        w.place(k, random_map(rng, config))
    for _ in range(30):
        w.push(rng.integers(0, 6, (4, 3)))
    for k, space in enumerate(w.spaces):
        buf = pb.Buffer()
        pb.get_space_bodies(space, w._get_fields, buf)
        ref = np.frombuffer(buf.float_buf(), dtype=np.float64)
        assert np.array_equal(w._ios[k].read().reshape(-1), ref) and np.array_equal(w._poses[k, :ref.size], ref)
    w._records[:, w._off_t] = np.arange(4.0)
    w._ios[2].write()
    assert [b.torque for b in w.boxes] == [0.0, 0.0, 2.0, 0.0]


def test_one_space_per_world_moves_each_world_as_if_it_were_alone():
    """With one Space per world, each of 9 crowded worlds, some retired on the way, moves bit for bit as
    the same world alone in a batch of one (it shares no arithmetic and no contact order with the others)."""
    rng = np.random.default_rng(11)
    config = Config(n_obstacles_train=(15, 15))
    scenes = [random_map(rng, config) for _ in range(9)]
    batch, alone = Worlds(config, 9, one_space_per_world=True), [Worlds(config, 1) for _ in range(9)]
    for k, scene in enumerate(scenes):
        batch.place(k, scene)
        alone[k].place(0, scene)
    active = np.ones(9, bool)
    touched = 0
    for t in range(300):
        if t in (40, 90, 91):
            k = {40: 4, 90: 0, 91: 8}[t]
            active[k] = False
            batch.retire(k)
        actions = np.where(rng.random((9, 1)) < 0.8, 0, rng.integers(0, 6, (9, 3)))
        force = batch.push(actions, active)
        for k in np.flatnonzero(active):
            assert force[k].tobytes() == alone[k].push(actions[k:k + 1])[0].tobytes()
            assert batch.box_xy[k].tobytes() == alone[k].box_xy[0].tobytes()
            assert batch.box_angle[k] == alone[k].box_angle[0]
        touched += int(batch.in_contact()[active].sum())
    assert touched > 0  # boxes met obstacles, where a shared Space's contact order decided the last bits


def crowded_twins(rng, n):
    """Two identical `Worlds` of n 15-obstacle scenes drawn from rng, all in one Space (version 1's
    layout, whatever the results version), and the scenes."""
    config = Config(n_obstacles_train=(15, 15))
    scenes = [random_map(rng, config) for _ in range(n)]
    twins = [Worlds(config, n, one_space_per_world=False), Worlds(config, n, one_space_per_world=False)]
    for w in twins:
        for k, scene in enumerate(scenes):
            w.place(k, scene)
    return twins, scenes


def test_retiring_worlds_changes_nothing_for_the_others():
    """Worlds retired in any order keep their pose; every other world moves bit for bit as if none were."""
    rng = np.random.default_rng(11)
    twins, scenes = crowded_twins(rng, 9)
    active = np.ones(9, bool)
    retire_at = {40: 4, 90: 0, 91: 8, 150: 5, 200: 2}  # the first, the last, the middle, twice in a row
    frozen, touched = {}, 0
    for t in range(400):
        if t in retire_at:
            k = retire_at[t]
            active[k] = False
            frozen[k] = twins[0].box_xy[k].copy(), twins[0].box_angle[k]
            twins[0].retire(k)
        actions = np.where(rng.random((9, 1)) < 0.8, 0, rng.integers(0, 6, (9, 3)))  # mostly a full push ahead
        a, b = (w.push(actions, active) for w in twins)
        assert np.array_equal(a, b)
        assert np.array_equal(twins[0].box_xy[active], twins[1].box_xy[active])
        assert np.array_equal(twins[0].box_angle[active], twins[1].box_angle[active])
        for k, (xy, angle) in frozen.items():
            assert np.array_equal(twins[0].box_xy[k], xy) and twins[0].box_angle[k] == angle
        touched += int(twins[1].in_contact()[active].sum())
    assert touched > 0  # the kept worlds' boxes met obstacles, so contacts were solved beside the retirements
    assert list(np.flatnonzero(twins[0].retired)) == [0, 2, 4, 5, 8]
    assert len(twins[0].space.bodies) == 4 and len(twins[0].space.constraints) == 8
    with pytest.raises(ValueError, match="retired"):
        twins[0].place(4, scenes[4])


@pytest.mark.parametrize("error_bias", [0.5, (1 - 0.1) ** 60])
def test_the_friction_joints_error_bias_changes_no_number(error_bias):
    """The friction joints' error_bias is 0 (glibc's pow returns at once) and changes nothing:
    with any other error bias, pymunk's default included, every pose is the same to the bit
    over pushes into walls and obstacles (max_bias = 0 clamps whatever the bias scales)."""
    rng = np.random.default_rng(5)
    twins, _ = crowded_twins(rng, 6)
    assert {c.error_bias for c in twins[0].space.constraints} == {0.0}
    for c in twins[1].space.constraints:
        c.error_bias = error_bias
    touched = 0
    for _ in range(300):
        actions = np.where(rng.random((6, 1)) < 0.7, 0, rng.integers(0, 6, (6, 3)))
        a, b = (w.push(actions) for w in twins)
        assert a.tobytes() == b.tobytes()
        assert twins[0].box_xy.tobytes() == twins[1].box_xy.tobytes()
        assert twins[0].box_angle.tobytes() == twins[1].box_angle.tobytes()
        touched += int(twins[0].in_contact().sum())
    assert touched > 0


def touches_a_wall(w, config, tolerance=1.5):
    """(B,) whether a box corner is within `tolerance` of a wall of its arena."""
    corners, (width, height) = w.box_corners(), config.arena_size
    near = (corners[..., 0] < tolerance) | (corners[..., 0] > width - tolerance)
    return (near | (corners[..., 1] < tolerance) | (corners[..., 1] > height - tolerance)).any(axis=1)


@pytest.mark.parametrize("per_world", [True, False])
def test_a_reset_worlds_moves_bit_for_bit_as_new_ones(per_world):
    """`Worlds.reset` leaves no trace of the rounds before it (cached contacts, joint impulses, bias
    velocities, spatial indexes, retired boxes): after rounds that ended against walls and obstacles,
    a reset Worlds pushed through new scenes gives every pose of new Worlds to the bit, in either layout."""
    rng = np.random.default_rng(3)
    config = Config(n_obstacles_train=(15, 15))
    reused = Worlds(config, 5, one_space_per_world=per_world)
    walls = obstacles = 0
    for chunk in range(3):
        if chunk:
            reused.reset()
        fresh = Worlds(config, 5, one_space_per_world=per_world)
        for k in range(5):
            scene = random_map(rng, config)
            reused.place(k, scene)
            fresh.place(k, scene)
        active = np.ones(5, bool)
        for t in range(300):
            if t == 150:
                active[3] = False
                reused.retire(3)
                fresh.retire(3)
            actions = np.where(rng.random((5, 1)) < 0.8, 0, rng.integers(0, 6, (5, 3)))
            assert reused.push(actions, active).tobytes() == fresh.push(actions, active).tobytes()
            assert reused.box_xy.tobytes() == fresh.box_xy.tobytes()
            assert reused.box_angle.tobytes() == fresh.box_angle.tobytes()
            walls += int(touches_a_wall(fresh, config)[active].sum())
            obstacles += int(fresh.in_contact()[active].sum())
    assert walls > 0 and obstacles > 0  # both kinds of contact were solved, and carried over the resets
