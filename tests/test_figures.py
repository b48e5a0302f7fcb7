"""The report's figures: every axis says its quantity and unit, legends are legible and
off the data, the full-vs-dimensionless figures carry a residual panel, and the report
silences only MuJoCo's expected instability warnings.

The scenarios run shortened (a twentieth of their duration, same states and laws):
what is checked here is the drawing, not the verdicts (tests/test_scenarios.py).
"""
import dataclasses
import logging
import os
import re

import numpy as np
import pytest

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from morphval import report  # noqa: E402
from morphval.output import figures  # noqa: E402
from morphval.sim.simulate import simulate  # noqa: E402
from morphval.studies import scenarios  # noqa: E402
from morphval.systems import SYSTEMS  # noqa: E402

SHORTEN = 20
UNIT = re.compile(r"\[[^\]]+\]")  # a unit in brackets: [m], [rad], [s], [1], [m, rad]
PAIRS = ("figure_4_2", "figure_4_4", "figure_5_2", "figure_6_2")
#: how far the two runs of a pair may differ: rounding, except the pendubot's, whose
#: dimensionless run uses the thesis's gains as printed (5 digits; see below)
RESIDUAL_BOUND = {"figure_5_2": 1e-3}


@pytest.fixture(scope="module")
def runs():
    """name -> (scenario, verdict, trajectory) for every figure's scenarios, shortened."""
    wanted = {name for spec in figures.FIGURES.values() for name, _, _ in spec.curves}
    out = {}
    for scenario in scenarios.all_scenarios():
        if scenario.name in wanted:
            short = dataclasses.replace(scenario, duration=scenario.duration / SHORTEN)
            verdict, traj = scenarios.run(short)
            out[scenario.name] = (short, verdict, traj)
    assert set(out) == wanted
    return out


@pytest.fixture(scope="module")
def built(runs):
    figs = figures.build(runs)
    yield figs
    for fig in figs.values():
        plt.close(fig)


def data_axes(fig):
    return [ax for ax in fig.axes if ax.get_visible() and ax.axison]


def lay_out(fig):
    """Lay the figure out as a draw does (ticks, layout engine, text placed and measured),
    rasterizing nothing: what these checks read is the layout, not pixels."""
    fig.draw_without_rendering()


def assert_labelled_and_legible(fig):
    """Laid out once, as a draw lays it out: every axis says its quantity and [unit], tick
    labels and legends are at least 8 pt, and no legend covers an axes' data."""
    lay_out(fig)
    for ax in data_axes(fig):
        for label in (ax.get_xlabel(), ax.get_ylabel()):
            if ax.get_xlabel() == "" and label == "":  # a shared x axis above the bottom row
                continue
            assert UNIT.search(label), f"axis label {label!r} has no [unit]"
        assert UNIT.search(ax.get_ylabel()), f"y label {ax.get_ylabel()!r} has no [unit]"
        for text in ax.get_xticklabels() + ax.get_yticklabels():
            assert text.get_fontsize() >= 8
    renderer = fig.canvas.get_renderer()
    found = legends(fig)
    assert found, "no legend"
    for legend in found:
        assert all(t.get_fontsize() >= 8 for t in legend.get_texts())
        box = legend.get_window_extent(renderer)
        for ax in data_axes(fig):
            assert not box.overlaps(ax.get_window_extent(renderer)), \
                f"legend {[t.get_text() for t in legend.get_texts()]} covers an axes' data"


def legends(fig):
    return list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend()]


# ---- Figures 4.2-6.3 -------------------------------------------------------------------
def test_every_thesis_figure_is_built(built):
    assert set(built) == set(figures.FIGURES)


@pytest.mark.parametrize("key", list(figures.FIGURES))
def test_figure_axes_carry_quantity_and_unit(built, key):
    fig = built[key]
    assert_labelled_and_legible(fig)
    bottom = [ax for ax in data_axes(fig) if ax.get_xlabel()]
    assert bottom and all("t [s]" in ax.get_xlabel() for ax in bottom)


