"""The measured-data CSV of `bionic reconcile`: schema, validation messages, replicates."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import pandas as pd
import pytest

from bionic.app import main
from bionic.errors import DataError
from bionic.reconcile.measured import parse_measured, read_measured


def _csv(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "measured.csv"
    path.write_text(text, encoding="utf-8")
    return path


def test_stated_uncertainties_and_conditions(tmp_path: Path) -> None:
    path = _csv(
        tmp_path,
        "kind,id,span_mm,stalk_diameter_mm,bending_modulus_Pa,u_bending_modulus_Pa\n"
        "bending,a,30,4,2.5e9,2.5e7\n"
        "bending,b,70,6,2.6e9,2.6e7\n",
    )
    data = read_measured(path)
    assert data.n == 2 and data.uncertainty == "stated"
    assert data.conditions == ["stalk_diameter_mm", "span_mm"]
    assert data.condition_values(0) == {"stalk_diameter_mm": 4.0, "span_mm": 30.0}
    assert data.observations["u"].tolist() == [2.5e7, 2.6e7]


def test_replicates_are_pooled(tmp_path: Path) -> None:
    # two groups of replicates: pooled within-group sd = sqrt((2 + 8) / 2) = sqrt(5); u = sd / sqrt(n)
    path = _csv(
        tmp_path,
        "kind,span_mm,bending_modulus_Pa\nbending,30,10e9\nbending,30,12e9\nbending,70,20e9\nbending,70,24e9\n",
    )
    data = read_measured(path)
    obs = data.observations
    assert data.uncertainty == "replicates" and data.n == 2
    assert obs["value"].tolist() == [11.0e9, 22.0e9]
    assert obs["u"].tolist() == pytest.approx([math.sqrt(5) * 1e9 / math.sqrt(2)] * 2, rel=1e-12)
    assert obs["label"].tolist() == ["row1+row2", "row3+row4"]


def test_relative_and_scatter_uncertainty(tmp_path: Path) -> None:
    path = _csv(tmp_path, "kind,span_mm,bending_modulus_Pa\nbending,30,2e9\nbending,70,3e9\n")
    assert read_measured(path, u_rel=0.02).observations["u"].tolist() == pytest.approx([4e7, 6e7])
    scatter = read_measured(path)
    assert scatter.uncertainty == "scatter" and scatter.notes


@pytest.mark.parametrize(
    "text, message",
    [
        ("kind,span_mm,foo\nbending,30,1\n", "unknown column 'foo'"),
        ("span_mm,bending_modulus_Pa\n30,2e9\n", "column 'kind' is required"),
        ("kind,bending_modulus_Pa\ntorsion,2e9\n", "line 2: kind = 'torsion': allowed values are bending, sliding"),
        (
            "kind,bending_modulus_Pa\nbending,-3\n",
            "line 2: bending_modulus_Pa = -3: allowed range is > 100000 and <= 1e+13",
        ),
        ("kind,bending_modulus_Pa\nbending,abc\n", "bending_modulus_Pa = 'abc': not a number"),
        ("kind,span_mm,bending_modulus_Pa\nbending,0.1,2e9\n", "span_mm = 0.1: allowed range is > 1 and <= 1000"),
        (
            "kind,load_N,bending_modulus_Pa\nbending,0.5,2e9\n",
            "load_N = '0.5': not a condition of a bending experiment",
        ),
        ("kind,friction_coefficient\nbending,0.3\n", "a sliding response in a bending row"),
        ("kind,u_friction_coefficient\nsliding,0.1\n", "without its response column"),
        (
            "kind,plate_kind,friction_coefficient\nsliding,wavy,0.3\n",
            "plate_kind = 'wavy': allowed values are smooth, bumped",
        ),
        (
            "kind,bending_modulus_Pa,u_bending_modulus_Pa\nbending,2e9,0\n",
            "u_bending_modulus_Pa = 0: allowed range is > 0",
        ),
        (
            "kind,span_mm,bending_modulus_Pa,u_bending_modulus_Pa\nbending,30,2e9,1e7\nbending,70,2.1e9,\n",
            "some values have an uncertainty",
        ),
        (
            "kind,bending_modulus_Pa,u_bending_modulus_Pa\nbending,2e9,1e7\nbending,2.1e9,\n",
            "give u_bending_modulus_Pa on all of them or on none",
        ),
        ("kind,bending_modulus_Pa\nbending,\n", "no response value"),
    ],
)
def test_bad_rows_name_line_column_value(tmp_path: Path, text: str, message: str) -> None:
    with pytest.raises(DataError) as info:
        read_measured(_csv(tmp_path, text))
    assert message in str(info.value)
    assert "\n" not in str(info.value)


def test_missing_file_and_bad_u_rel(tmp_path: Path) -> None:
    with pytest.raises(DataError, match="no such file"):
        read_measured(tmp_path / "absent.csv")
    with pytest.raises(DataError, match="--u-rel 1.5"):
        parse_measured(pd.DataFrame({"kind": ["bending"], "bending_modulus_Pa": ["2e9"]}), u_rel=1.5)


def test_cli_bad_measured_file_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _csv(tmp_path, "kind,bending_modulus_Pa\nbending,-1\n")
    code = main(["reconcile", "--measured", str(path), "--workspace", str(tmp_path / "runs"), "--profile", "quick"])
    err = capsys.readouterr().err
    assert code == 2
    assert "bending_modulus_Pa = -1" in err and err.count("\n") == 1


def test_cli_checks_the_csv_before_it_loads_the_workflow(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """A bad CSV gets its one-line error with only the CSV reader loaded: the reconcile workflow
    (statsmodels, scipy.stats, the run kinds: ~3 s of imports) is not imported first."""
    monkeypatch.setitem(sys.modules, "bionic.reconcile.workflow", None)  # importing it now raises
    path = _csv(tmp_path, "kind,id,kind\nbending,s1,bending\n")
    code = main(["reconcile", "--measured", str(path), "--workspace", str(tmp_path / "runs"), "--profile", "quick"])
    err = capsys.readouterr().err
    assert code == 2, err
    assert "'kind' appears twice" in err and err.count("\n") == 1


def test_cli_requires_measured(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["reconcile", "--workspace", str(tmp_path / "runs")])
    assert code == 2
    assert "--measured" in capsys.readouterr().err


EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "measured"


def test_line_numbers_count_the_skipped_comment_and_blank_lines(tmp_path: Path) -> None:
    # the shipped example starts with two comment lines: a bad cell in its 3rd data row is on
    # the line an editor shows, not on "row + 2"
    lines = (EXAMPLES / "hidden_effect_bending.csv").read_text(encoding="utf-8").splitlines()
    header = next(i for i, line in enumerate(lines) if line.startswith("kind,"))
    target = header + 3  # 0-based index of the 3rd data row
    lines[target] = ",".join(lines[target].split(",")[:-2] + ["lots", "1e7"])
    lines.insert(header + 2, "")  # a blank line between data rows counts too
    path = _csv(tmp_path, "\n".join(lines) + "\n")
    with pytest.raises(DataError, match=f"line {target + 2}: bending_modulus_Pa = 'lots': not a number"):
        read_measured(path)
    assert read_measured(EXAMPLES / "hidden_effect_bending.csv").rows_read == 6


@pytest.mark.parametrize(
    "data, message",
    [
        (b"kind,id,kind,bending_modulus_Pa\nbending,a,bending,2e9\n", "line 1: column 'kind' appears twice"),
        (b"# c\nkind,bending_modulus_Pa\nbending,2e9,7\n", "line 3: 3 cells, the header has 2 columns"),
        (b"kind,id,bending_modulus_Pa\nbending,a,2e9\nbending,\xff,2e9\n", "line 3 column 2: not UTF-8"),
        (b"# only a comment\n\n", "no header row"),
    ],
)
def test_malformed_csv_is_one_line_naming_the_line(tmp_path: Path, data: bytes, message: str) -> None:
    path = tmp_path / "measured.csv"
    path.write_bytes(data)
    with pytest.raises(DataError, match=message) as info:
        read_measured(path)
    assert "\n" not in str(info.value)
    with pytest.raises(DataError, match="is a folder"):
        read_measured(tmp_path)


def test_short_rows_are_padded_and_a_bom_is_ignored(tmp_path: Path) -> None:
    path = tmp_path / "measured.csv"
    path.write_bytes("\ufeffkind,id,bending_modulus_Pa\nbending,a,2e9\nbending,b\n".encode())
    with pytest.raises(DataError, match="line 3: no response value"):
        read_measured(path)
    path.write_bytes("\ufeffkind,id,bending_modulus_Pa\nbending,a,2e9\n".encode())
    assert read_measured(path, u_rel=0.01).observations["label"].tolist() == ["a"]
