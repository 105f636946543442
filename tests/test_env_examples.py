"""Tests of the worked examples of docs/extending.md that need libraries beyond boxpush's own (torch, SB3):
each runs at a tiny scale where they are installed and is skipped, saying which is missing, where not."""

import importlib.util
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "docs" / "examples"


def load(name: str):
    """The example module docs/examples/<name>.py, imported from its file."""
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_sb3_ppo_example_trains_and_compares_at_a_tiny_scale():
    """docs/examples/sb3_ppo.py: PPO through SuperSuit and the companion's learner train and test on both maps."""
    pytest.importorskip("torch")
    pytest.importorskip("stable_baselines3")
    rows = load("sb3_ppo").main(["--pushes", "300", "--max-steps", "40", "--test-rounds", "1"])
    assert [(r["map"], r["learner"].split()[0]) for r in rows] == [("fig6", "SB3"), ("fig6", "boxpush"),
                                                                   ("open", "SB3"), ("open", "boxpush")]
    assert all(0 <= r["success"] <= 1 and 1 <= r["steps"] <= 40 for r in rows)
