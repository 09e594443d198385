"""Type stubs of kmg's compiled module (re-exported by `kmg`)."""

import os
from typing import Any, Callable, Iterator, Literal, Optional, Sequence, Union, final

import numpy as np
import numpy.typing as npt

__version__: str

_FloatArray = npt.NDArray[np.float64]
_IntArray = npt.NDArray[np.int64]
_PointFunction = Callable[[_FloatArray], npt.ArrayLike]
_TagFunction = Callable[[_FloatArray], Sequence[str]]
_SceneSource = Union["Scene", str, os.PathLike[str], Any]
_BBoxLike = Union[Sequence[float], Sequence[Sequence[float]], npt.ArrayLike]
_ForceLaw = Literal["bossen_heckbert", "persson_strang"]
_QualityFix = Literal["repair", "original"]
_Schedule = Literal["multilevel", "paper"]
_SizeEval = Literal["grid", "kdtree"]

class KmgError(Exception):
    """Base class of the errors of kmg."""

class SceneError(KmgError):
    """A scene (file, RON text, expression or argument) is invalid."""

    line: Optional[int]
    """1-based line of the mistake, when known."""
    column: Optional[int]
    """1-based column of the mistake, when known."""
    path: Optional[str]
    """Where in the scene tree (or the file, or "fd"/"fh"), when known."""

class MeshError(KmgError):
    """The mesher could not start or finish, or a mesh violates an invariant."""

class ConvergenceWarning(UserWarning):
    """A run ended unconverged (the iteration limit) or short of q_min."""

class SizeWarning(UserWarning):
    """A size object that has no effect (or less than asked): above h0, outside the domain, below what the memory allows."""

@final
class Scene:
    """A scene: domain, size function, h0, bbox, fixed points, parameters, refine, order."""

    def __new__(cls, source: Union[str, os.PathLike[str]]) -> "Scene":
        """A scene from a path to a scene file (RON) or from RON text."""
    @staticmethod
    def example(name: str) -> "Scene":
        """The scene of a built-in example (see `kmg.examples()`)."""
    @staticmethod
    def from_ron(text: str) -> "Scene":
        """A scene from RON text."""
    @staticmethod
    def load(path: Union[str, os.PathLike[str]]) -> "Scene":
        """A scene from a scene file."""
    @staticmethod
    def distmesh(
        fd: Union[_PointFunction, str],
        fh: Union[_PointFunction, str, None],
        h0: float,
        bbox: _BBoxLike,
        pfix: Optional[npt.ArrayLike] = None,
        *,
        seed: Optional[int] = None,
        q_min: Optional[float] = None,
        alpha: Optional[float] = None,
        refine: Optional[int] = None,
        order: Optional[int] = None,
        curved: Optional[bool] = None,
        iter_max: Optional[int] = None,
        tags: Optional[_TagFunction] = None,
        sizes: Optional[Sequence[Any]] = None,
        grade: Optional[float] = None,
        fscale: Optional[float] = None,
        dt: Optional[float] = None,
        epsp: Optional[float] = None,
        epsr: Optional[float] = None,
        freeze_after: Optional[float] = None,
        split_threshold: Optional[float] = None,
        force: Optional[_ForceLaw] = None,
        quality_fix: Optional[_QualityFix] = None,
        ma_threshold: Optional[float] = None,
        size_eval: Optional[_SizeEval] = None,
        rebuild_every: Optional[int] = None,
        flip_fraction: Optional[float] = None,
        coarse_levels: Optional[int] = None,
        parallel: Optional[bool] = None,
        relative_stop: Optional[bool] = None,
        schedule: Optional[_Schedule] = None,
        polish_sweeps: Optional[int] = None,
        multilevel_epsp: Optional[float] = None,
        multilevel_max_iterations: Optional[int] = None,
    ) -> "Scene":
        """distmesh's call shape (see `kmg.distmesh`)."""
    def replace(
        self,
        *,
        h0: Optional[float] = None,
        seed: Optional[int] = None,
        q_min: Optional[float] = None,
        alpha: Optional[float] = None,
        refine: Optional[int] = None,
        order: Optional[int] = None,
        curved: Optional[bool] = None,
        iter_max: Optional[int] = None,
        tags: Optional[_TagFunction] = None,
        sizes: Optional[Sequence[Any]] = None,
        grade: Optional[float] = None,
        fscale: Optional[float] = None,
        dt: Optional[float] = None,
        epsp: Optional[float] = None,
        epsr: Optional[float] = None,
        freeze_after: Optional[float] = None,
        split_threshold: Optional[float] = None,
        force: Optional[_ForceLaw] = None,
        quality_fix: Optional[_QualityFix] = None,
        ma_threshold: Optional[float] = None,
        size_eval: Optional[_SizeEval] = None,
        rebuild_every: Optional[int] = None,
        flip_fraction: Optional[float] = None,
        coarse_levels: Optional[int] = None,
        parallel: Optional[bool] = None,
        relative_stop: Optional[bool] = None,
        schedule: Optional[_Schedule] = None,
        polish_sweeps: Optional[int] = None,
        multilevel_epsp: Optional[float] = None,
        multilevel_max_iterations: Optional[int] = None,
    ) -> "Scene":
        """A copy with keyword overrides (each None keeps the scene's value)."""
    def to_ron(self) -> str:
        """The scene as RON text (scenes from a file, RON text or an example)."""
    def distance(self, points: npt.ArrayLike) -> list[float]:
        """The signed distance at each point of an (n, 2) array."""
    @property
    def h0(self) -> float: ...
    @property
    def bbox(self) -> tuple[float, float, float, float]: ...
    @property
    def fixed(self) -> list[tuple[float, float]]: ...
    @property
    def seed(self) -> int: ...
    @property
    def q_min(self) -> float: ...
    @property
    def alpha(self) -> Optional[float]: ...
    @property
    def refine(self) -> int: ...
    @property
    def order(self) -> int: ...
    @property
    def curved(self) -> bool: ...
    @property
    def iter_max(self) -> int: ...
    @property
    def tag_names(self) -> list[str]: ...

