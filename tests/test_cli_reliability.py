"""Issue 9 regressions: bad input is one line and exit 2 before any work, outputs are checked
before they are needed, earlier results are never mixed with new ones, JSON is written whole.

Each test runs the real entry point in-process (`scenarios.cli.main`), nothing mocked. On the
code before the fix each of them failed: a traceback, an exit 1 after MuJoCo loaded, a file
written where the name pointed, or a whole episode played before the error.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

import pytest

from scenarios.cli import main
from scenarios.fuzz_cases import BASE, toml_text

UNWRITABLE = Path("/sys")
"""A folder no process may create files in, root included (sysfs), on Linux."""


def _error_line(capsys: pytest.CaptureFixture[str]) -> str:
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1, captured.err
    assert " error: " in lines[0] and "Traceback" not in captured.err
    assert "Warning" not in captured.err
    return lines[0]


def _scenario(tmp_path: Path, **changes: Any) -> str:
    raw = {k: v for k, v in (BASE | changes).items() if v is not None}
    path = tmp_path / "s.toml"
    path.write_text(toml_text(raw))
    return str(path)


def _run_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str], scenario: str,
                 *extra: str) -> str:
    """`run` exits 2 with one line, and writes nothing (no out/, no --out folder)."""
    os.chdir(tmp_path)
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main(["run", scenario, "--no-record", "--out", str(tmp_path / "o"), *extra]) == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == before
    return _error_line(capsys)


@pytest.fixture(autouse=True)
def _keep_cwd() -> Any:
    cwd = os.getcwd()
    yield
    os.chdir(cwd)


# ------------------------------------------------------------------ a name is a name


@pytest.mark.parametrize("name", ["{tmp}/abs-target", "../../escape", "a/b", "x\0y", "..",
                                  ".hidden", "x" * 5000])
def test_scenario_name_is_a_plain_name(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], name: str
) -> None:
    work = tmp_path / "a" / "b"
    work.mkdir(parents=True)
    os.chdir(work)
    scenario = _scenario(work, name=name.replace("{tmp}", str(tmp_path)))
    assert main(["run", scenario, "--no-record"]) == 2
    line = _error_line(capsys)
    assert "field 'name'" in line and len(line) < 400
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["a", "b", "s.toml"]  # nothing else


# ------------------------------------------------------------------ options before physics


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"human": "scripted"}, "human_options.script"),
        ({"human": "h2", "human_options": {"epsilon": 0.2}}, "human_options.epsilon"),
        ({"human": "noisy", "human_options": {"epsilon": 1.5}}, "human_options.epsilon"),
        ({"human": "noisy", "human_options": {"epsilon": "lots"}}, "human_options.epsilon"),
        ({"human": "scripted", "human_options": {"script": ["sideways"]}},
         "human_options.script"),
        ({"human_options": {"beta_h": 3.0}}, "human_options.beta_h"),
        ({"human_options": {"gamma": 0.5}}, "human_options.gamma"),
        ({"robot_options": {"beta_r": 2.0}}, "robot_options.beta_r"),
        ({"robot_options": {"convention": "paper"}}, "robot_options.convention"),
        ({"robot_options": {"prefer": ["upward"]}}, "robot_options.prefer"),
        ({"robot_options": {"prefer": "up"}}, "robot_options.prefer"),
        ({"robot_options": {"abstain_off_model": "yes"}}, "robot_options.abstain_off_model"),
        ({"robot_options": {"temperature": 2}}, "robot_options.temperature"),
    ],
)
def test_every_option_is_checked_before_the_simulation(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], changes: dict[str, Any], field: str
) -> None:
    line = _run_refused(tmp_path, capsys, _scenario(tmp_path, **changes))
    assert f"'{field}'" in line or f"field '{field}" in line, line


def test_shipped_scenarios_pass_the_option_checks(capsys: pytest.CaptureFixture[str]) -> None:
    from scenarios.scenario import load, shipped_names

    for name in shipped_names():
        assert load(name).name == name


# ------------------------------------------------------------------ tracebacks on bad input


def test_non_utf8_scenario_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "s.toml"
    path.write_bytes(b"\xff\xfe" + toml_text(BASE).encode())
    assert "not UTF-8" in _run_refused(tmp_path, capsys, str(path))


def test_unreadable_scenario_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "s.toml"
    path.symlink_to("/proc/self/mem")  # exists, and reading it fails even for root (EIO)
    assert "cannot read" in _run_refused(tmp_path, capsys, str(path))


def test_folder_named_toml_is_called_a_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "x.toml").mkdir()
    assert "is a folder" in _run_refused(tmp_path, capsys, str(tmp_path / "x.toml"))


@pytest.mark.parametrize("robots", [[","], [" , "], [",", "--workers", "1"], ["x" * 5000]])
def test_run_robot_list_names_a_robot(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], robots: list[str]
) -> None:
    line = _run_refused(tmp_path, capsys, "corrigibility", "--robot", *robots)
    assert "--robot" in line and len(line) < 300


@pytest.mark.parametrize(
    "argv",
    [
        ["place", "--seed", "-1"],
        ["place", "--trials", "1", "--seed", "-7"],
        ["sweep", "--symbolic", "--seed", "-1"],
        ["run", "corrigibility", "--seed", "-1"],
        ["run", "corrigibility", "--seed", "abc"],
        ["run", "corrigibility", "--workers", "many"],
        ["analyze", "--goals", "T,L", "--state", "1,2,3;" * 900],
        ["analyze", "--convention", "x" * 5000],
        ["posterior", "--action", "x" * 5000],
        ["run", "x" * 5000],
        ["run", "corrigibility", "x" * 5000],
    ],
)
def test_bad_arguments_are_one_short_line(
    argv: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(argv) == 2
    line = _error_line(capsys)
    assert "x" * 101 not in line and "1,2,3;" * 20 not in line and len(line) < 500


@pytest.mark.parametrize("flag", ["--beta-h", "--beta-r"])
def test_huge_finite_beta_is_refused_not_warned(
    flag: str, capsys: pytest.CaptureFixture[str]
) -> None:
    """β = 1e308 overflowed inside the levels: a RuntimeWarning on stderr beside the output."""
    assert main(["analyze", "--goals", "T,L", "--state", "side", flag, "1e308", "--json"]) == 2
    assert "'inf'" in _error_line(capsys)
    assert main(["analyze", "--goals", "T,L", "--state", "side", flag, "inf", "--json"]) == 0
    capsys.readouterr()


# ------------------------------------------------------------------ outputs checked first


def test_run_into_an_unwritable_folder_is_refused_before_playing(
    capsys: pytest.CaptureFixture[str],
) -> None:
    if not UNWRITABLE.is_dir() or os.access(UNWRITABLE, os.W_OK) and _can_create(UNWRITABLE):
        pytest.skip("no unwritable folder on this system")
    assert main(["run", "corrigibility", "--no-record", "--out", str(UNWRITABLE)]) == 2
    assert "cannot be written" in _error_line(capsys)


def test_figures_out_is_checked_before_the_figures(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "afile").write_text("x")
    assert main(["figures", "--out", str(tmp_path / "afile" / "sub"), "--resolution", "4"]) == 2
    assert "--out" in _error_line(capsys)
    assert main(["figures", "--out", str(tmp_path / "afile")]) == 2
    assert "not a folder" in _error_line(capsys)
    if UNWRITABLE.is_dir() and not _can_create(UNWRITABLE):
        assert main(["figures", "--out", str(UNWRITABLE)]) == 2
        assert "cannot be written" in _error_line(capsys)


def _can_create(folder: Path) -> bool:
    try:
        (folder / ".ppbr-probe").touch()
    except OSError:
        return False
    (folder / ".ppbr-probe").unlink()
    return True


# ------------------------------------------------------------------ earlier results


@pytest.mark.parametrize("old", ["ppbr.json", "ioc.rrd", "ppbr.steps.jsonl", "oracle.mp4"])
def test_earlier_results_are_not_mixed_without_force(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], old: str
) -> None:
    (tmp_path / old).write_text("{}\n")
    assert main(["run", "corrigibility", "--no-record", "--out", str(tmp_path)]) == 2
    assert "--force" in _error_line(capsys)
    assert (tmp_path / old).read_text() == "{}\n"


def test_force_removes_every_earlier_result_first(tmp_path: Path) -> None:
    from scenarios.commands.run import RESULT_SUFFIXES, _prepare_out

    old = [tmp_path / f"{r}{s}" for r in ("ppbr", "ioc", "oracle") for s in RESULT_SUFFIXES]
    for path in old:
        path.write_text("old")
    (tmp_path / "notes.txt").write_text("mine")
    _prepare_out(tmp_path, force=True)
    assert not any(p.exists() for p in old)
    assert (tmp_path / "notes.txt").read_text() == "mine"  # only a run's own files go


def test_run_help_says_what_happens_to_earlier_results(
    capsys: pytest.CaptureFixture[str],
) -> None:
    with pytest.raises(SystemExit):
        main(["run", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "--force" in text and "refused unless --force" in text
    assert "interrupted" in text and ".steps.jsonl" in text


# ------------------------------------------------------------------ crash-safe files


def test_write_json_is_strict_and_leaves_no_temporary(tmp_path: Path) -> None:
    from scenarios.journal import write_json

    path = tmp_path / "r.json"
    write_json(path, {"a": math.nan, "b": [math.inf, -math.inf], "c": (1, 2)})
    assert json.loads(path.read_text()) == {"a": "nan", "b": ["inf", "-inf"], "c": [1, 2]}
    assert [p.name for p in tmp_path.iterdir()] == ["r.json"]


def test_write_json_failure_keeps_the_old_file(tmp_path: Path) -> None:
    from scenarios.journal import write_json

    path = tmp_path / "r.json"
    write_json(path, {"old": True})
    with pytest.raises(TypeError):
        write_json(path, {"new": object()})
    assert json.loads(path.read_text()) == {"old": True}
    assert [p.name for p in tmp_path.iterdir()] == ["r.json"]


def test_journal_keeps_lines_and_skips_a_torn_tail(tmp_path: Path) -> None:
    from scenarios.events import FaultRaised
    from scenarios.journal import JournalObserver, read_journal

    path = tmp_path / "j.steps.jsonl"
    journal = JournalObserver(path)
    journal.notify(FaultRaised(3, "robot", "interrupted", "KeyboardInterrupt", "interrupted"))
    with path.open("a") as stream:  # what SIGKILL mid-write leaves
        stream.write('{"event": "step", "ste')
    lines = read_journal(path)
    assert [e["event"] for e in lines] == ["fault"] and lines[0]["step"] == 3
    journal.close()