@pytest.mark.parametrize("key", PAIRS)
def test_full_vs_dimensionless_figures_have_a_small_log_residual_panel(built, runs, key):
    fig = built[key]
    axes = data_axes(fig)
    assert len(axes) == 4  # two coordinates, each over its residual
    residuals = [ax for ax in axes if ax.get_yscale() == "log"]
    assert len(residuals) == 2
    for ax in residuals:
        assert ax.get_ylabel().startswith("|d") and UNIT.search(ax.get_ylabel())
        assert "residual" in ax.get_title()
        y = np.concatenate([line.get_ydata() for line in ax.get_lines()])
        assert len(y) > 10 and np.all(np.isfinite(y))
        assert y.max() < RESIDUAL_BOUND.get(key, 1e-9)  # the same run, up to rounding
    curves = figures.FIGURES[key].curves
    t, err = figures.residual(runs[curves[0][0]][2], runs[curves[1][0]][2])
    full = runs[curves[0][0]][2]
    assert len(t) == len(full.t) and np.max(err) < RESIDUAL_BOUND.get(key, 1e-9)


def test_pendubot_residual_is_the_printed_gains_rounding(runs):
    """Figure 5.2's residual (~1e-4 rad) is not the forms disagreeing: with the
    dimensionless gains rescaled exactly from the full ones it falls to rounding."""
    scenario, _, dim = runs["pendubot_dimensionless"]
    full = runs["pendubot_full"][2]
    assert 1e-6 < figures.residual(full, dim)[1].max() < 1e-3
    _, exact = scenarios.run(dataclasses.replace(scenario, gains=None))
    assert figures.residual(full, exact)[1].max() < 1e-9


@pytest.mark.parametrize("key", ["figure_4_5", "figure_6_3"])
def test_other_figures_have_no_residual_panel(built, key):
    assert all(ax.get_yscale() == "linear" for ax in data_axes(built[key]))


def test_residual_sees_a_real_difference(runs):
    """Control: the residual of a run against a perturbed copy is the perturbation."""
    full = runs["cart_pole_full"][2]
    dim = runs["cart_pole_dimensionless"][2]
    bumped = dataclasses.replace(dim, q=dim.q + np.array([1e-3, 0.0]))
    t, err = figures.residual(full, bumped)
    l = SYSTEMS["cart_pole"]().params.l  # rho = x / l
    assert np.allclose(err[:, 0], 1e-3 * l, rtol=1e-6) and err[:, 1].max() < 1e-9


def test_residual_covers_only_the_common_times(runs):
    full = runs["two_link_full"][2]
    dim = runs["two_link_dimensionless"][2]
    half = len(dim.t) // 2
    cut = dataclasses.replace(dim, t=dim.t[:half], q=dim.q[:half], qd=dim.qd[:half],
                              u=dim.u[:half])
    t, err = figures.residual(full, cut)
    assert 0 < len(t) < len(full.t) and t[-1] <= cut.dimensional().t[-1] + 1e-12
    assert err.max() < 1e-9


def test_coordinate_units_come_from_the_joints():
    assert figures.coordinate_units(SYSTEMS["cart_pole"]()) == ("m", "rad")
    assert figures.coordinate_units(SYSTEMS["ball_beam"]()) == ("rad", "m")
    assert figures.coordinate_units(SYSTEMS["pendubot"]()) == ("rad", "rad")


# ---- the report's own plots -------------------------------------------------------------
def test_scenarios_figure_labelled(runs):
    fig = report.scenarios_figure(list(runs.values()))
    try:
        assert_labelled_and_legible(fig)
        for ax in data_axes(fig):
            assert ax.get_xlabel() == "time t [s]"
            assert ax.get_ylabel().startswith("q - q_goal [")
            texts = [t.get_text() for t in ax.get_legend().get_texts()]
            assert all(UNIT.search(t) for t in texts if "goal" in t)
    finally:
        plt.close(fig)


def test_convergence_figure_labelled():
    morphs = []
    for original, target, parameter in (("ball_arc", "ball_beam", "R"),
                                        ("pendubot", "cart_pole", "L1")):
        for engine in ("analytic", "mujoco"):
            values = np.logspace(1, 4, 7)
            morphs.append({"original": original, "target": target, "parameter": parameter,
                           "family": "tip", "engine": engine, "values": list(values),
                           "errors": list(2.0 / values), "order": 1.0, "expected_order": 1})
    fig = report.convergence_figure(morphs)
    try:
        assert_labelled_and_legible(fig)
        assert [ax.get_xlabel() for ax in data_axes(fig)] == ["growth parameter R [m]",
                                                              "growth parameter L1 [m]"]
        assert all(ax.get_xscale() == ax.get_yscale() == "log" for ax in data_axes(fig))
    finally:
        plt.close(fig)