@final
class Mesh:
    """A triangular mesh; arrays are read-only NumPy arrays, made once."""

    def __new__(
        cls,
        points: npt.ArrayLike,
        triangles: npt.ArrayLike,
        *,
        n_fixed: int = 0,
        tags: Optional[_TagFunction] = None,
    ) -> "Mesh":
        """A checked mesh from (n, 2) points and (m, 3) or (m, 6) triangles."""
    @staticmethod
    def _from_state(state: str) -> "Mesh": ...
    def __reduce__(self) -> tuple[Any, tuple[str]]: ...
    def plot(self, ax: Any = None, *, quality: bool = True, boundary: bool = True) -> Any:
        """Draws the mesh with matplotlib (q colours, boundary by tag); returns the axes."""
    @property
    def points(self) -> _FloatArray:
        """Node coordinates, (n, 2) float64."""
    @property
    def triangles(self) -> _IntArray:
        """(m, 3) or (m, 6) int64: counter-clockwise corners, then edge midpoints."""
    @property
    def edges(self) -> _IntArray:
        """Unique edges [a, b], a < b, sorted; (e, 2)."""
    @property
    def neighbours(self) -> _IntArray:
        """The triangle across each local edge (corners k, k+1), -1 on the boundary; (m, 3)."""
    @property
    def boundary_edges(self) -> _IntArray:
        """Boundary edges with the domain on their left; (b, 2)."""
    @property
    def boundary_tags(self) -> _IntArray:
        """The tag of each boundary edge, an index into tag_names; (b,)."""
    @property
    def boundary_nodes(self) -> _IntArray:
        """Sorted boundary nodes."""
    @property
    def quality(self) -> _FloatArray:
        """q = 2 r_in / r_out of each triangle; (m,)."""
    @property
    def tag_names(self) -> list[str]: ...
    @property
    def regions(self) -> _IntArray:
        """The region of each triangle, an index into region_names; (m,)."""
    @property
    def region_names(self) -> list[str]: ...
    @property
    def inner_edges(self) -> _IntArray:
        """Edges on interfaces and embedded curves, left region on the left; (k, 2)."""
    @property
    def inner_tags(self) -> _IntArray:
        """The tag of each inner edge, an index into tag_names; (k,)."""
    @property
    def inner_sides(self) -> _IntArray:
        """The regions left and right of each inner edge; (k, 2)."""
    @property
    def n_fixed(self) -> int: ...
    @property
    def order(self) -> int: ...
    @property
    def converged(self) -> bool: ...
    @property
    def iterations(self) -> int:
        """Iterations of every level (the sum of level_iterations)."""
    @property
    def level_iterations(self) -> list[int]:
        """Iterations of each level, the coarsest first, the finest last."""
    @property
    def stats(self) -> dict[str, Any]:
        """Counters of the run, sizes, q_min/q_mean, and fd/fh calls and points."""
    def areas(self) -> _FloatArray:
        """The signed area of each triangle."""
    def validate(self) -> None:
        """Checks every invariant; raises MeshError naming the first violation."""
    def refine(self, levels: int = 1) -> "Mesh":
        """`levels` regular 1 -> 4 refinements."""
    def to_quadratic(self, curved: bool = False) -> "Mesh":
        """The 6-node mesh (boundary midpoints on the curved boundary with `curved`); raises
        `MemoryError` (the estimate and the limit) where its memory cannot be had."""
    def write(
        self, path: Union[str, os.PathLike[str]], format: Optional[str] = None
    ) -> list[str]:
        """Writes with kmg-core's writers; returns the paths written."""
    def to_meshio(self) -> Any:
        """A meshio.Mesh with a cell set and Gmsh physical group per boundary tag. Write
        `.msh` with `file_format="gmsh"` (meshio takes `.msh` for ANSYS); meshio's `.vtu`
        keeps the groups' numbers but drops their names (`m.write` keeps both)."""
    def __iter__(self) -> Iterator[npt.NDArray[Any]]:
        """`p, t = mesh`."""

