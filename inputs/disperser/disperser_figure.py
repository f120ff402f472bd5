"""Picture of the disperser's STL set: the vertical cut through two holes, the horizontal cut
through the base (the twelve holes), and a view of the walls cut open (PNG)."""
import sys
from pathlib import Path

import numpy as np

import disperser_geometry as geo

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "cfd-coupler"))
from tribocoupler import foamfield as FF  # noqa: E402

COLOURS = {"walls": "0.55", "inlet": "tab:blue", "outlet": "tab:red"}


def figure(p, stl_dir, png):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection, Line3DCollection
    from matplotlib.collections import LineCollection

    soups = {k: geo.read_stl(Path(stl_dir) / f"{k}.stl")[0] * 1e3 for k in geo.PATCHES}
    fig = plt.figure(figsize=(13, 5.2))
    ax1 = fig.add_subplot(1, 3, 1)
    for k, v in soups.items():
        s = geo.section(v, 1, 1e-7)
        ax1.add_collection(LineCollection(s[:, :, [0, 2]], colors=COLOURS[k], linewidths=1.6 if k != "walls" else 1.0,
                                          label=k))
    ax1.set_xlim(-p.r_capsule - 1, p.r_capsule + 1)
    ax1.set_ylim(p.z_outlet - 1, p.z_inlet + 1)
    ax1.set_aspect("equal")
    ax1.set_xlabel("x (mm)")
    ax1.set_ylabel("z (mm)")
    ax1.set_title("a) cut y = 0 (through two holes)")
    ax1.legend(loc="lower right", fontsize=8)
    ax1.annotate("inlet (pulse)", (0, p.z_inlet), (3, p.z_inlet + 0.2), fontsize=8)
    ax1.annotate("well + lip", (p.r_well, 0.2), (-11, 2.6), fontsize=8, arrowprops=dict(arrowstyle="-", lw=0.5))
    ax1.annotate("holes", (p.r_holes, -p.t_base / 2), (4.5, -4.5), fontsize=8, arrowprops=dict(arrowstyle="-", lw=0.5))
    ax1.annotate("post-dispersion duct", (0, -8), (-7, -9), fontsize=8)

    ax2 = fig.add_subplot(1, 3, 2)
    for z, col, lab in ((-p.t_base / 2, "k", f"z = {-p.t_base / 2:g} mm (the holes)"),
                        (0.5 * p.r_lip, "tab:green", f"z = {0.5 * p.r_lip:g} mm (lip, wall)")):
        s = geo.section(soups["walls"], 2, z)
        ax2.add_collection(LineCollection(s[:, :, :2], colors=col, linewidths=0.9, label=lab))
    ax2.set_xlim(-p.r_capsule - 1, p.r_capsule + 1)
    ax2.set_ylim(-p.r_capsule - 1, p.r_capsule + 1)
    ax2.set_aspect("equal")
    ax2.set_xlabel("x (mm)")
    ax2.set_ylabel("y (mm)")
    ax2.set_title(f"b) horizontal cuts: {p.n_holes} tapered holes")
    ax2.legend(loc="upper right", fontsize=7)

    ax3 = fig.add_subplot(1, 3, 3, projection="3d")
    for k, v in soups.items():
        c = v.mean(axis=1)
        keep = c[:, 1] > 0          # the far half: the inside is seen through the cut
        n = np.cross(v[keep, 1] - v[keep, 0], v[keep, 2] - v[keep, 0])
        n /= np.linalg.norm(n, axis=1)[:, None]
        shade = 0.35 + 0.6 * np.abs(n @ np.array([0.3, -0.8, 0.5]) / np.linalg.norm([0.3, -0.8, 0.5]))
        base = np.array(matplotlib.colors.to_rgb(COLOURS[k]))
        cols = np.clip(shade[:, None] * base[None, :] * 1.4, 0, 1)
        ax3.add_collection3d(Poly3DCollection(v[keep], facecolors=cols, edgecolors="none"))
    s = geo.section(soups["walls"], 1, 1e-7)
    ax3.add_collection3d(Line3DCollection(s, colors="k", linewidths=0.6))
    ax3.set_xlim(-12, 12)
    ax3.set_ylim(-12, 12)
    ax3.set_zlim(p.z_outlet, p.z_inlet)
    ax3.set_box_aspect((24, 24, p.z_inlet - p.z_outlet))
    ax3.view_init(elev=18, azim=-90)
    ax3.set_xlabel("x (mm)")
    ax3.set_zlabel("z (mm)")
    ax3.set_yticks([])
    ax3.set_title("c) walls, near half removed")
    fig.suptitle("Aerodynamic disperser (assumed dimensions, docs/disperser-scene.md): "
                 f"gas volume {geo.analytic_volume(p)['total']:.0f} mm$^3$", fontsize=10)
    fig.tight_layout()
    fig.savefig(png, dpi=130)
    plt.close(fig)


def mesh_section(case, y=0.0):
    """Segments (K, 2, 2) in (x, z) mm where the faces of an OpenFOAM polyMesh cross the plane y."""
    poly = Path(case) / "constant" / "polyMesh"
    pts = FF.points(poly / "points") * 1e3
    segs = []
    side = pts[:, 1] >= y * 1e3
    for f in FF.faces(poly / "faces"):
        idx = np.array(f, dtype=int)
        s = side[idx]
        if s.all() or not s.any():
            continue
        q = pts[idx]
        cross = []
        for i in range(len(idx)):
            j = (i + 1) % len(idx)
            if s[i] != s[j]:
                a, b = q[i], q[j]
                t = (y * 1e3 - a[1]) / (b[1] - a[1])
                cross.append(a + t * (b - a))
        if len(cross) >= 2:
            segs.append([cross[0][[0, 2]], cross[1][[0, 2]]])
    return np.array(segs)


def mesh_figure(p, case, png):
    """The gas mesh cut at y = 0: the whole device and a close-up of a hole."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection
    y = 0.3 * p.cell / 2 ** p.hole_level * 1e-3    # off the background's planes, through the holes
    segs = mesh_section(case, y)
    fig, axs = plt.subplots(1, 2, figsize=(12, 6), gridspec_kw={"width_ratios": [1.1, 1]})
    for ax, lim in ((axs[0], (-p.r_capsule - 0.5, p.r_capsule + 0.5, p.z_outlet - 0.5, p.z_inlet + 0.5)),
                    (axs[1], (p.r_holes - 2.5, p.r_capsule + 0.3, -p.t_base - 2.5, p.h_rim + 1.0))):
        ax.add_collection(LineCollection(segs, colors="k", linewidths=0.25 if ax is axs[0] else 0.5))
        ax.set_xlim(lim[0], lim[1])
        ax.set_ylim(lim[2], lim[3])
        ax.set_aspect("equal")
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("z (mm)")
    axs[0].set_title(f"a) gas mesh, cut y = {y * 1e3:.3g} mm")
    axs[1].set_title(f"b) a hole: cells of {p.cell / 2 ** p.hole_level:.3g} mm in the ring, {p.cell:g} mm outside")
    fig.tight_layout()
    fig.savefig(png, dpi=130)
    plt.close(fig)
