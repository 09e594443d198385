"""The geometry builder: `kmg.Rectangle`, `kmg.Circle`, `kmg.Ellipse`, `kmg.Polygon`, combined
with `|` (union), `&` (intersection) and `-` (difference), meshed by `kmg.mesh(shape, h0=...)`.

A shape becomes a drawing scene (kmg-core's drawing model, the one the studio's Draw mode saves):
each primitive with its boundary name, side names, rotation and local size, and a set formula.
The scene path does the rest, as for a scene file: the bounding box, the corners as fixed points,
the checks, the boundary groups named after the primitives.
"""

import math
import re

__all__ = ["Shape", "Rectangle", "Circle", "Ellipse", "Polygon", "from_shapely"]

_NAME_OK = re.compile(r"^[^\x00-\x1f]*$")


def _number(name, v):
    if isinstance(v, (bool, str, bytes)):
        raise TypeError(f"{name}={v!r}: must be a number, not {type(v).__name__}")
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise TypeError(f"{name}={v!r}: must be a number, not {type(v).__name__}") from None
    if not math.isfinite(x):
        raise ValueError(f"{name}={v!r}: must be finite")
    return x


def _point(name, v):
    try:
        x, y = v
    except (TypeError, ValueError):
        raise TypeError(f"{name}={v!r}: must be a point (x, y)") from None
    return (_number(f"{name}[0]", x), _number(f"{name}[1]", y))


def _ron_str(s):
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _ron_float(x):
    return repr(float(x))


def _ron_point(p):
    return f"({_ron_float(p[0])}, {_ron_float(p[1])})"


class Shape:
    """A domain built from primitives: `a | b` (union), `a & b` (intersection), `a - b`
    (difference). `kmg.mesh(shape, h0=0.05, ...)` meshes it; `shape.to_ron(h0)` is its scene."""

    __kmg_shape__ = True

    def __or__(self, other):
        return _Op("+", self, _shape(other))

    def __and__(self, other):
        return _Op("*", self, _shape(other))

    def __sub__(self, other):
        return _Op("-", self, _shape(other))

    def __ror__(self, other):
        return _Op("+", _shape(other), self)

    def __rand__(self, other):
        return _Op("*", _shape(other), self)

    def __rsub__(self, other):
        return _Op("-", _shape(other), self)

    def _primitives(self, out):
        raise NotImplementedError

    def _formula(self, labels):
        raise NotImplementedError

    def to_ron(self, h0, grade=None):
        """The drawing scene of this shape meshed at `h0` (RON text, as `kmg.Scene` reads)."""
        h0 = _number("h0", h0)
        if not h0 > 0:
            raise ValueError(f"h0={h0!r}: must be a positive finite number")
        prims = []
        self._primitives(prims)
        labels = {}
        for p in prims:
            labels[id(p)] = f"{p._prefix}{len(labels) + 1}"
        lines = [f"        {p._ron(labels[id(p)])}," for p in prims]
        formula = self._formula(labels)
        grade_line = f"        grade: {_ron_float(grade)},\n" if grade is not None else ""
        return (
            "(\n    drawing: (\n        primitives: [\n"
            + "\n".join("    " + line for line in lines)
            + f"\n        ],\n        formula: {_ron_str(formula)},\n{grade_line}    ),\n"
            + f"    h0: {_ron_float(h0)},\n)\n"
        )

    def __repr__(self):
        labels = {}
        prims = []
        self._primitives(prims)
        for p in prims:
            labels[id(p)] = f"{p._prefix}{len(labels) + 1}"
        return f"<kmg.Shape {self._formula(labels)}>"


def _shape(other):
    if isinstance(other, Shape):
        return other
    converted = from_shapely(other, _strict=False)
    if converted is None:
        raise TypeError(
            f"cannot combine a kmg shape with {type(other).__name__}: use kmg.Rectangle, "
            "kmg.Circle, kmg.Ellipse, kmg.Polygon or a shapely polygon"
        )
    return converted


class _Op(Shape):
    def __init__(self, op, a, b):
        self.op, self.a, self.b = op, a, b

    def _primitives(self, out):
        for s in (self.a, self.b):
            s._primitives(out)

    def _formula(self, labels):
        return f"({self.a._formula(labels)} {self.op} {self.b._formula(labels)})"