# ---- the report's quiet expected warnings --------------------------------------------
def test_report_silences_only_mujocos_instability_warnings(caplog):
    """MuJoCo's instability warning (dm_control logs it through absl) is silenced and
    counted; any other warning, and errors, still get through; a diverging run is still
    reported as diverged."""
    import mujoco
    from dm_control.mujoco.wrapper import core  # noqa: F401  (MuJoCo's warnings -> absl)

    absl = logging.getLogger("absl")
    model = mujoco.MjModel.from_xml_string(
        '<mujoco><worldbody><body><joint name="j"/><geom size="0.1"/></body></worldbody>'
        '<actuator><motor joint="j"/></actuator></mujoco>')
    data = mujoco.MjData(model)
    law = lambda t, q, qd: np.array([0.0 if t < 0.05 else 1e12])  # noqa: E731
    said = []
    with caplog.at_level(logging.WARNING):
        with report.quiet_expected_warnings(said.append) as quiet:
            data.ctrl[0] = np.nan
            mujoco.mj_step(model, data)  # MuJoCo: "Nan, Inf or huge value in CTRL ..."
            traj = simulate(SYSTEMS["cart_pole"](), q0=[0.0, 0.3], duration=0.2, controller=law)
            absl.warning("Nan, Inf or huge value in QACC at DOF 0. The simulation is unstable.")
            absl.warning("something else went wrong")
            absl.error("Nan, Inf or huge value in an error")  # errors are never hidden
        assert traj.status == "diverged"  # the divergence is still the result
        absl.warning("Nan, Inf or huge value after the block")
    messages = [r.getMessage() for r in caplog.records if r.name == "absl"]
    assert not any("simulation is unstable" in m for m in messages)
    assert "something else went wrong" in messages
    assert "Nan, Inf or huge value in an error" in messages
    assert "Nan, Inf or huge value after the block" in messages
    assert quiet.count >= 2  # MuJoCo's own and the one logged by hand
    assert said and f"{quiet.count} MuJoCo instability warnings" in said[0]
    assert not any(isinstance(f, report._ExpectedWarnings) for f in absl.filters)


# ---- titles inside their figures, legends off the data (issue 17, items 6 and 7) ------
def _study_doc():
    """A study of the longest shipped names (its one-line title ran ~90 px past the right
    edge), errors that meet at every value, two diverged points at the top edge."""
    values = np.logspace(1, 4, 7)
    points = []
    for k, v in enumerate(values):
        diverged = k >= 5
        error = None if diverged else 3.0 / v
        points.append({"value": float(v), "open_loop_error": error, "final_state_error": error,
                       "closed_loop_error": None, "stabilized": None,
                       "status": "diverged" if diverged else "ok", "cause": None,
                       "open_loop_status": "diverged" if diverged else "ok",
                       "closed_loop_status": None})
    return {"original": "rotary_double_pendulum", "target": "cart_double_pole",
            "parameter": "R", "parameter_unit": "m", "family": "held_mass", "points": points,
            "fitted_order": 1.0, "expected_order": 1,
            "large_enough": {"tolerance": 0.01, "value": 300.0, "bound": "between_values"}}


def _lqr_doc():
    points = [{"value": v, "gain_distance": 1.0 / v, "linearization_distance": 2.0 / v,
               "stabilized": v < 1e3} for v in np.logspace(1, 4, 4)]
    return {"system": "rotary_double_pendulum", "target": "cart_double_pole",
            "family": "held_mass", "parameter": "R", "parameter_unit": "m", "points": points,
            "exact": False, "fitted_order": 1.0, "expected_order": 1}


def _basin_doc():
    from morphval.studies import basin as B

    rows = [B.STABILIZED * 2 + B.DIVERGED * 2] * 4
    return {"system": "rotary_double_pendulum", "target": "cart_double_pole",
            "controller": "a_law_with_a_long_name", "family": "held_mass", "parameter": "R",
            "parameter_unit": "m", "coordinates": ["rho", "theta1"], "grid": 4,
            "ranges": [[-2.0, 2.0], [-0.5, 0.5]], "horizon": 100.0,
            "points": [{"value": v, "basin": rows, "stabilized_fraction": 0.5,
                        "distance_to_target": 0.0} for v in (1.0, 10.0)],
            "target_basin": rows, "target_fraction": 0.5}


