"""Exception types of the PPBR core (all are ValueErrors: they flag bad inputs)."""

from __future__ import annotations


class PPBRError(ValueError):
    """Base class of every error the PPBR core raises on purpose."""


class GameError(PPBRError):
    """An assistance game that is malformed: shapes, labels, values or prior."""


class BetaError(PPBRError):
    """A rationality parameter beta that is negative or NaN."""


class ConventionError(PPBRError):
    """An unknown name for the R1 convention inside Q^H2, or for a level."""


class LabelError(PPBRError):
    """A goal or action label that the game does not have."""
