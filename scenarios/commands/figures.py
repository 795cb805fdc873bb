"""`ppbr-sim figures`: the paper's three figures of the running example (PNG + CSV each)."""

from __future__ import annotations

import argparse
import csv
import io
import math
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ppbr.levels import CONVENTIONS, r1_posterior, r3_posterior
from ppbr.paper_game import paper_game
from scenarios.journal import check_writable, write_text_atomic
from scenarios.parsing import CliError, shown

SIDE, T = 0, 0  # the observed action and the goal whose posterior the figures show
FIG1_BETA_H: tuple[float, ...] = (1.0, 10.0, 100.0, 1e3, 1e4)
FIG2_PRIORS: tuple[float, ...] = (0.01, 0.1, 0.25, 0.5, 0.75)
HEATMAP_PRIOR = 0.01
MAX_RESOLUTION = 1000
"""Grid points per axis at most: the heatmap costs resolution² posteriors (minutes at 1000)."""
HYPER_LABEL = r"hyperbolic regime (leading order): $\beta^H \propto 1/\beta^R$"
EXPO_LABEL = r"exponential regime (leading order): $\beta^H \propto e^{\beta^R \kappa}$"
CONVENTION_NOTE = {
    "paper": r"convention 'paper': $Q^{H2}$ uses R1's $\beta^H\to\infty$ posterior",
    "consistent": r"convention 'consistent': $Q^{H2}$ uses R1 at the same $\beta^H$",
}


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "figures",
        help="write the paper's three figures (PNG) and their data (CSV)",
        description=(
            "Write the running example's figures at s = PartialUp: posterior vs prior "
            "(β^R = 1), posterior vs β^H, and the R3 posterior over (β^R, β^H) at prior 0.01."
        ),
    )
    parser.add_argument("--out", default="figures", help="output folder (default: figures)")
    parser.add_argument(
        "--convention", default="paper", help="R1 model inside Q^H2: paper (default) or consistent"
    )
    parser.add_argument(
        "--resolution", type=int, default=160, help="grid points per axis (default 160)"
    )
    parser.set_defaults(func=_run)


def posterior_pair(
    prior: float, beta_h: float, beta_r: float, convention: str
) -> tuple[float, float]:
    """(b^R1+(T | side), b^R3+(T | side)) in the paper game."""
    game = paper_game(prior)
    r1 = float(r1_posterior(game, beta_h)[SIDE, T])
    r3 = float(r3_posterior(game, beta_h, beta_r, convention)[SIDE, T])
    return r1, r3


def prior_curves(n: int, convention: str) -> list[dict[str, float]]:
    """Figure 1 rows: prior, β^H, R1 and R3 posteriors of T after side, at β^R = 1."""
    rows = []
    for beta_h in FIG1_BETA_H:
        for b in np.linspace(0.0, 1.0, n + 2)[1:-1]:
            r1, r3 = posterior_pair(float(b), beta_h, 1.0, convention)
            rows.append({"prior": float(b), "beta_h": beta_h, "r1": r1, "r3": r3})
    return rows


def beta_h_curves(n: int, convention: str) -> list[dict[str, float]]:
    """Figure 2 rows: β^H (log grid), prior, R1 and R3 posteriors of T after side, β^R = 1."""
    rows = []
    for b in FIG2_PRIORS:
        for beta_h in np.logspace(-1, 5, n):
            r1, r3 = posterior_pair(b, float(beta_h), 1.0, convention)
            rows.append({"beta_h": float(beta_h), "prior": b, "r1": r1, "r3": r3})
    return rows


def kappa(b: float) -> float:
    """κ = 2(1 − 3b)/(1 + b), R1's value gap after side in the exponential regime."""
    return 2 * (1 - 3 * b) / (1 + b)


def regime_lines(beta_r: np.ndarray, b: float) -> tuple[np.ndarray, np.ndarray]:
    """β^H where β^H |A_L| = log((1 − b)/b), with |A_L| at leading order (section 4.3).

    Hyperbolic (β^R → 0): |A_L| ≈ 2pβ^R, p = 2b/(1+b); exponential (β^R → ∞):
    |A_L| ≈ 2e^{−β^R κ}. Beyond these, R3's posterior of T after side passes 1/2.
    """
    log_odds = math.log((1 - b) / b)
    p = 2 * b / (1 + b)
    return log_odds / (2 * p * beta_r), 0.5 * log_odds * np.exp(beta_r * kappa(b))


