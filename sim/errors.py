"""Exception types of the physics layer."""

from __future__ import annotations


class SimError(RuntimeError):
    """Base class of every error the physics layer raises on purpose."""


class SceneError(SimError):
    """A scene file that cannot be loaded or lacks a name the layout promises."""


class UnknownBlock(SimError, KeyError):
    """A block id that the scene does not have."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else "unknown block"


class SupplyEmpty(SimError):
    """An owner has no block left on its supply area."""


class NotSettled(SimError):
    """The blocks kept moving for longer than the time allowed to settle."""


class HandError(SimError):
    """The human's hand cannot do what it was asked (wrong block, block not in reach)."""


class PlacementFailed(HandError):
    """The hand let go of a block, but it did not come to rest at the requested pose."""


class PerceptionError(SimError):
    """Perception cannot be computed at all (for instance: no structure to anchor to)."""
