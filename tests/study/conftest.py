"""Shared by the tests of the generated answer (test_answer, test_findings): the results it quotes."""

import pytest

from boxpush.study import numbers


@pytest.fixture(scope="session")
def results() -> numbers.Results:
    """The answer's results, read once per session from the committed data/cache (about 1-2 min under load:
    the bootstrap intervals of the multiverse's worlds, no training or test round)."""
    return numbers.load("paper")
