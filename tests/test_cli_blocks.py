"""`ppbr-sim analyze` and `ppbr-sim sweep --symbolic` through the CLI entry point."""

from __future__ import annotations

import csv
import json

import pytest

from scenarios.cli import main


def _json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("b", [0.1, 0.2, 0.5, 0.8])
def test_analyze_paper_game_json_keys_and_values(capsys, b):
    r = _json(capsys, ["analyze", "--game", "paper", "--prior", str(b), "--json"])
    for key in (
        "goals",
        "actions",
        "prior",
        "h0_optimal",
        "ioc_ceiling",
        "h2_optimal",
        "leverage",
        "action_separable",
        "off_model",
    ):
        assert key in r
    assert r["goals"] == ["T", "L"] and r["actions"] == ["side", "up"]
    assert r["ioc_ceiling"]["side"]["T"] == pytest.approx(2 * b / (1 + b))
    assert r["leverage"] == {"T": ["side"], "L": ["up"]}
    assert r["action_separable"] is True
    assert r["h0_optimal"] == {"T": ["side"], "L": ["side", "up"]}


@pytest.mark.parametrize("b", [0.05, 0.2, 0.7])
def test_analyze_block_game_matches_the_paper_game(capsys, b):
    paper = _json(capsys, ["analyze", "--game", "paper", "--prior", str(b), "--json"])
    block = _json(
        capsys, ["analyze", "--goals", "T,L", "--state", "up", "--prior", str(b), "--json"]
    )
    for key in ("actions", "h0_optimal", "h2_optimal", "leverage", "action_separable", "off_model"):
        assert block[key] == paper[key], key
    for a in ("side", "up"):
        assert block["ioc_ceiling"][a] == pytest.approx(paper["ioc_ceiling"][a])
        assert block["r3_posterior"][a] == pytest.approx(paper["r3_posterior"][a])
    assert block["state"] == [[0, 0, 0], [0, 0, 1]]


def test_analyze_state_given_as_cells_and_readable_table(capsys):
    assert main(["analyze", "--goals", "T,L", "--state", "5,5,0;5,5,1", "--prior", "0.2"]) == 0
    out = capsys.readouterr().out
    assert "leverage: T -> {side}; L -> {up}" in out and "action-separable: yes" in out


def test_analyze_all_pairs_json(capsys):
    r = _json(capsys, ["analyze", "--all-pairs", "--size", "4", "--json"])
    assert r["structures"] == 15
    assert len(r["rows"]) == 105 * 2
    row = next(
        x for x in r["rows"] if x["goals"] == ["L", "T"] and x["state"] == [[0, 0, 0], [0, 0, 1]]
    )
    assert row["action_separable"] is True
    assert row["leverage"] == {"L": ["up"], "T": ["side"]}
    assert {tuple(map(tuple, x["state"])) for x in r["rows"]} == {
        ((0, 0, 0), (0, 0, 1)),
        ((0, 0, 0), (0, 1, 0)),
    }


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["analyze", "--goals", "T,Q"], "unknown goal 'Q'"),
        (["analyze", "--goals", "T,L", "--state", "0,0,0;1,0,1"], "unsupported"),
        (["analyze", "--game", "chess"], "unknown game 'chess'"),
        (["analyze", "--goals", "T,L", "--gamma", "3"], "--gamma"),
        (["analyze", "--goals", "T,L", "--prior", "1.5"], "--prior"),
        (["sweep", "--robots", "r9"], "unknown robot model 'r9'"),
        (["sweep", "--priors", "0.2,x"], "'x'"),
        (["sweep", "--goals", "T,I3-lying"], "one size"),
        (["sweep", "--robot-prefer", "up,,side"], "--robot-prefer"),
    ],
)
def test_cli_errors_name_the_bad_value(capsys, argv, message):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_sweep_symbolic_json_csv_and_png(capsys, tmp_path):
    r = _json(
        capsys,
        [
            "sweep",
            "--symbolic",
            "--goals",
            "T,L",
            "--priors",
            "0.2,0.6",
            "--humans",
            "h2,h0",
            "--robots",
            "ioc,ppbr",
            "--episodes",
            "6",
            "--state",
            "up",
            "--out",
            str(tmp_path),
            "--json",
        ],
    )
    assert len(r["rows"]) == 2 * 2 * 2 * 2
    keys = {"goals", "true_goal", "prior", "human", "robot", "episodes", "success_rate"}
    assert keys <= set(r["rows"][0])
    by = {
        (x["true_goal"], x["prior"], x["human"], x["robot"]): x["success_rate"] for x in r["rows"]
    }
    assert by[("T", 0.2, "h2", "ioc")] == 0.0 and by[("T", 0.2, "h2", "ppbr")] == 1.0
    assert set(r["cross_play"]) == {"h2", "h0"}
    with (tmp_path / "sweep.csv").open() as handle:
        assert len(list(csv.DictReader(handle))) == 16
    assert (tmp_path / "sweep.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


BELOW_A_THIRD = (0.05, 0.15, 0.25, 0.3, 0.33)
ABOVE_A_THIRD = (0.34, 0.5, 0.8, 0.95)


def _sweep_from_empty(capsys, *extra):
    priors = ",".join(map(str, BELOW_A_THIRD + ABOVE_A_THIRD))
    argv = ["sweep", "--symbolic", "--priors", priors, "--humans", "h2", "--episodes", "8"]
    r = _json(capsys, [*argv, *extra, "--json"])
    return {(x["true_goal"], x["prior"], x["robot"]): x["success_rate"] for x in r["rows"]}


def test_sweep_from_empty_robot_places_up_first_as_the_paper_assumes(capsys):
    # Issue 3: IOC fails for T at every b(T) < 1/3, PPBR succeeds at every prior.
    by = _sweep_from_empty(capsys)
    for p in BELOW_A_THIRD:
        assert by[("T", p, "ioc")] == 0.0
    for p in ABOVE_A_THIRD:
        assert by[("T", p, "ioc")] == 1.0
    for p in BELOW_A_THIRD + ABOVE_A_THIRD:
        assert by[("T", p, "ppbr")] == 1.0 and by[("L", p, "ppbr")] == 1.0
    assert by == _sweep_from_empty(capsys, "--robot-prefer", "up")


def test_sweep_robot_prefer_empty_breaks_the_first_tie_at_random(capsys):
    by = _sweep_from_empty(capsys, "--robot-prefer", "")
    ioc_t = [by[("T", p, "ioc")] for p in BELOW_A_THIRD]
    assert any(0.0 < rate < 1.0 for rate in ioc_t)  # the first robot block went both ways


def test_sweep_help_documents_robot_prefer_as_the_papers_assumption(capsys):
    with pytest.raises(SystemExit):
        main(["sweep", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "--robot-prefer LABELS" in text and "paper's assumption" in text
