"""Tests of boxpush.judge.mechanism's prediction words: the registered rules of predictions 3, 4a and 4b."""

from boxpush.judge import mechanism as M


def test_predictions_3_and_4b_follow_the_trainings_outcome():
    """A training that learns supports the prediction, one that fails refutes it, and "neither" leaves it open."""
    assert [M.judge_prediction(j) for j in ("learns", "fails", "neither")] == [
        "supported", "refuted", "neither supported nor refuted"]


def test_prediction_4a_is_refuted_within_the_margin_or_above():
    """The shared stream's trained success within 0.05 below the independent one's, or above it, refutes 4a."""
    assert M.judge_shared_stream(0.60, 0.63) == "refuted"
    assert M.judge_shared_stream(0.90, 0.63) == "refuted"
    assert M.judge_shared_stream(0.50, 0.63) == "supported"
