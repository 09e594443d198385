"""`kmg.Mesh.plot()`: the mesh with matplotlib, triangles coloured by quality, boundary by tag."""

import numpy as np


def plot(mesh, ax=None, quality=True, boundary=True):
    """Draws `mesh` on `ax` (a new figure's when None) and returns the axes."""
    try:
        import matplotlib.pyplot as plt
        from matplotlib.collections import LineCollection
        from matplotlib.tri import Triangulation
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("kmg.Mesh.plot() needs matplotlib: pip install matplotlib") from e
    if ax is None:
        _, ax = plt.subplots()
    p = np.asarray(mesh.points)
    t = np.asarray(mesh.triangles)[:, :3]
    tri = Triangulation(p[:, 0], p[:, 1], t)
    if quality:
        art = ax.tripcolor(tri, facecolors=np.asarray(mesh.quality), cmap="viridis",
                           vmin=0.0, vmax=1.0, edgecolors="k", linewidth=0.2)
        ax.figure.colorbar(art, ax=ax, label="quality q")
    else:
        ax.triplot(tri, color="k", linewidth=0.3)
    if boundary:
        be = np.asarray(mesh.boundary_edges)
        tags = np.asarray(mesh.boundary_tags)
        colours = plt.rcParams["axes.prop_cycle"].by_key().get("color", ["C0"])
        for k, name in enumerate(mesh.tag_names):
            seg = p[be[tags == k]]
            if len(seg):
                ax.add_collection(LineCollection(seg, colors=colours[k % len(colours)],
                                                 linewidths=2, label=name))
        ax.legend(loc="best", fontsize="small")
    ax.set_aspect("equal")
    ax.autoscale_view()
    return ax
