"""Size objects (absolute edge lengths) for ``sizes=``: ``Near``, ``Box``, ``Expr``, with the
targets ``Part`` and ``Label``; the same objects as a scene file's ``sizes:`` list.

>>> import kmg
>>> m = kmg.mesh(kmg.Rectangle((0, 0), (1, 1)), h0=0.1, sizes=[kmg.Near((0.5, 0.5), 0.02)], grade=0.3)
>>> bool(m.stats["size_fidelity"]["median"] > 0.7)
True
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Tuple, Union


@dataclass(frozen=True)
class Part:
    """A named part of the geometry (``Named(name: ...)``): the distance to its boundary."""

    name: str
    _kind = "part"


@dataclass(frozen=True)
class Label:
    """A drawing's primitive by its label (``"R1"``): the distance to its outline."""

    name: str
    _kind = "label"


@dataclass(frozen=True)
class Near:
    """Edges of ``h`` at ``at`` (a point ``(x, y)``, a ``Part`` or a ``Label``), growing by the
    scene's ``grade`` per unit of distance."""

    at: Union[Tuple[float, float], Part, Label]
    h: float
    _kind = "near"


@dataclass(frozen=True)
class Box:
    """Edges of ``h`` inside the box ``min``–``max``, growing by ``grade`` outside it."""

    min: Tuple[float, float]
    max: Tuple[float, float]
    h: float
    _kind = "box"


@dataclass(frozen=True)
class Expr:
    """A typed edge length ``h(x, y)`` (may use ``d``), taken as written (not graded)."""

    text: str
    _kind = "expr"
