"""Tests of the worked examples of docs/extending.md that need libraries beyond boxpush's own (torch, SB3, skrl):
`make test` runs them, at a tiny scale, in the examples' environment (build/examples, requirements-examples.txt);
in an environment without those libraries they are skipped, saying which is missing."""

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "docs" / "examples"


@pytest.fixture
def examples(monkeypatch):
    """docs/examples on sys.path (compare.py imports its neighbours as a script run from there would)."""
    for name in ("torch", "stable_baselines3", "skrl"):
        pytest.importorskip(name, reason=f"{name} is not installed: `make test` runs this in build/examples")
    import skrl

    for handler in skrl.logger.handlers:  # made at import on pytest's captured stdout, closed before skrl's
        if hasattr(handler, "setStream"):  # trainers log "Closing environment" at exit: the real stderr
            handler.setStream(sys.__stderr__)
    skrl.logger.setLevel("WARNING")
    monkeypatch.syspath_prepend(str(EXAMPLES))
    yield
    for name in ("compare", "sb3_ppo", "skrl_ippo"):
        sys.modules.pop(name, None)


def test_compare_trains_and_tests_every_learner_on_both_maps(examples):
    """docs/examples/compare.py: SB3 PPO, skrl IPPO, single and team train for the budget and test on both maps."""
    import compare

    rows = compare.main(["--rounds", "2", "--max-steps", "40", "--test-rounds", "1"])
    assert sorted((r["map"], r["learner"]) for r in rows) == sorted(
        (m, label) for m in ("fig6", "open")
        for label in ("SB3 PPO (shared policy)", "skrl IPPO", "boxpush single", "boxpush team"))
    assert all(0 <= r["success"] <= 1 and 1 <= r["steps"] <= 40 for r in rows)


@pytest.mark.parametrize("train", ["sb3", "skrl"])
def test_the_library_learners_train_exactly_again_from_the_same_seed(examples, train):
    """Trained twice from one seed (torch, numpy and the env's scenes seeded as the examples do), PPO and IPPO end
    with identical networks, and a different seed gives different ones."""
    import torch

    if train == "sb3":
        from sb3_ppo import train_ppo

        def weights(seed):
            return list(train_ppo(pushes=300, max_steps=40, seed=seed).policy.state_dict().values())
    else:
        from skrl_ippo import train_ippo

        def weights(seed):
            agent = train_ippo(pushes=300, max_steps=40, seed=seed)
            return [w for a in agent.possible_agents for w in agent.policies[a].state_dict().values()]

    first, again, other = weights(0), weights(0), weights(1)
    assert all(torch.equal(a, b) for a, b in zip(first, again, strict=True))
    assert not all(torch.equal(a, b) for a, b in zip(first, other, strict=True))


def test_the_examples_requirements_pin_torch_to_the_cpu_release():
    """requirements-examples.txt pins torch exactly at 2.13.0 (a looser pin takes a multi-GB CUDA build) and pins
    every line exactly."""
    lines = [ln.strip() for ln in (ROOT / "requirements-examples.txt").read_text().splitlines()]
    pins = [ln for ln in lines if ln and not ln.startswith("#")]
    assert "torch==2.13.0" in pins
    assert all("==" in p and not set(p) & set("<>~*;") for p in pins)