class _Primitive(Shape):
    _prefix = "P"
    _sides = 0

    def __init__(self, name, sides, h, angle):
        if name is not None and (not isinstance(name, str) or not name or not _NAME_OK.match(name)):
            raise ValueError(f"name={name!r}: must be a non-empty string without control characters")
        self.name = name
        self.sides = {}
        for k, v in dict(sides or {}).items():
            if isinstance(k, bool) or not isinstance(k, int) or not 0 <= k < self._sides:
                what = f"0 to {self._sides - 1}" if self._sides else "none (a curve has no sides)"
                raise ValueError(f"sides={{{k!r}: ...}}: side indices are {what}")
            if not isinstance(v, str) or not v or not _NAME_OK.match(v):
                raise ValueError(f"sides={{{k}: {v!r}}}: a side's name must be a non-empty string")
            self.sides[k] = v
        self.h = None if h is None else _number("h", h)
        if self.h is not None and not self.h > 0:
            raise ValueError(f"h={h!r}: must be a positive number")
        self.angle = _number("angle", angle)

    def _primitives(self, out):
        if not any(p is self for p in out):
            out.append(self)

    def _formula(self, labels):
        return labels[id(self)]

    def _ron(self, label):
        parts = [f"label: {_ron_str(label)}", f"shape: {self._shape_ron()}"]
        if self.angle:
            parts.append(f"angle: {_ron_float(self.angle)}")
        if self.h is not None:
            parts.append(f"h: {_ron_float(self.h)}")
        # An unnamed primitive is named after its label, one name for its whole boundary.
        parts.append(f"name: {_ron_str(self.name or label)}")
        if self.sides:
            body = ", ".join(f"{k}: {_ron_str(v)}" for k, v in sorted(self.sides.items()))
            parts.append(f"sides: {{{body}}}")
        return "(" + ", ".join(parts) + ")"


class Rectangle(_Primitive):
    """The rectangle with corners `min` and `max`. `name` names its whole boundary; `sides`
    names single sides: 0 bottom, 1 right, 2 top, 3 left (before rotation). `angle` rotates it
    (radians, about its centre); `h` asks for that edge length on its boundary."""

    _prefix = "R"
    _sides = 4

    def __init__(self, min, max, *, name=None, sides=None, h=None, angle=0.0):
        self.min, self.max = _point("min", min), _point("max", max)
        if not (self.min[0] < self.max[0] and self.min[1] < self.max[1]):
            raise ValueError(f"Rectangle({min!r}, {max!r}): min must be below and left of max")
        super().__init__(name, sides, h, angle)

    def _shape_ron(self):
        return f"Rectangle(min: {_ron_point(self.min)}, max: {_ron_point(self.max)})"


class Circle(_Primitive):
    """The disc of centre `center` and radius `radius`; `name` names its boundary."""

    _prefix = "C"

    def __init__(self, center, radius, *, name=None, h=None):
        self.center = _point("center", center)
        self.radius = _number("radius", radius)
        if not self.radius > 0:
            raise ValueError(f"radius={radius!r}: must be positive")
        super().__init__(name, None, h, 0.0)

    def _shape_ron(self):
        return f"Circle(center: {_ron_point(self.center)}, radius: {_ron_float(self.radius)})"


class Ellipse(_Primitive):
    """The ellipse of centre `center` and semi-axes `radii` (along x and y before `angle`)."""

    _prefix = "E"

    def __init__(self, center, radii, *, name=None, h=None, angle=0.0):
        self.center = _point("center", center)
        self.radii = _point("radii", radii)
        if not (self.radii[0] > 0 and self.radii[1] > 0):
            raise ValueError(f"radii={radii!r}: must be positive")
        super().__init__(name, None, h, angle)

    def _shape_ron(self):
        return f"Ellipse(center: {_ron_point(self.center)}, radii: {_ron_point(self.radii)})"


class Polygon(_Primitive):
    """The simple polygon of `vertices`, an (n, 2) array (either orientation; a closing vertex
    equal to the first is dropped). `name` names its whole boundary unless `sides` names single
    sides (side i runs from vertex i to vertex i + 1)."""

    _prefix = "P"

    def __init__(self, vertices, *, name=None, sides=None, h=None, angle=0.0):
        try:
            verts = [_point(f"vertices[{i}]", v) for i, v in enumerate(vertices)]
        except TypeError as e:
            raise TypeError(f"vertices: {e}") from None
        if len(verts) > 1 and verts[0] == verts[-1]:
            verts = verts[:-1]
        if len(verts) < 3:
            raise ValueError(f"a polygon needs at least 3 vertices, got {len(verts)}")
        self.vertices = verts
        self._sides = len(verts)
        super().__init__(name, sides, h, angle)

    def _shape_ron(self):
        return "Polygon(vertices: [" + ", ".join(_ron_point(v) for v in self.vertices) + "])"


def from_shapely(geom, *, name=None, _strict=True):
    """A kmg shape from a shapely Polygon or MultiPolygon (holes subtracted, parts united);
    `name` names every boundary. None for anything else unless `_strict`."""
    kind = getattr(geom, "geom_type", None)
    if kind == "Polygon":
        outer = Polygon(list(geom.exterior.coords), name=name)
        shape = outer
        for ring in geom.interiors:
            shape = shape - Polygon(list(ring.coords), name=name)
        return shape
    if kind == "MultiPolygon":
        parts = [from_shapely(g, name=name) for g in geom.geoms]
        if not parts:
            raise ValueError("an empty MultiPolygon")
        shape = parts[0]
        for p in parts[1:]:
            shape = shape | p
        return shape
    if _strict:
        raise TypeError(f"expected a shapely Polygon or MultiPolygon, got {type(geom).__name__}")
    return None
