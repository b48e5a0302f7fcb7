"""Reproductions of the thesis's Figures 4.2, 4.4, 4.5, 5.2, 6.2 and 6.3 from the
MuJoCo scenario runs (``scenarios``), each dimensionless or morphed run drawn
on the dimensional axes the thesis uses (time times gamma, coordinates mapped
back through Tables 4.1, 5.1, 6.1).

The figures that compare a full run with a dimensionless one (4.2, 4.4, 5.2,
6.2) carry a residual panel under each coordinate: |q_dimensionless(t) -
q_full(t)| on a log scale, in the coordinate's unit, the dimensionless run
mapped back and interpolated onto the full run's sample times (cubic Hermite,
from the samples and their rates: linear interpolation alone would err by
~dt^2 q''/8 ~ 1e-7, far above what the two runs differ by).

``build(runs)`` makes the matplotlib figures (for tests and notebooks),
``draw(runs, out)`` writes them as PNG; ``residual(full, other)`` is the
panel's data.
"""
from __future__ import annotations

import functools
import os
from dataclasses import dataclass

import numpy as np

#: a residual of exactly zero is drawn at this floor (log axis), in the coordinate's unit
RESIDUAL_FLOOR = 1e-16

@dataclass(frozen=True)
class Figure:
    """One thesis figure: its curves (scenario, legend label, style), its panels
    (coordinate index, how the thesis's dimensionless coordinate maps back) and, for
    a full-vs-dimensionless pair, a residual panel with a note on what it shows."""

    title: str
    curves: tuple
    panels: tuple
    residual: bool = False
    note: str = ""

    def __iter__(self):  # unpacks as the former (title, curves, panels) tuple
        return iter((self.title, self.curves, self.panels))


FIGURES = {
    "figure_4_2": Figure("Figure 4.2: cart-pole, full vs dimensionless",
                         (("cart_pole_full", "full", "-k"),
                          ("cart_pole_dimensionless", "dimensionless (mapped back)", "--r")),
                         ((0, "rho l"), (1, "")), True),
    "figure_4_4": Figure("Figure 4.4: rotary pendulum, full vs dimensionless",
                         (("rotary_pendulum_full", "full", "-k"),
                          ("rotary_pendulum_dimensionless", "dimensionless (mapped back)",
                           "--r")),
                         ((0, "rho l/R"), (1, "")), True),
    "figure_4_5": Figure("Figure 4.5: cart-pole vs morphed rotary pendulum",
                         (("cart_pole_full", "inverted pendulum cart", "-k"),
                          ("rotary_pendulum_morphed_kappa20",
                           "morphed rotary pendulum (mapped back)", "--r")),
                         ((0, "rho l"), (1, ""))),
    "figure_5_2": Figure("Figure 5.2: pendubot, full vs dimensionless",
                         (("pendubot_full", "full", "-k"),
                          ("pendubot_dimensionless", "dimensionless (mapped back)", "--r")),
                         ((0, "pi - rho L2/L1"), (1, "")), True,
                         "the thesis's dimensionless gains are printed to 5 digits "
                         "(k_pn = 1.5291, k_vn = 1.1288)"),
    "figure_6_2": Figure("Figure 6.2: two-link arm, full vs dimensionless",
                         (("two_link_full", "full", "-k"),
                          ("two_link_dimensionless", "dimensionless (mapped back)", "--r")),
                         ((0, "pi/2 + rho L2/L1"), (1, "")), True),
    "figure_6_3": Figure("Figure 6.3: morphed two-link arm (fully actuated cart-pole)",
                         (("two_link_morphed", "morphed (mapped back)", "-k"),),
                         ((0, "rho L2"), (1, ""))),
}

TIME_LABEL = "time t [s]  (t/gamma x gamma for the dimensionless runs)"


