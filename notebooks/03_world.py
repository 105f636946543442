# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#   kernelspec:
#     display_name: Python 3 (ipykernel)
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 03 · The box-pushing world (Sec. IV)
#
# What a robot observes (the 13-bit state of Figs. 2-3 and eq. 1), what it can do (the six
# pushes of Fig. 4), what it is paid (eqs. 2-5), and the physics that makes the task a team
# task: one robot cannot move the box, two can. The paper's figures are lost and it never
# gives the box dynamics, so the pictures below are drawn from the library's own code
# (`boxpush.engine.state`, `boxpush.engine.world`, `boxpush.engine.reward`), with every choice recorded in
# `docs/decisions.md`.

# %% tags=["parameters", "hide-input", "remove-cell"]
import os

scale = os.environ.get("BOXPUSH_SCALE", "paper")  # "paper" or "quick"; nothing here depends on it
figures_dir = None  # None: ../figures at paper scale, ../build/<scale>/figures otherwise

# %% tags=["hide-input"]
import math

import pandas as pd

from boxpush import ACTION_LAYOUT, ACTION_NAMES, Config, Map, decode_state, encode_state, reward
from boxpush import figures as F
from boxpush.engine.world import action_wrenches

scale, figures_dir = F.resolve_parameters(scale, figures_dir)
config = Config()

# %% [markdown]
# ## The state (Figs. 2-3, eq. 1)
#
# Bits 5-12 mark which of the 8 equal sectors of the detection circle hold an obstacle;
# bits 0-4 hold the goal direction θ relative to the box pose,
#
# $$\mathrm{State}_{bit(0\sim4)} = \mathrm{INT}\bigl(\theta / (360.0/32)\bigr). \tag{1}$$
#
# The paper gives neither the frame nor the bit order of the sectors (decision 7 of `docs/decisions.md`) nor the
# detection radius. Here both angles are measured counter-clockwise from the box's long
# axis, sector k covers [45k, 45k + 45)° and sets bit 5 + k, and an obstacle counts when
# its disc reaches into a circle of radius 150. An example scene, coded by `encode_state`:

# %% tags=["hide-input"]
# NBVAL_CHECK_OUTPUT
example = Map(box_xy=(400.0, 350.0), box_angle=0.4, goal_xy=(700.0, 600.0),
              obstacles=((520.0, 420.0, 30.0), (300.0, 250.0, 35.0), (380.0, 480.0, 25.0), (800.0, 150.0, 30.0)),
              name="example")
code = encode_state(example.box_xy, example.box_angle, example.goal_xy, example.obstacles, config.detection_radius)
sectors, goal_bin = decode_state(code)
print(f"state {code} = 0b{code:013b}: obstacle sectors {sectors}, goal bin {goal_bin}")

# %% tags=["hide-input"]
F.publish(F.state_code(config, example), "03_state_code", figures_dir)

# %% [markdown]
# The code does not change when the whole scene is moved or turned rigidly (a test checks
# it), because both angles are taken in the box frame:

# %% tags=["hide-input"]
# NBVAL_CHECK_OUTPUT
def moved(scene: Map, shift, turn: float) -> Map:
    """The scene turned by `turn` about the box centre, then shifted by `shift`."""
    c, s = math.cos(turn), math.sin(turn)
    bx, by = scene.box_xy

    def f(x, y):
        dx, dy = x - bx, y - by
        return (bx + c * dx - s * dy + shift[0], by + s * dx + c * dy + shift[1])

    return Map(box_xy=f(bx, by), box_angle=scene.box_angle + turn, goal_xy=f(*scene.goal_xy),
               obstacles=tuple((*f(x, y), r) for x, y, r in scene.obstacles))


other = moved(example, (-50.0, 20.0), 1.1)
print(code == encode_state(other.box_xy, other.box_angle, other.goal_xy, other.obstacles, config.detection_radius))

# %% [markdown]
# ## The six actions (Fig. 4)
#
# Fig. 4 is lost; Sec. IV-B says only that there are six. `world.ACTION_LAYOUT` makes them
# pushes of one robot's force along the inward normal of a face: a1/a2 at the centres of the
# short faces along the long axis, a3-a6 on the long faces at ±l from the centre (the
# paper's l = 10), across it. With these, two robots can translate the box both ways along
# both axes and turn it both ways. Each row: contact point (kL·L + kl·l, kW·W), L and W half
# the box's length and width, and push direction (dx, dy), in the box frame.

