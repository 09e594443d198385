"""KMG: a distmesh-style triangular mesh generator for the finite element method.

Koko's KMG2D (Persson–Strang's distmesh with the Bossen–Heckbert force, boundary projection,
a guaranteed minimum quality q_min and boundary data) in Rust, driven from Python:

>>> import kmg, numpy as np
>>> m = kmg.distmesh(lambda p: np.sqrt((p**2).sum(1)) - 1, None, 0.2, [-1, -1, 1, 1])
>>> bool(m.quality.min() >= 0.5)
True
>>> p, t = m                       # distmesh's (p, t)

`kmg.mesh(scene)` meshes a scene file, RON text, `kmg.Scene` or a shape of the builder
(`kmg.Rectangle((0, 0), (2, 1)) - kmg.Circle((1, 0.5), 0.2)`, with `h0=`); `kmg.example(name)` a
built-in domain; `kmg.Mesher(scene)` steps Algorithm 1 one iteration at a time; `kmg.read(path)`
reads a mesh file. A run that ends unconverged or short of q_min warns with
`kmg.ConvergenceWarning`.
"""

import numpy as _np

from ._kmg import (
    ConvergenceWarning,
    KmgError,
    Mesh,
    Mesher,
    MeshError,
    Scene,
    SceneError,
    SizeWarning,
    __version__,
    distmesh,
    estimate,
    example,
    examples,
    mesh,
    read,
)
from ._sizes import Box, Expr, Label, Near, Part
from ._shapes import Circle, Ellipse, Polygon, Rectangle, Shape, from_shapely

__all__ = [
    "Box",
    "Circle",
    "ConvergenceWarning",
    "Ellipse",
    "Expr",
    "KmgError",
    "Label",
    "Mesh",
    "Near",
    "Part",
    "Mesher",
    "MeshError",
    "Polygon",
    "Rectangle",
    "Scene",
    "SceneError",
    "SizeWarning",
    "Shape",
    "__version__",
    "distmesh",
    "estimate",
    "example",
    "examples",
    "from_shapely",
    "huniform",
    "mesh",
    "read",
]


def huniform(p):
    """The uniform size function of distmesh: ones at every point of the (n, 2) array `p`.

    Passed as `fh`, it is recognised and meshed as kmg's own uniform size (no Python calls).
    """
    return _np.ones(len(p))


huniform.__kmg_uniform__ = True  # type: ignore[attr-defined]