@pytest.fixture(scope="module")
def saved(runs, tmp_path_factory):
    """name -> (figure, drawn) for every figure a producer hands to ``figures.save`` (which
    fits and closes it): the study, basin, seven morphs' convergence and LQR plots and the
    thesis figures; ``drawn``: the figure's box and its titles' (text, box) in the saved
    PNG's pixels, as the PNG's own draw placed them (the last draw's)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from morphval.studies import basin as B
    from morphval.studies import lqr as L
    from morphval.studies import study as ST

    out, real, folder = {}, figures.save, tmp_path_factory.mktemp("saved")

    def keep(fig, path, dpi=110):
        def placed(event):
            drawn[:] = [fig.bbox.frozen(), [(t.get_text(), t.get_window_extent(event.renderer))
                                            for t in figures.titles(fig)]]
        drawn = []
        fig.canvas.mpl_connect("draw_event", placed)
        real(fig, path, dpi)
        FigureCanvasAgg(fig)  # closing left it a canvas that cannot draw
        out[os.path.basename(path)[:-4]] = (fig, tuple(drawn))
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(figures, "save", keep)
        ST.plot(_study_doc(), str(folder / "study.png"))
        B.plot(_basin_doc(), str(folder / "basin.png"))
        report.plot_convergence(_morphs(7), str(folder / "morphs.png"))
        L.plot(_lqr_doc(), str(folder / "lqr.png"))
        figures.draw(runs, str(folder))
    return out


def assert_titles_inside(bbox, titles):
    assert titles
    for text, box in titles:
        assert bbox.x0 <= box.x0 and box.x1 <= bbox.x1 and \
            bbox.y0 <= box.y0 and box.y1 <= bbox.y1, (text, box, bbox)


def test_every_producers_titles_fit(saved):
    """Every title inside its figure, in the PNG ``save`` wrote (its draw's own placing)."""
    assert set(saved) == {"study", "basin", "morphs", "lqr", *figures.FIGURES}
    for _, (bbox, titles) in saved.values():
        assert_titles_inside(bbox, titles)


def test_study_plot_shows_both_errors_and_its_legend_covers_no_point(saved):
    fig = saved["study"][0]
    lay_out(fig)
    renderer = fig.canvas.get_renderer()
    ax = data_axes(fig)[0]
    lines = {line.get_label(): line for line in ax.lines}
    opened, final = lines["open loop error"], lines["final state error"]
    # the open loop's markers drawn over the final state's, which are hollow and larger
    assert opened.get_zorder() > final.get_zorder()
    assert final.get_markerfacecolor() == "none"
    assert final.get_markersize() > opened.get_markersize()
    assert opened.get_marker() != final.get_marker()
    legend = legends(fig)[0].get_window_extent(renderer)
    points = np.vstack([line.get_transform().transform(line.get_xydata()) for line in ax.lines
                        if line.get_marker() not in (None, "None", "")])
    assert len(points) >= 12  # 5 + 5 errors, 2 diverged crosses
    assert not any(legend.contains(x, y) for x, y in points)


def _morphs(n):
    names = ["acrobot", "ball_arc", "pendubot", "rotary_pendulum", "two_link", "three_link",
             "rotary_double_pendulum"][:n]
    values = np.logspace(1, 4, 7)
    return [{"original": name, "target": "t", "parameter": "L", "family": "tip",
             "engine": engine, "values": list(values), "errors": list(2.0 / values),
             "order": 1.0, "expected_order": 1}
            for name in names for engine in ("analytic", "mujoco")]


def test_convergence_figure_of_seven_morphs_is_a_grid(saved):
    """Seven panels in one row were 3234 x 484 px (aspect 6.7); as the report saves it."""
    fig = saved["morphs"][0]
    width, height = fig.get_size_inches()
    assert 0.5 <= width / height <= 2
    assert len(data_axes(fig)) == 7
    assert_labelled_and_legible(fig)


def test_basin_axes_carry_units(saved):
    axes = data_axes(saved["basin"][0])
    l = SYSTEMS["cart_double_pole"].reference_length
    assert {ax.get_xlabel() for ax in axes if ax.get_xlabel()} == {f"rho [1]  (x / {l})"}
    assert {ax.get_ylabel() for ax in axes if ax.get_ylabel()} == {"theta1 [rad]"}
