"""Issue 15's adversarial probe as a test: every hostile input class answers, under a 2 GiB
address-space limit and a timeout, with exit 2 and one short line on stderr naming the field
(or, for the two `bionic runs` cases, a table that says what the folder really is).

The cases run once per session, two at a time (each is a fresh CLI process); the parametrised
tests then check one class each.  `python tests/unit/adversarial.py` prints the table."""

from __future__ import annotations

from pathlib import Path

import pytest
from adversarial import CASES, MAX_LINE, TIMEOUT_S, Answer, run_all

#: one costly module fixture (many CLI processes / a whole study report): not in `make test-fast`
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def answers(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Answer]:
    scratch: Path = tmp_path_factory.mktemp("adversarial")
    return dict(zip((c.name for c in CASES), run_all(CASES, scratch, workers=2)))


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_hostile_input_gets_one_bounded_line(case, answers: dict[str, Answer]) -> None:
    answer = answers[case.name]
    assert not answer.timed_out, f"no answer within {TIMEOUT_S} s"
    assert "Traceback" not in answer.stderr, answer.stderr[-2000:]
    assert answer.code == case.expect_code, answer.summary()
    if case.expect_code == 0:
        for name in case.stdout_names:
            assert name in answer.stdout, answer.stdout[-2000:]
        return
    assert len(answer.lines) == 1, answer.stderr[:2000]
    line = answer.lines[0]
    assert line.startswith("error: ") and len(line) <= MAX_LINE, line[: MAX_LINE * 2]
    for name in case.names:
        assert name in line, line
    assert answer.verdict(case) == "ok"