EventKind = Literal[
    "moved",
    "edges_split",
    "negative_area",
    "resized",
    "nodes_outside",
    "quality_fix",
    "level_refined",
    "converged",
    "iteration_limit",
]

@final
class Mesher:
    """Algorithm 1 one iteration at a time."""

    def __new__(
        cls,
        scene: _SceneSource,
        *,
        h0: Optional[float] = None,
        seed: Optional[int] = None,
        q_min: Optional[float] = None,
        alpha: Optional[float] = None,
        refine: Optional[int] = None,
        order: Optional[int] = None,
        curved: Optional[bool] = None,
        iter_max: Optional[int] = None,
        tags: Optional[_TagFunction] = None,
        sizes: Optional[Sequence[Any]] = None,
        grade: Optional[float] = None,
        fscale: Optional[float] = None,
        dt: Optional[float] = None,
        epsp: Optional[float] = None,
        epsr: Optional[float] = None,
        freeze_after: Optional[float] = None,
        split_threshold: Optional[float] = None,
        force: Optional[_ForceLaw] = None,
        quality_fix: Optional[_QualityFix] = None,
        ma_threshold: Optional[float] = None,
        size_eval: Optional[_SizeEval] = None,
        rebuild_every: Optional[int] = None,
        flip_fraction: Optional[float] = None,
        coarse_levels: Optional[int] = None,
        parallel: Optional[bool] = None,
        relative_stop: Optional[bool] = None,
        schedule: Optional[_Schedule] = None,
        polish_sweeps: Optional[int] = None,
        multilevel_epsp: Optional[float] = None,
        multilevel_max_iterations: Optional[int] = None,
    ) -> "Mesher": ...
    def step(self, n: int = 1) -> dict[str, Any]:
        """`n` iterations; the last event as a dict with `kind` (an EventKind) and `iteration`."""
    def run(self) -> Mesh:
        """Steps to the end; the mesh, refined and 6-node as the scene says."""
    def result(self) -> Mesh:
        """The mesh of the current state."""
    def set_alpha(self, alpha: float) -> None: ...
    def set_q_min(self, q_min: float) -> None: ...
    @property
    def points(self) -> _FloatArray: ...
    @property
    def triangles(self) -> _IntArray: ...
    @property
    def edges(self) -> _IntArray: ...
    @property
    def boundary_nodes(self) -> _IntArray: ...
    @property
    def quality(self) -> list[float]: ...
    @property
    def events(self) -> list[dict[str, Any]]: ...
    @property
    def iteration(self) -> int: ...
    @property
    def converged(self) -> bool: ...
    @property
    def stage(self) -> str:
        """The stage of the run, in words."""
    @property
    def level(self) -> tuple[int, int]:
        """(level being smoothed, 1 = the coarsest; number of levels)."""
    @property
    def finished(self) -> bool: ...
    @property
    def last_tolp(self) -> float: ...
    @property
    def scene(self) -> Scene: ...

def mesh(
    scene: _SceneSource,
    *,
    h0: Optional[float] = None,
    seed: Optional[int] = None,
    q_min: Optional[float] = None,
    alpha: Optional[float] = None,
    refine: Optional[int] = None,
    order: Optional[int] = None,
    curved: Optional[bool] = None,
    iter_max: Optional[int] = None,
    tags: Optional[_TagFunction] = None,
    sizes: Optional[Sequence[Any]] = None,
    grade: Optional[float] = None,
    fscale: Optional[float] = None,
    dt: Optional[float] = None,
    epsp: Optional[float] = None,
    epsr: Optional[float] = None,
    freeze_after: Optional[float] = None,
    split_threshold: Optional[float] = None,
    force: Optional[_ForceLaw] = None,
    quality_fix: Optional[_QualityFix] = None,
    ma_threshold: Optional[float] = None,
    size_eval: Optional[_SizeEval] = None,
    rebuild_every: Optional[int] = None,
    flip_fraction: Optional[float] = None,
    coarse_levels: Optional[int] = None,
    parallel: Optional[bool] = None,
    relative_stop: Optional[bool] = None,
    schedule: Optional[_Schedule] = None,
    polish_sweeps: Optional[int] = None,
    multilevel_epsp: Optional[float] = None,
    multilevel_max_iterations: Optional[int] = None,
) -> Mesh:
    """Meshes a kmg.Scene, a path to a scene file, RON text or a builder shape."""