@functools.lru_cache(maxsize=64)
def _units(cls, variant: str = "joint") -> tuple:
    from ..systems import mjcf_util as mu

    system = cls()
    model = mu.compile_model(system.mjcf(variant))
    slide = 2  # mjtJoint.mjJNT_SLIDE
    return tuple("m" if model.jnt_type[j] == slide else "rad"
                 for j in range(len(system.coordinates)))


def coordinate_units(system) -> tuple:
    """Each full-form coordinate's unit, from the MuJoCo model's joints (the model
    contract: the first n joints are the coordinates): 'm' for a slide, 'rad' for a hinge."""
    return _units(type(system))


def axis_label(name: str, unit: str, note: str = "") -> str:
    """'x [m]' or, with the thesis's map back, 'x [m]  (rho l)'."""
    return f"{name} [{unit}]" + (f"  ({note})" if note else "")


def dimensionless_label(system, name: str) -> str:
    """The axis label of ``system``'s dimensionless coordinate ``name``: an angle keeps
    its unit ('theta [rad]'), a length is in reference lengths ('rho [1]  (x / l)')."""
    i = list(system.dimensionless_coordinates).index(name)
    full, unit = system.coordinates[i], coordinate_units(system)[i]
    if unit == "rad":
        return axis_label(name, unit)
    return axis_label(name, "1", f"{full} / {system.reference_length}")


def residual(full, other):
    """(t [s], |q_other(t) - q_full(t)| (samples x coordinates)) on the full run's times
    that both runs cover; ``other`` (any form) is mapped back to the full form first
    (``Trajectory.dimensional``) and interpolated by cubic Hermite splines."""
    from scipy.interpolate import CubicHermiteSpline

    a, b = full.dimensional(), other.dimensional()
    tb, qb, qdb = (np.asarray(x, float) for x in (b.t, b.q, b.qd))
    keep = np.isfinite(tb) & np.all(np.isfinite(qb), axis=1) & np.all(np.isfinite(qdb), axis=1)
    tb, qb, qdb = tb[keep], qb[keep], qdb[keep]
    _, first = np.unique(tb, return_index=True)  # strictly increasing knots
    tb, qb, qdb = tb[first], qb[first], qdb[first]
    ta, qa = np.asarray(a.t, float), np.asarray(a.q, float)
    inside = (ta >= tb[0] - 1e-12) & (ta <= tb[-1] + 1e-12) & np.all(np.isfinite(qa), axis=1)
    t = np.clip(ta[inside], tb[0], tb[-1])
    if len(tb) < 2:
        return t, np.abs(qa[inside] - qb[0])
    qi = CubicHermiteSpline(tb, qb, qdb, axis=0)(t)
    return t, np.abs(qi - qa[inside])