def heatmap(n: int, convention: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Figure 3: β^R grid, β^H grid and b^R3+(T | side) (rows β^H, columns β^R)."""
    beta_r = np.logspace(-2, 1, n)
    beta_h = np.logspace(-1, 9, n)
    game = paper_game(HEATMAP_PRIOR)
    grid = np.array(
        [[r3_posterior(game, bh, br, convention)[SIDE, T] for br in beta_r] for bh in beta_h]
    )
    return beta_r, beta_h, grid


def write_csv(path: Path, header: Sequence[str], rows: Sequence[Sequence[float]]) -> None:
    """Write a CSV atomically (never a half-written file, whatever stops the command)."""
    stream = io.StringIO(newline="")
    writer = csv.writer(stream)
    writer.writerow(header)
    writer.writerows(rows)
    write_text_atomic(path, stream.getvalue())


def _shades(n: int) -> tuple[np.ndarray, np.ndarray]:
    """n oranges (R1 curves) and n greens (R3 curves), light to dark."""
    import matplotlib.pyplot as plt

    levels = np.linspace(0.35, 0.95, n)
    return plt.get_cmap("Oranges")(levels), plt.get_cmap("Greens")(levels)


def _save(fig: Any, png: Path) -> Path:
    """Lay out, write at 130 dpi and close a figure."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fd, tmp = tempfile.mkstemp(dir=png.parent, prefix=f".{png.name}.", suffix=".png")
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=130)
        os.replace(tmp, png)  # atomic: the old figure or the new one, never half of one
    finally:
        Path(tmp).unlink(missing_ok=True)
        plt.close(fig)
    return png


def figure1(out: Path, n: int, convention: str) -> list[Path]:
    import matplotlib.pyplot as plt

    rows = prior_curves(n, convention)
    csv_path = out / "fig1_prior_to_posterior.csv"
    write_csv(csv_path, ["prior", "beta_h", "r1", "r3"], [list(r.values()) for r in rows])
    fig, ax = plt.subplots(figsize=(7, 5))
    for beta_h, c1, c3 in zip(FIG1_BETA_H, *_shades(len(FIG1_BETA_H)), strict=True):
        sel = [r for r in rows if r["beta_h"] == beta_h]
        x = [r["prior"] for r in sel]
        ax.plot(x, [r["r1"] for r in sel], color=c1, label=rf"R1 (IOC), $\beta^H$={beta_h:g}")
        ax.plot(x, [r["r3"] for r in sel], color=c3, label=rf"R3 (PPBR), $\beta^H$={beta_h:g}")
    b = np.linspace(0, 1, 200)
    ax.plot(b, 2 * b / (1 + b), "k--", lw=1.5, label="IOC ceiling 2b/(1+b)")
    ax.plot(b, b, ":", color="gray", label="no update (posterior = prior)")
    ax.axhline(0.5, color="k", lw=0.6, alpha=0.5)
    ax.set_xlabel("prior b(T)")
    ax.set_ylabel("posterior b+(T | side)")
    ax.set_title(
        rf"Posterior vs prior at PartialUp, $\beta^R$ = 1" f"\n{CONVENTION_NOTE[convention]}"
    )
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1.02)
    ax.legend(fontsize=7, ncol=2, loc="lower right")
    return [_save(fig, out / "fig1_prior_to_posterior.png"), csv_path]


def figure2(out: Path, n: int, convention: str) -> list[Path]:
    import matplotlib.pyplot as plt

    rows = beta_h_curves(n, convention)
    csv_path = out / "fig2_posterior_vs_beta_h.csv"
    write_csv(csv_path, ["beta_h", "prior", "r1", "r3"], [list(r.values()) for r in rows])
    fig, ax = plt.subplots(figsize=(9, 5))
    for b, c1, c3 in zip(FIG2_PRIORS, *_shades(len(FIG2_PRIORS)), strict=True):
        sel = [r for r in rows if r["prior"] == b]
        x = [r["beta_h"] for r in sel]
        ax.plot(x, [r["r1"] for r in sel], "--", color=c1, label=f"R1 (IOC), b(T)={b:g}")
        ax.plot(x, [r["r3"] for r in sel], color=c3, label=f"R3 (PPBR), b(T)={b:g}")
    ax.axhline(0.5, color="k", ls="--", lw=1.2, label="decision boundary b = 1/2")
    ax.set_xscale("log")
    ax.set_xlabel(r"human rationality $\beta^H$")
    ax.set_ylabel("posterior b+(T | side)")
    ax.set_title(
        rf"Posterior vs $\beta^H$ at PartialUp, $\beta^R$ = 1" f"\n{CONVENTION_NOTE[convention]}"
    )
    ax.set_ylim(0, 1.02)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return [_save(fig, out / "fig2_posterior_vs_beta_h.png"), csv_path]


