"""The command line's shared parsers and its one error type (exit 2, one line on stderr)."""

from __future__ import annotations

import math
import re

ECHO_LIMIT = 100
"""Characters of a bad value echoed in an error message; longer input is cut."""
MESSAGE_LIMIT = 400
"""Characters of a whole error line; a library's message that quotes a long value is cut."""
MAX_FINITE_BETA = 1e15
"""The largest finite β accepted: beyond it β is the rational limit in double precision
(exp(-β·gap) underflows for every value gap above the 1e-9 tie tolerance), so say inf; near
1e308, β·Q overflows."""
_LONG_QUOTE = re.compile(r"'((?:[^'\\\n]|\\.){" + str(ECHO_LIMIT) + r",})'")


class CliError(Exception):
    """A user error: printed as one line on stderr, exit status 2."""


def shown(text: object) -> str:
    """A value as an error message quotes it: repr, cut to `ECHO_LIMIT` characters."""
    quoted = repr(text)
    return quoted if len(quoted) <= ECHO_LIMIT else quoted[: ECHO_LIMIT - 3] + "..."


def cut(text: str, limit: int = ECHO_LIMIT) -> str:
    """Plain text (a key, a path) cut to `limit` characters, for messages that name it."""
    return text if len(text) <= limit else text[: limit - 3] + "..."


def clip(message: str) -> str:
    """An error message as one line: quoted values longer than ECHO_LIMIT cut, newlines
    folded, the whole cut to MESSAGE_LIMIT."""
    text = _LONG_QUOTE.sub(lambda m: m.group(0)[: ECHO_LIMIT - 4] + "...'", message)
    words = [w if len(w) <= ECHO_LIMIT else w[: ECHO_LIMIT - 3] + "..." for w in text.split()]
    text = " ".join(words)
    return text if len(text) <= MESSAGE_LIMIT else text[: MESSAGE_LIMIT - 3] + "..."


def parse_beta(text: str, flag: str) -> float:
    """A β from the command line: a number ≥ 0 or 'inf'."""
    try:
        value = float(text)
    except ValueError:
        raise CliError(f"{flag} must be a number >= 0 or 'inf', got {shown(text)}") from None
    if math.isnan(value) or value < 0:
        raise CliError(f"{flag} must be a number >= 0 or 'inf', got {shown(text)}")
    if MAX_FINITE_BETA < value < math.inf:
        raise CliError(
            f"{flag} must be at most {MAX_FINITE_BETA:g} or 'inf' (beyond it a finite β is the "
            f"rational limit in double precision), got {shown(text)}"
        )
    return value


def parse_unit_interval(text: str, option: str, noun: str = "a number") -> float:
    """A number in [0, 1] from the command line (NaN fails the range check)."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not 0.0 <= value <= 1.0:
        raise CliError(f"{option} must be {noun} in [0, 1], got {shown(text)}")
    return value


def parse_prior(text: str) -> float:
    """A prior probability in [0, 1] from the command line."""
    return parse_unit_interval(text, "--prior", "a probability")


def parse_gamma(text: str) -> float:
    """γ in [0, 1] from the command line."""
    return parse_unit_interval(text, "--gamma")


def split_names(text: str, flag: str) -> list[str]:
    """A comma-separated list of names (at least one, none empty)."""
    names = [n.strip() for n in text.split(",")]
    if not names or any(not n for n in names):
        raise CliError(f"{flag} must be a comma-separated list of names, got {shown(text)}")
    return names


def check_count(value: int | None, flag: str, least: int) -> None:
    """An integer option that must be at least `least` (None: not given)."""
    if value is not None and value < least:
        raise CliError(f"{flag} must be at least {least}, got {value}")


def check_seed(value: int | None, flag: str = "--seed") -> None:
    """A seed: an integer >= 0 (None: not given); numpy refuses negative seeds."""
    if isinstance(value, int) and value < 0:
        raise CliError(f"{flag} must be an integer >= 0, got {value}")


def parse_noise(text: str, flag: str = "--human-noise") -> tuple[float, float]:
    """MM[,DEG]: the hand's position σ (mm) and yaw σ (degrees; default: the same number)."""
    parts = [t.strip() for t in text.split(",")]
    try:
        numbers = [float(t) for t in parts]
    except ValueError:
        numbers = []
    if not 1 <= len(numbers) <= 2 or not all(0.0 <= v < math.inf for v in numbers):
        raise CliError(f"{flag} must be MM or MM,DEG (numbers >= 0), got {shown(text)}")
    return numbers[0], numbers[-1]