def build(runs: dict) -> dict:
    """The figures whose scenarios are in ``runs`` (name -> (scenario, verdict,
    trajectory)): key -> matplotlib Figure (the caller closes them)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import LogLocator, NullFormatter

    figures = {}
    for key, spec in FIGURES.items():
        title, curves, panels = spec.title, spec.curves, spec.panels
        if not all(name in runs for name, _, _ in curves):
            continue
        with_residual = spec.residual
        first = runs[curves[0][0]][2].dimensional()
        names, units = first.coordinates, coordinate_units(first.system)
        rows = 2 if with_residual and len(curves) == 2 else 1
        fig, axes = plt.subplots(rows, len(panels), figsize=(5.2 * len(panels), 3.0 + 2.2 * rows),
                                 squeeze=False, sharex="col", layout="constrained",
                                 gridspec_kw={"height_ratios": [2, 1.2][:rows]})
        for col, (i, note) in enumerate(panels):
            ax = axes[0, col]
            for name, label, style in curves:
                dim = runs[name][2].dimensional()
                ax.plot(dim.t, dim.q[:, i], style, lw=1.2, label=label)
            ax.set_ylabel(axis_label(names[i], units[i], note))
            ax.grid(alpha=0.3)
            if rows == 2:
                t, err = residual(runs[curves[0][0]][2], runs[curves[1][0]][2])
                res = axes[1, col]
                worst = float(np.max(err[:, i])) if len(err) else float("nan")
                res.semilogy(t, np.maximum(err[:, i], RESIDUAL_FLOOR), "-", color="tab:blue",
                             lw=0.6)
                top = max(10 ** np.ceil(np.log10(max(worst, RESIDUAL_FLOOR)) + 1), 1e-12)
                res.set_ylim(RESIDUAL_FLOOR / 2, top)
                res.yaxis.set_major_locator(LogLocator(numticks=8))
                res.yaxis.set_minor_formatter(NullFormatter())
                res.set_ylabel(f"|d{names[i]}| [{units[i]}]")
                res.set_title(f"residual |dimensionless - full|: max {worst:.1e} {units[i]}"
                              f" (zero drawn at {RESIDUAL_FLOOR:g})", fontsize=9)
                res.grid(True, which="major", alpha=0.3)
            axes[-1, col].set_xlabel(TIME_LABEL)
        handles, labels = axes[0, 0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), fontsize=9,
                   frameon=False)
        fig.suptitle(title + " (MuJoCo)" + (f"\nresidual: {spec.note}" if spec.note and rows == 2
                                             else ""), fontsize=11)
        figures[key] = fig
    return figures


def titles(fig) -> list:
    """The figure's title texts that are shown: its suptitle and every axes' titles."""
    found = [fig._suptitle] if fig._suptitle is not None else []
    for ax in fig.axes:
        found += [ax.title, ax._left_title, ax._right_title]
    return [t for t in found if t.get_visible() and t.get_text()]


#: rounds of ``fit_titles`` (each narrows an overflowing title; two sufficed on every plot)
FIT_ROUNDS = 8


def fit_titles(fig) -> None:
    """Break each title wider than the figure at spaces until it fits (a study plot's
    one-line title ran off the right edge). One layout per round places every title (a
    layout engine moves the axes, and their titles, each time): a draw without
    rendering, which lays out and measures text as a draw does but rasterizes nothing
    (half a draw's cost); a round rewraps those that overflow, until none does (at
    most ``FIT_ROUNDS``)."""
    renderer = fig.canvas.get_renderer()
    for _ in range(FIT_ROUNDS):
        fig.draw_without_rendering()
        wide = [t for t in titles(fig) if not _inside(t.get_window_extent(renderer), fig)]
        if not wide:
            return
        for text in wide:
            _rewrap(text, text.get_window_extent(renderer), fig.bbox.width)


def _inside(box, fig) -> bool:
    return box.x0 >= 0 and box.x1 <= fig.bbox.width


def _rewrap(text, box, right: float) -> None:
    """Wrap ``text`` at spaces to the room its alignment leaves it (95 % of it)."""
    import textwrap

    centre = (box.x0 + box.x1) / 2
    room = {"left": right - box.x0, "right": box.x1}.get(
        text.get_horizontalalignment(), 2 * min(centre, right - centre)) * 0.95
    lines = text.get_text().split("\n")
    longest = max(len(line) for line in lines)
    lines = [w for line in lines for w in textwrap.wrap(
        line, max(12, int(longest * room / box.width) - 1)) or [""]]
    text.set_text("\n".join(lines))


def save(fig, path: str, dpi: int = 110) -> None:
    """Write ``fig`` to ``path`` with its titles fitted (``fit_titles``) and close it."""
    import matplotlib.pyplot as plt

    fit_titles(fig)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)


def draw(runs: dict, out: str) -> list[str]:
    """Write every figure whose scenarios are in ``runs`` (name -> (scenario, verdict,
    trajectory)); returns the paths."""
    paths = []
    for key, fig in build(runs).items():
        path = os.path.join(out, key + ".png")
        save(fig, path, dpi=100)
        paths.append(path)
    return paths