def figure3(out: Path, n: int, convention: str) -> list[Path]:
    import matplotlib.pyplot as plt

    beta_r, beta_h, grid = heatmap(n, convention)
    csv_path = out / "fig3_r3_heatmap.csv"
    write_csv(
        csv_path,
        ["beta_r", "beta_h", "r3"],
        [[br, bh, grid[i, j]] for i, bh in enumerate(beta_h) for j, br in enumerate(beta_r)],
    )
    fig, ax = plt.subplots(figsize=(7, 5))
    mesh = ax.pcolormesh(beta_r, beta_h, grid, shading="auto", cmap="viridis", vmin=0, vmax=1)
    fig.colorbar(mesh, ax=ax, label="R3 posterior b+(T | side)")
    ax.contour(beta_r, beta_h, grid, levels=[0.5], colors="white", linewidths=1.2)
    hyper, expo = regime_lines(beta_r, HEATMAP_PRIOR)
    low, high = beta_r <= 1.0, beta_r >= 1.0  # each asymptote drawn bold in its own regime
    ax.plot(beta_r[low], hyper[low], "--", color="red", lw=2, label=HYPER_LABEL)
    ax.plot(beta_r[~low], hyper[~low], ":", color="red", lw=1)
    ax.plot(beta_r[high], expo[high], "--", color="orange", lw=2, label=EXPO_LABEL)
    ax.plot(beta_r[~high], expo[~high], ":", color="orange", lw=1)
    ax.plot([], [], color="white", label="computed contour b+ = 1/2")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_ylim(beta_h[0], beta_h[-1])
    ax.set_xlabel(r"robot rationality $\beta^R$")
    ax.set_ylabel(r"human rationality $\beta^H$")
    ax.set_title(
        f"R3 posterior at PartialUp, prior b(T) = {HEATMAP_PRIOR}, "
        rf"$\kappa$ = {kappa(HEATMAP_PRIOR):.3f}"
        f"\n{CONVENTION_NOTE[convention]}"
    )
    ax.legend(fontsize=7, loc="upper left", facecolor="lightgray")
    return [_save(fig, out / "fig3_r3_heatmap.png"), csv_path]


def write_figures(out: Path, resolution: int, convention: str) -> list[Path]:
    """All three figures and their CSVs; returns the paths written."""
    import matplotlib

    matplotlib.use("Agg")
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for make in (figure1, figure2, figure3):
        paths.extend(make(out, resolution, convention))
    return paths


def prepare_folder(text: str) -> Path:
    """--out as a folder that exists and can be written, checked before any figure is made."""
    out = Path(text)
    try:
        if out.exists() and not out.is_dir():
            raise CliError(f"--out {shown(text)} exists and is not a folder")
        out.mkdir(parents=True, exist_ok=True)
        check_writable(out)
    except (OSError, ValueError) as exc:
        reason = getattr(exc, "strerror", None) or str(exc)
        raise CliError(f"--out {shown(text)} cannot be written: {reason}") from None
    return out


def _run(args: argparse.Namespace) -> int:
    if args.convention not in CONVENTIONS:
        raise CliError(
            f"--convention: unknown convention {shown(args.convention)}; "
            f"choose from {', '.join(CONVENTIONS)}"
        )
    if not 4 <= args.resolution <= MAX_RESOLUTION:
        raise CliError(
            f"--resolution must be between 4 and {MAX_RESOLUTION}, got {args.resolution}"
        )
    out = prepare_folder(args.out)
    for path in write_figures(out, args.resolution, args.convention):
        print(path)
    return 0
