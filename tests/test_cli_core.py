"""`ppbr-sim posterior`, `ppbr-sim figures`, the core benchmark and `analysis_report`."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from ppbr.levels import r1_posterior, r3_posterior
from ppbr.paper_game import paper_game
from ppbr.random_game import random_game
from ppbr.report import analysis_report
from scenarios.benchmarks import core as bench_core
from scenarios.cli import main


def run_json(capsys: pytest.CaptureFixture[str], *argv: str) -> dict[str, object]:
    assert main(list(argv)) == 0
    return json.loads(capsys.readouterr().out)


def test_posterior_json_at_the_limit(capsys: pytest.CaptureFixture[str]) -> None:
    out = run_json(capsys, "posterior", "--game", "paper", "--prior", "0.2", "--json")
    assert out["r1"] == pytest.approx({"T": 0.4 / 1.2, "L": 0.8 / 1.2}, rel=1e-12)
    assert out["r3"] == {"T": 1.0, "L": 0.0}
    assert out["beta_h"] == "inf" and out["off_model"] is False


@pytest.mark.parametrize("convention", ["paper", "consistent"])
def test_posterior_json_matches_the_levels(
    capsys: pytest.CaptureFixture[str], convention: str
) -> None:
    out = run_json(
        capsys, "posterior", "--prior", "0.1", "--beta-h", "7", "--beta-r", "0.5",
        "--action", "up", "--convention", convention, "--json",
    )  # fmt: skip
    game = paper_game(0.1)
    assert out["r1"]["T"] == pytest.approx(r1_posterior(game, 7.0)[1, 0], rel=1e-12)  # type: ignore[index]
    assert out["r3"]["T"] == pytest.approx(r3_posterior(game, 7.0, 0.5, convention)[1, 0])  # type: ignore[index]


def test_posterior_table(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["posterior", "--prior", "0.01", "--beta-r", "inf"]) == 0
    out = capsys.readouterr().out
    assert "R1 (IOC)" in out and "R3 (PPBR)" in out and "0.0100" in out


@pytest.mark.parametrize(
    ("argv", "named"),
    [
        (["--beta-h", "-1"], "'-1'"),
        (["--beta-r", "fast"], "'fast'"),
        (["--beta-h", "nan"], "'nan'"),
        (["--prior", "1.5"], "'1.5'"),
        (["--action", "down"], "'down'"),
        (["--game", "tetris"], "'tetris'"),
        (["--convention", "literal"], "'literal'"),
    ],
)
def test_posterior_errors_name_the_bad_value(
    capsys: pytest.CaptureFixture[str], argv: list[str], named: str
) -> None:
    assert main(["posterior", *argv]) == 2
    err = capsys.readouterr().err
    assert named in err and err.count("\n") == 1


def test_figures_write_pngs_and_csvs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["figures", "--out", str(tmp_path), "--resolution", "6"]) == 0
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == sorted(
        f"fig{i}_{stem}.{ext}"
        for i, stem in ((1, "prior_to_posterior"), (2, "posterior_vs_beta_h"), (3, "r3_heatmap"))
        for ext in ("png", "csv")
    )
    for png in tmp_path.glob("*.png"):
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with (tmp_path / "fig1_prior_to_posterior.csv").open() as stream:
        rows = list(csv.DictReader(stream))
    assert len(rows) == 5 * 6
    for row in rows[::7]:
        b, beta_h = float(row["prior"]), float(row["beta_h"])
        game = paper_game(b)
        assert float(row["r1"]) == pytest.approx(r1_posterior(game, beta_h)[0, 0], rel=1e-12)
        assert float(row["r3"]) == pytest.approx(r3_posterior(game, beta_h, 1.0)[0, 0])
        assert float(row["r1"]) <= 2 * b / (1 + b) + 1e-12
    with (tmp_path / "fig3_r3_heatmap.csv").open() as stream:
        cells = list(csv.DictReader(stream))
    assert len(cells) == 36
    corner = cells[-1]  # the largest β^R and β^H
    assert float(corner["r3"]) == pytest.approx(
        r3_posterior(paper_game(0.01), float(corner["beta_h"]), float(corner["beta_r"]))[0, 0]
    )


def test_figures_reject_bad_options(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["figures", "--out", str(tmp_path), "--convention", "x"]) == 2
    assert main(["figures", "--out", str(tmp_path), "--resolution", "1"]) == 2
    file = tmp_path / "file"
    file.write_text("")
    assert main(["figures", "--out", str(file)]) == 2
    assert "'x'" in capsys.readouterr().err


def test_core_benchmark_pieces() -> None:
    suite = bench_core.series([(2, 2, 2), (4, 4, 4)], repeat=1, seed=0)
    rows = suite["rows"]
    assert [r["size"] for r in rows] == [8, 64]  # type: ignore[index]
    assert all(r["ppbr_s"] > 0 and r["oracle_s"] > 0 for r in rows)  # type: ignore[union-attr]
    assert math.isnan(suite["slope_ppbr"])  # type: ignore[arg-type]  # sizes below FIT_FROM
    assert bench_core.slope([40000, 80000], [1.0, 2.0]) == pytest.approx(1.0)
    game = random_game(np.random.default_rng(0), 3, 2, 2)
    values, policy = bench_core.oracle_solution(game)
    assert values.tolist() == game.q_team.reshape(3, -1).max(axis=1).tolist()
    assert np.allclose(policy.sum(axis=2), 1.0)


REPORT_KEYS = {
    "goals", "actions", "prior", "h0_optimal", "ioc_ceiling", "h2_optimal", "leverage",
    "action_separable", "off_model",
}  # fmt: skip


def test_analysis_report_on_the_paper_game() -> None:
    report = analysis_report(paper_game(0.2))
    assert REPORT_KEYS <= set(report)
    json.dumps(report, allow_nan=False)
    assert report["h0_optimal"] == {"T": ["side"], "L": ["side", "up"]}
    assert report["ioc_ceiling"]["side"]["T"] == pytest.approx(0.4 / 1.2)  # type: ignore[index]
    assert report["h2_optimal"] == {"T": ["side"], "L": ["up"]}
    assert report["leverage"] == {"T": ["side"], "L": ["up"]}
    assert report["action_separable"] is True
    assert report["off_model"] == {"side": False, "up": False}


def test_analysis_report_on_any_game() -> None:
    rng = np.random.default_rng(5)
    for _ in range(20):
        game = random_game(rng, 3, 4, 3, ragged=True, sparse_prior=True)
        for beta_h, convention in ((math.inf, "paper"), (2.0, "consistent")):
            report = analysis_report(game, beta_r=0.5, beta_h=beta_h, convention=convention)
            assert REPORT_KEYS <= set(report)
            json.dumps(report, allow_nan=False)
            assert set(report["off_model"]) == set(game.human_actions)  # type: ignore[arg-type]


def test_analysis_report_flags_off_model_actions() -> None:
    from ppbr.game import AssistanceGame

    game = AssistanceGame(
        goals=("a", "b"),
        human_actions=("x", "y", "w"),
        robot_actions=(("p", "q"),) * 3,
        q_team=[[[2.0, 0.0], [0.0, 1.0], [0.0, 0.0]], [[0.0, 1.0], [2.0, 0.0], [0.0, 0.0]]],
        q_h0=[[1.0, 0.0, -1.0], [0.0, 1.0, -1.0]],
        prior=[0.4, 0.6],
    )
    report = analysis_report(game)
    assert report["off_model_r1"] == {"x": False, "y": False, "w": True}
    assert report["off_model"]["w"] is True  # type: ignore[index]
    # Equal regret under both goals and one optimal action each: the limit is the prior.
    assert report["ioc_ceiling"]["w"] == pytest.approx({"a": 0.4, "b": 0.6})  # type: ignore[index]


@pytest.mark.parametrize("beta_r", ["0", "inf"])
def test_analyze_accepts_every_beta_r_and_omits_algorithm1_outside_it(
    capsys: pytest.CaptureFixture[str], beta_r: str
) -> None:
    # --beta-r takes [0, inf] like every β; Algorithm 1 is defined for finite β^R > 0 only.
    r = run_json(
        capsys, "analyze", "--game", "paper", "--prior", "0.2", "--beta-r", beta_r, "--json"
    )
    assert r["algorithm1"] is None
    for action, posterior in r["r3_posterior"].items():  # type: ignore[union-attr]
        assert math.isclose(sum(posterior.values()), 1.0), action
    finite = run_json(capsys, "analyze", "--game", "paper", "--prior", "0.2", "--json")
    assert finite["algorithm1"] == {
        "action_separable": True,
        "leverage": {"T": ["side"], "L": ["up"]},
    }
