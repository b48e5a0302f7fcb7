"""A growth study's document (``studies.study``) as text and as a figure: the table of
``morphval study``, the summary table of the report, and the log-log plot of the errors.
Reads the document only and imports nothing of the studies.
"""
from __future__ import annotations

import math


def run_status(point: dict, run: str) -> str | None:
    """How ``run`` ("open_loop" or "closed_loop") of ``point`` ended: "ok", "diverged",
    "invalid", or None where it did not run."""
    return point[f"{run}_status"]


def _failed(point: dict, run: str) -> bool:
    return run_status(point, run) not in ("ok", None)


def _cell(point: dict, run: str, key: str) -> str:
    """A table's cell: the number, "-" where the run did not happen, or
    "diverged at t=..." ("invalid at t=...") for a run that did not end ok."""
    status = run_status(point, run)
    if status not in ("ok", None):
        at = point.get(f"{run}_diverged_at")
        return status if at is None else f"{status} at t={at:.3g}"
    return "-" if point.get(key) is None else f"{point[key]:.2e}"


def describe_point(point: dict) -> str:
    """One progress line's account of a point."""
    text = f"open-loop error {_cell(point, 'open_loop', 'open_loop_error')}"
    if point.get("closed_loop_status") is not None:
        text += f", closed-loop error {_cell(point, 'closed_loop', 'closed_loop_error')}"
    return text


def _unit(doc: dict) -> str:
    return doc.get("parameter_unit", "m")


def large_enough_text(doc: dict) -> str:
    """"R <= 0.2 m" (the first value passes), "R = 20 m", or "not reached"."""
    le = doc["large_enough"]
    if le["value"] is None:
        return "not reached"
    bound = le.get("bound", "between_values")
    sign = "\u2264" if bound == "at_most_first" else "="
    return f"{doc['parameter']} {sign} {le['value']:.4g} {_unit(doc)}"


def plot(doc: dict, path: str) -> None:
    """Log-log plot of the study's errors against the growth parameter; a point whose
    run diverged has no error and is marked by a red x at the top edge ("diverged"; an
    orange one: "invalid", a run that left its model's validity)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .figures import save

    fig, ax = plt.subplots(figsize=(5.5, 4.6), layout="constrained")
    ax.set_xscale("log")
    ax.set_yscale("log")
    pts = doc["points"]
    # the open loop's filled dots over the final state's larger hollow squares: where the
    # two errors agree (a run whose worst error is its last) both stay visible
    for key, style, marker in (("open_loop_error", "-", dict(marker="o", ms=5, zorder=4)),
                               ("final_state_error", "--", dict(marker="s", ms=10, mfc="none",
                                                                mew=1.5, zorder=3)),
                               ("closed_loop_error", ":", dict(marker="D", ms=6, zorder=4))):
        xs = [p["value"] for p in pts if p[key]]
        if xs:
            ax.plot(xs, [p[key] for p in pts if p[key]], style, label=key.replace("_", " "),
                    **marker)
    runs = ("open_loop", "closed_loop")
    for status, color in (("diverged", "red"), ("invalid", "darkorange")):
        # a point marked once, "diverged" over "invalid"; the legend names the runs
        marked = [p for p in pts if status in {run_status(p, r) for r in runs}
                  and (status == "diverged" or "diverged" not in {run_status(p, r) for r in runs})]
        if marked:  # at the top edge: x in data, y in axes coordinates
            which = [r.replace("_", " ") for r in runs
                     if any(run_status(p, r) == status for p in marked)]
            ax.plot([p["value"] for p in marked], [1.0] * len(marked), "x", color=color, ms=9,
                    mew=2, clip_on=False, transform=ax.get_xaxis_transform(), zorder=5,
                    label=f"{status} ({' and '.join(which)})")
    tol = doc["large_enough"]
    ax.axhline(tol["tolerance"], color="gray", lw=0.8, label=f"tolerance {tol['tolerance']:g}")
    if tol["value"]:
        ax.axvline(tol["value"], color="gray", lw=0.8, ls="--",
                   label=f"large enough: {large_enough_text(doc)}")
    ax.set_xlabel(f"growth parameter {doc['parameter']} [{_unit(doc)}]")
    ax.set_ylabel("trajectory error max |q - q_target| [dimensionless]")
    order = doc["fitted_order"]
    ax.set_title(f"{doc['original']} -> {doc['target']} ({doc['family']}): "
                 + ("no fitted order" if order is None else f"fitted order {order:.2f}")
                 + f" (vector field {doc['expected_order']})", fontsize=9, pad=10)
    ax.grid(True, which="both", alpha=0.3)
    fig.legend(fontsize=8, loc="outside lower center", ncol=2, frameon=False)  # off the data
    save(fig, path)


def table(doc: dict) -> str:
    """One study's points as a plain-text table, with its order and large-enough value;
    a diverged run reads "diverged at t=..." (t/gamma), never a number."""
    head = f"{doc['parameter']} [{_unit(doc)}]"
    lines = [f"{doc['original']} -> {doc['target']} as {doc['parameter']} grows ({doc['family']})",
             f"{head:>12}{'open loop':>21}{'final':>12}{'closed loop':>21}  stabilized"]
    for p in doc["points"]:
        final = "-" if _failed(p, "open_loop") else _cell(p, "open_loop", "final_state_error")
        lines.append(f"{p['value']:>12.4g}{_cell(p, 'open_loop', 'open_loop_error'):>21}"
                     f"{final:>12}{_cell(p, 'closed_loop', 'closed_loop_error'):>21}  "
                     f"{'-' if p['stabilized'] is None else p['stabilized']}"
                     + (f"  ({p['status']}: {p['cause']})" if p["status"] != "ok" else ""))
    if any(_failed(p, r) for p in doc["points"] for r in ("open_loop", "closed_loop")):
        lines.append("(t: dimensionless time t/gamma of the last sample before the run stopped)")
    lines += [order_sentence(doc), large_enough_sentence(doc)]
    return "\n".join(lines)


def order_sentence(doc: dict) -> str:
    """The order check, its verdict said every time: "fitted order 2.000, vector field 2
    (pass within 0.15): pass", or, with no order, why and "FAIL"."""
    order, expected = doc["fitted_order"], doc["expected_order"]
    within = f", within {doc['order_tolerance']:g}" if "order_tolerance" in doc else ""
    verdict = "pass" if doc.get("order_passed") else "FAIL"
    if order is None or not math.isfinite(order):
        reason = doc.get("order_reason") or "under two values with an open-loop error"
        return f"order check: {verdict}: no fitted order: {reason}; vector field {expected}"
    return f"order check: {verdict}: fitted order {order:.3f}, vector field {expected}{within}"


