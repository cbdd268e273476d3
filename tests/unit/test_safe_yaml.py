"""Reading an untrusted study: bounded YAML (aliases, depth, size, duplicates), strict types,
short error excerpts.  The same attacks through the CLI under a memory limit: test_adversarial."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

from bionic.errors import StudyError
from bionic.study import load_study
from bionic.study.model import _describe_error
from bionic.study.safe_yaml import MAX_EXPANDED_NODES, excerpt, load_yaml_text, read_bounded_text, show_value


def _bomb(levels: int) -> str:
    lines = ['l0: &l0 ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
    lines += [f"l{i}: &l{i} [{','.join([f'*l{i - 1}'] * 9)}]" for i in range(1, levels)]
    return "\n".join(lines) + "\n"


def test_an_alias_bomb_is_refused_in_milliseconds() -> None:
    text = _bomb(9)  # 9^9 = 387 M strings once expanded
    started = time.perf_counter()
    with pytest.raises(StudyError, match="aliases expand to more than"):
        load_yaml_text(text, "study")
    assert time.perf_counter() - started < 1.0


def test_small_anchors_and_merge_keys_still_work() -> None:
    data = load_yaml_text("base: &b {load_N: 0.5, strokes: 2}\nsliding:\n  <<: *b\n  strokes: 3\n", "s")
    assert data["sliding"] == {"load_N": 0.5, "strokes": 3}
    width = int(MAX_EXPANDED_NODES**0.5) - 2  # a square expansion just below the bound
    data = load_yaml_text(f"a: &a [{','.join(['1'] * width)}]\nb: [{','.join(['*a'] * width)}]\n", "s")
    assert len(data["b"]) == width


@pytest.mark.parametrize(
    "text, message",
    [
        ("stalk:\n  strands: 3\n  strands: 4\n", "line 3: duplicate key 'strands'"),
        ("a: " + "[" * 50_000 + "]" * 50_000 + "\n", "nested deeper than 64 levels"),
        ("a: {b: {c: " + "{d: " * 100 + "1" + "}" * 103 + "\n", "nested deeper"),
        ("a: [1, 2\n", "not valid YAML"),
    ],
)
def test_hostile_structure_is_one_line(text: str, message: str) -> None:
    with pytest.raises(StudyError, match=message.replace("[", r"\[")) as info:
        load_yaml_text(text, "study")
    assert "\n" not in str(info.value) and len(str(info.value)) < 200


def test_yaml_1_2_floats_without_a_dot_are_numbers() -> None:
    assert load_yaml_text("[1e-6, 2E3, -1.5e+2, '1e3', yes]", "s") == [1e-6, 2000.0, -150.0, "1e3", True]


def test_files_are_read_bounded_and_as_utf8(tmp_path: Path) -> None:
    with pytest.raises(StudyError, match="larger than 1048576 bytes"):
        read_bounded_text(Path("/dev/zero"))
    with pytest.raises(StudyError, match="is a folder"):
        read_bounded_text(tmp_path)
    bad = tmp_path / "latin1.yaml"
    bad.write_bytes(b"name: ok\ndescription: caf\xe9\n")
    with pytest.raises(StudyError, match="line 2: not UTF-8"):
        read_bounded_text(bad)


@pytest.mark.parametrize(
    "override, message",
    [
        ('stalk.outer_diameter_mm="5"', "stalk.outer_diameter_mm = '5': must be a valid number"),
        ('stalk.core_strand="yes"', "stalk.core_strand = 'yes': must be a valid boolean"),
        ("stalk.core_strand=1", "stalk.core_strand = 1: must be a valid boolean"),
        ('stalk.strands="4"', "stalk.strands = '4': must be a valid integer"),
        ("stalk.outer_diameter_mm=1e308", "larger than 1e\\+30 in magnitude"),
        ("stalk.outer_diameter_mm=1e309", "must be a finite number"),
    ],
)
def test_no_silent_coercion(override: str, message: str) -> None:
    with pytest.raises(StudyError, match=message):
        load_study(None, overrides=[override])


def test_lossless_inputs_are_still_accepted() -> None:
    study = load_study(None, overrides=["bending.fit_force_fraction=[0.1, 0.8]", "stalk.outer_diameter_mm=6"])
    assert study.bending.fit_force_fraction == (0.1, 0.8) and study.stalk.outer_diameter_mm == 6.0
    point = study.with_values({"stalk.strands": 4.0, "sliding.load_N": np.float64(0.4), "sliding.strokes": np.int64(3)})
    assert (point.stalk.strands, point.sliding.load_N, point.sliding.strokes) == (4, 0.4, 3)
    assert type(point.sliding.strokes) is int
    with pytest.raises(StudyError, match="stalk.strands = 4.5: must be a valid integer"):
        study.with_values({"stalk.strands": 4.5})


def test_error_messages_show_a_short_excerpt_of_a_huge_value() -> None:
    huge = [[["lol"] * 1000] * 1000] * 1000  # shared lists: cheap to hold, huge to print
    line = _describe_error(
        {
            "loc": ("stalk", "outer_diameter_mm"),
            "type": "float_type",
            "msg": "Input should be a valid number",
            "input": huge,
        },
        "study",
    )
    assert len(line) < 200 and line.startswith("study: stalk.outer_diameter_mm = [[['lol'")
    assert len(show_value("x" * 10_000_000)) <= 60 and len(excerpt("y\n" * 1000)) <= 60