def estimate(
    scene: _SceneSource,
    *,
    h0: Optional[float] = None,
    seed: Optional[int] = None,
    q_min: Optional[float] = None,
    alpha: Optional[float] = None,
    refine: Optional[int] = None,
    order: Optional[int] = None,
    curved: Optional[bool] = None,
    iter_max: Optional[int] = None,
    tags: Optional[_TagFunction] = None,
    sizes: Optional[Sequence[Any]] = None,
    grade: Optional[float] = None,
    fscale: Optional[float] = None,
    dt: Optional[float] = None,
    epsp: Optional[float] = None,
    epsr: Optional[float] = None,
    freeze_after: Optional[float] = None,
    split_threshold: Optional[float] = None,
    force: Optional[_ForceLaw] = None,
    quality_fix: Optional[_QualityFix] = None,
    ma_threshold: Optional[float] = None,
    size_eval: Optional[_SizeEval] = None,
    rebuild_every: Optional[int] = None,
    flip_fraction: Optional[float] = None,
    coarse_levels: Optional[int] = None,
    parallel: Optional[bool] = None,
    relative_stop: Optional[bool] = None,
    schedule: Optional[_Schedule] = None,
    polish_sweeps: Optional[int] = None,
    multilevel_epsp: Optional[float] = None,
    multilevel_max_iterations: Optional[int] = None,
) -> dict[str, Any]:
    """The node count and memory the scene's size asks for, without meshing."""

def example(
    name: str,
    h0: Optional[float] = None,
    seed: Optional[int] = None,
    *,
    q_min: Optional[float] = None,
    alpha: Optional[float] = None,
    refine: Optional[int] = None,
    order: Optional[int] = None,
    curved: Optional[bool] = None,
    iter_max: Optional[int] = None,
    tags: Optional[_TagFunction] = None,
    sizes: Optional[Sequence[Any]] = None,
    grade: Optional[float] = None,
    fscale: Optional[float] = None,
    dt: Optional[float] = None,
    epsp: Optional[float] = None,
    epsr: Optional[float] = None,
    freeze_after: Optional[float] = None,
    split_threshold: Optional[float] = None,
    force: Optional[_ForceLaw] = None,
    quality_fix: Optional[_QualityFix] = None,
    ma_threshold: Optional[float] = None,
    size_eval: Optional[_SizeEval] = None,
    rebuild_every: Optional[int] = None,
    flip_fraction: Optional[float] = None,
    coarse_levels: Optional[int] = None,
    parallel: Optional[bool] = None,
    relative_stop: Optional[bool] = None,
    schedule: Optional[_Schedule] = None,
    polish_sweeps: Optional[int] = None,
    multilevel_epsp: Optional[float] = None,
    multilevel_max_iterations: Optional[int] = None,
) -> Mesh:
    """Meshes a built-in example."""

def examples() -> list[str]:
    """The names of the built-in examples."""

def read(path: Union[str, os.PathLike[str]], format: Optional[str] = None) -> Mesh:
    """Reads a mesh file (every format kmg writes but SVG)."""

def distmesh(
    fd: Union[_PointFunction, str],
    fh: Union[_PointFunction, str, None],
    h0: float,
    bbox: _BBoxLike,
    pfix: Optional[npt.ArrayLike] = None,
    *,
    seed: Optional[int] = None,
    q_min: Optional[float] = None,
    alpha: Optional[float] = None,
    refine: Optional[int] = None,
    order: Optional[int] = None,
    curved: Optional[bool] = None,
    iter_max: Optional[int] = None,
    tags: Optional[_TagFunction] = None,
    sizes: Optional[Sequence[Any]] = None,
    grade: Optional[float] = None,
    fscale: Optional[float] = None,
    dt: Optional[float] = None,
    epsp: Optional[float] = None,
    epsr: Optional[float] = None,
    freeze_after: Optional[float] = None,
    split_threshold: Optional[float] = None,
    force: Optional[_ForceLaw] = None,
    quality_fix: Optional[_QualityFix] = None,
    ma_threshold: Optional[float] = None,
    size_eval: Optional[_SizeEval] = None,
    rebuild_every: Optional[int] = None,
    flip_fraction: Optional[float] = None,
    coarse_levels: Optional[int] = None,
    parallel: Optional[bool] = None,
    relative_stop: Optional[bool] = None,
    schedule: Optional[_Schedule] = None,
    polish_sweeps: Optional[int] = None,
    multilevel_epsp: Optional[float] = None,
    multilevel_max_iterations: Optional[int] = None,
) -> Mesh:
    """distmesh's call shape: p, t = kmg.distmesh(fd, fh, h0, bbox, pfix)."""