def large_enough_sentence(doc: dict) -> str:
    """What the sampled values say is large enough, as a sentence: "large enough: R = 100 m
    keeps the open-loop error below 0.01, with every larger value tested (10 m, the value
    before, does not)", or "no value tested is large enough for tolerance 0.01: ..."."""
    le, name, unit = doc["large_enough"], doc["parameter"], _unit(doc)
    error = f"the open-loop error below {le['tolerance']:g}"
    if le["value"] is None:
        return (f"no value tested is large enough for tolerance {le['tolerance']:g}: the "
                f"largest, {name} = {doc['points'][-1]['value']:.4g} {unit}, does not keep "
                f"{error}")
    text = f"large enough: {large_enough_text(doc)} keeps {error} "
    if le.get("bound", "between_values") == "at_most_first":
        return text + (f"({le['value']:.4g} {unit}, the smallest value tested, and every "
                       f"larger one do)")
    before = max(p["value"] for p in doc["points"] if p["value"] < le["value"])
    return text + (f"(it and every larger value tested do; {before:.4g} {unit}, the value "
                   f"before, does not)")


def summary_table(docs: list[dict]) -> str:
    tolerances = {d["large_enough"]["tolerance"] for d in docs}
    shared = len(tolerances) == 1
    head = f"large enough (err<{next(iter(tolerances)):g})" if shared else "large enough"
    lines = [f"{'study':<34}{'order':>7}{'v.f.':>6}{head:>25}  closed loop stabilized"]
    for d in docs:
        le = large_enough_text(d) + ("" if shared else f" (err<{d['large_enough']['tolerance']:g})")
        stab = [p["stabilized"] for p in d["points"]]
        stab_text = ("-" if all(s is None for s in stab)
                     else f"{sum(s is True for s in stab)}/{len(stab)} values")
        for status in ("diverged", "invalid"):
            times = [p.get("closed_loop_diverged_at") for p in d["points"]
                     if run_status(p, "closed_loop") == status]
            if times:
                known = [t for t in times if t is not None]
                span = ("" if not known else f" at t={min(known):.3g}" if min(known) == max(known)
                        else f" at t={min(known):.3g}..{max(known):.3g}")
                stab_text += f", {len(times)} {status}{span}"
        order = "-" if d["fitted_order"] is None else f"{d['fitted_order']:.3f}"
        lines.append(f"{d['original'] + ' -> ' + d['target']:<34}{order:>7}"
                     f"{d['expected_order']:>6}{le:>25}  {stab_text}")
    return "\n".join(lines)


def csv_text(doc: dict) -> str:
    """The study's points as CSV (one row a value; an empty cell for null)."""
    keys = ["value", "open_loop_error", "final_state_error", "closed_loop_error", "stabilized",
            "status", "open_loop_status", "open_loop_diverged_at", "closed_loop_status",
            "closed_loop_diverged_at"]
    lines = [",".join(keys)] + [",".join("" if p.get(k) is None else str(p[k]) for k in keys)
                                for p in doc["points"]]
    return "\n".join(lines) + "\n"
