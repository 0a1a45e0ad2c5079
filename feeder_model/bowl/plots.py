"""The mode-shape figure: a 3-D view of the deformed bowl per mode (matplotlib, imported lazily).

Each mode's meridian shape (U_r, U_theta, U_z along the plate's mid-surface and up the wall) is
revolved about the axis with its harmonic's cos n theta (u_theta with sin n theta; for n = 0
the torsion field is uniform), scaled so that the largest displacement is a fixed fraction of
the bowl's radius, and drawn as a surface coloured by the displacement's magnitude over the
undeformed bowl in grey.
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional, Sequence, Union

import numpy as np

#: Largest drawn displacement ÷ the bowl's radius.
DISPLAY_SCALE = 0.12
#: Points around the circumference.
THETA_POINTS = 73


def revolved_shape(points_m: np.ndarray, shape: np.ndarray, harmonic: int, scale: float
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The deformed bowl's surface for one mode.

    Parameters
    ----------
    points_m : numpy.ndarray
        (points, 2): the meridian's (r, z) (m).
    shape : numpy.ndarray
        (3, points): U_r, U_theta, U_z along the meridian (m, any scale).
    harmonic : int
        Circumferential wave number n.
    scale : float
        Factor applied to the shape (dimensionless).

    Returns
    -------
    x, y, z : numpy.ndarray
        (points, theta) coordinates of the deformed surface (m).
    magnitude : numpy.ndarray
        (points, theta) displacement magnitude before scaling (m).
    """
    theta = np.linspace(0.0, 2.0 * np.pi, THETA_POINTS)
    cos_n = np.cos(harmonic * theta)[None, :]
    sin_n = np.sin(harmonic * theta)[None, :] if harmonic else np.ones((1, theta.size))
    r0, z0 = points_m[:, 0:1], points_m[:, 1:2]
    ur, ut, uz = (shape[k][:, None] for k in range(3))
    du_r, du_t, du_z = ur * cos_n, ut * sin_n, uz * cos_n
    r = r0 + scale * du_r
    angle = theta[None, :] + scale * du_t / r0
    magnitude = np.sqrt(du_r ** 2 + du_t ** 2 + du_z ** 2)
    return r * np.cos(angle), r * np.sin(angle), z0 + scale * du_z, magnitude


def mode_title(frequency_hz: float, harmonic: int, *, clamped: bool, detail: str = "") -> str:
    """A panel's title: whose shape it is, the frequency and the harmonic n.

    Parameters
    ----------
    frequency_hz : float
        Natural frequency (Hz).
    harmonic : int
        Circumferential wave number n.
    clamped : bool
        True: a mode of the clamped bowl (hub held fixed, a fixed-interface mode); False: a
        mode of the coupled feeder (its n >= 1 modes keep their clamped shapes and
        frequencies: the 3-DOF support does not couple them).
    detail : str
        Appended in parentheses (e.g. the n = 0 family), with "x2" for a pair (n >= 1).

    Returns
    -------
    str
        Two lines: whose shape it is ("clamped bowl (fixed-interface)" or "coupled
        feeder"), then e.g. ``154.0 Hz, n = 0 (bending)``.
    """
    whose = "clamped bowl (fixed-interface)" if clamped else "coupled feeder"
    notes = [text for text in (detail, "x2" if harmonic else "") if text]
    tail = f" ({', '.join(notes)})" if notes else ""
    return f"{whose}\n{frequency_hz:.1f} Hz, n = {harmonic}{tail}"


def plot_mode_shapes(points_m: np.ndarray, shapes: np.ndarray, harmonics: Sequence[int],
                     titles: Sequence[str], path: Union[str, Path], *, columns: int = 3) -> Path:
    """Write the figure of several mode shapes, one 3-D panel each.

    Parameters
    ----------
    points_m : numpy.ndarray
        (points, 2): the meridian's (r, z) (m).
    shapes : numpy.ndarray
        (3, points, modes): U_r, U_theta, U_z per mode (m, any scale).
    harmonics : sequence of int
        Circumferential wave number of each mode.
    titles : sequence of str
        One title per panel (:func:`mode_title`).
    path : str or pathlib.Path
        Output PNG.
    columns : int
        Panels per row.

    Returns
    -------
    pathlib.Path
        The file written.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import cm

    count = shapes.shape[2]
    rows = max(1, -(-count // columns))
    fig = plt.figure(figsize=(4.0 * min(count, columns), 3.6 * rows))
    radius = float(np.max(points_m[:, 0]))
    for j in range(count):
        ax = fig.add_subplot(rows, min(count, columns), j + 1, projection="3d")
        _panel(ax, points_m, shapes[:, :, j], int(harmonics[j]), radius, cm)
        ax.set_title(titles[j], fontsize=10)
    fig.suptitle("Bowl mode shapes (deformation exaggerated; grey: undeformed)")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _panel(ax, points_m, shape, harmonic, radius, cm) -> None:
    peak = float(np.max(np.abs(shape))) or 1.0
    x0, y0, z0, _ = revolved_shape(points_m, np.zeros_like(shape), harmonic, 0.0)
    x, y, z, magnitude = revolved_shape(points_m, shape, harmonic, DISPLAY_SCALE * radius / peak)
    ax.plot_wireframe(x0, y0, z0, color="0.75", linewidth=0.3, rstride=4, cstride=6)
    colours = cm.viridis(magnitude / (float(magnitude.max()) or 1.0))
    ax.plot_surface(x, y, z, facecolors=colours, linewidth=0, antialiased=False, shade=False)
    span = 1.15 * radius
    ax.set_xlim(-span, span)
    ax.set_ylim(-span, span)
    ax.set_zlim(-0.2 * span, 1.1 * span)
    ax.set_box_aspect((1, 1, 0.65))
    ax.set_axis_off()


def plot_bowl_modes(bowl, path: Union[str, Path], *, max_frequency_hz: float = 500.0,
                    max_modes: Optional[int] = 9) -> Path:
    """Write the clamped bowl's mode shapes (hub held fixed), ascending, up to a frequency.

    Parameters
    ----------
    bowl : feeder_model.bowl.ReducedBowl
        From :func:`feeder_model.bowl.reduced_bowl`.
    path : str or pathlib.Path
        Output PNG.
    max_frequency_hz : float
        Modes up to this frequency (Hz).
    max_modes : int, optional
        At most this many panels.

    Returns
    -------
    pathlib.Path
        The file written.
    """
    chosen = [j for j, mode in enumerate(bowl.clamped_modes)
              if mode.frequency_hz <= max_frequency_hz][:max_modes]
    if not chosen:
        chosen = [0] if bowl.clamped_modes else []
    modes = [bowl.clamped_modes[j] for j in chosen]
    titles = [mode_title(m.frequency_hz, m.harmonic, clamped=True,
                         detail=m.family if m.harmonic == 0 else "") for m in modes]
    return plot_mode_shapes(bowl.meridian_points_m, bowl.clamped_shapes[:, :, chosen],
                            [m.harmonic for m in modes], titles, path)