# %% tags=["hide-input"]
# NBVAL_CHECK_OUTPUT
force, torque = action_wrenches(config)
layout = pd.DataFrame(ACTION_LAYOUT, columns=["kL", "kl", "kW", "dx", "dy"], index=ACTION_NAMES)
layout["force x"], layout["force y"], layout["torque"] = force[:, 0], force[:, 1], torque + 0.0
print(layout.to_string())

# %% tags=["hide-input"]
F.publish(F.action_layout(config), "03_actions", figures_dir)

# %% [markdown]
# ## The reward (eqs. 2-5)
#
# Every robot receives the same reward after each push of duration Δt (Sec. IV-C). Its
# three terms and their weighted sum:
#
# $$R_{distance} = (Dist_{old} - Dist_{new})\,c_d \tag{2}$$
#
# $$R_{rotation} = \cos(\alpha_2 - \alpha_1) - 0.9 \tag{3}$$
#
# $$R_{obstacle} = \begin{cases} 1.0 & \text{if no obstacle} \\ 1.5\,(\sin(\psi/2) - 0.3) & \text{otherwise}
# \end{cases} \tag{4}$$
#
# $$R = w_1 R_{distance} + w_2 R_{rotation} + w_3 R_{obstacle} \tag{5}$$
#
# with c_d = 0.5 and w = (0.7, 0.05, 0.25) (Sec. V). `boxpush.engine.reward` has one function per
# equation (`r_distance`, `r_rotation`, `r_obstacle`, `total_reward`). Angles are in radians
# (decision 9), and ψ is the angle between the net force and the detected obstacle nearest to it
# *in angle* (decision 8), so ψ ∈ [0, π] and R_obstacle runs from −0.45 (pushing straight at an
# obstacle) to 1.05 (straight away from it).

# %% tags=["hide-input"]
F.publish(F.reward_terms(config), "03_reward_terms", figures_dir)

# %% [markdown]
# Worked numbers with `reward` (eq. 5 for one step): three robots pushing straight at the
# goal with nothing detected gain 2 units; a box that does not move at all still earns
# w2·0.1 + w3·1.0 = 0.255 per step, which matters (notebook 04).

# %% tags=["hide-input"]
# NBVAL_CHECK_OUTPUT
cases = {
    "3 robots, 2 units closer, no turn, no obstacle": (100.0, 98.0, 0.0, 0.0, None),
    "box does not move, no obstacle": (100.0, 100.0, 0.0, 0.0, None),
    "2 units closer, pushing straight at an obstacle": (100.0, 98.0, 0.0, 0.0, 0.0),
    "turned 30 degrees in one step": (100.0, 100.0, 0.0, math.radians(30), None),
}
for what, args in cases.items():
    print(f"{what:50s} R = {reward(*args, config=config):+.4f}")

# %% [markdown]
# ## One robot cannot move the box; two can
#
# The physics (pymunk, `boxpush.engine.world`) turns the paper's c_f = 0.2 into Coulomb friction of
# the box on the floor: friction holds c_f·m·g = 0.2·7.5·10 = 15, and a robot pushes with
# 10. One robot therefore never moves the box, two (20) can, three move it faster; one
# off-centre push (torque 100) cannot turn it against the spin friction (c_t = 0.02, limit
# 108), two can. `push_displacements` pushes the box in open space for 20 steps with fixed
# actions (`Worlds` with one, two and three robots):

# %% tags=["hide-input"]
# NBVAL_CHECK_OUTPUT
print(f"friction force {config.friction_force:g}, friction torque {config.friction_torque:.1f}, "
      f"push {config.push_force:g}")
combos = [[0], [1], [2], [3], [4], [5], [0, 0], [1, 1], [2, 3], [4, 5], [2, 5], [3, 4], [0, 2],
          [0, 0, 0], [0, 0, 2], [0, 1, 2]]
pushes = F.push_displacements(config, combos, steps=20)
print(pushes.round(3).to_string(index=False))

# %% tags=["hide-input"]
F.publish(F.push_table(pushes), "03_one_vs_two", figures_dir)

# %% [markdown]
# The table shows the facts the rest of the study rests on: every single-robot row is
# zero; two robots at one short face move the box 0.67 units per step and three 2 units;
# a3+a6 and a4+a5 turn it without moving its centre. A box 500 units from its goal thus
# needs at least 250 well-coordinated steps, against the paper's limit of 5,000 per round.
