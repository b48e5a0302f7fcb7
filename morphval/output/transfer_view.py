"""A transfer's document (``studies.transfer``) as a table and a log-log plot."""
from __future__ import annotations


def _number(x, fmt: str = ".3e") -> str:
    return "-" if x is None else format(x, fmt)


def _order(part: dict) -> str:
    order = part["fitted_order"]
    return f"{order:.3f}" if order is not None else f"- ({part['order_reason']})"


def _large(part: dict) -> str:
    found = part["large_enough"]
    if found is None:
        return f"none ({part['large_enough_reason']})"
    return f"{found['value']:.4g} ({found['bound']})"


def _rows(part: dict, units: str) -> list[str]:
    lines = [f"{'value':>12}{'stabilized':>12}{'distance':>12}{'settling [s]':>14}"
             f"  peak input [{units}]"]
    for p in part["points"]:
        peak = ", ".join(f"{u:.4g}" for u in p["peak_input"] or [])
        lines.append(f"{p['value']:>12.4g}{str(p['stabilized']):>12}{_number(p['distance']):>12}"
                     f"{_number(p['settling_time'], '.4g'):>14}  {peak}"
                     + (f" ({p['status']}: {p['cause']})" if p["status"] != "ok" else ""))
    return lines


def table(doc: dict) -> str:
    """Per value: stabilized, distance, settling time, peak input; the orders and
    "large enough", for the law and, where run, for the corrected law."""
    units = ", ".join(doc["input_units"])
    head = (f"transfer of {doc['target']}'s {doc['controller']} to {doc['system']} as "
            f"{doc['parameter']} [{doc['parameter_unit']}] grows ({doc['family']}; horizon "
            f"{doc['horizon']:.4g} t/gamma, tolerance {doc['tolerance']:g})")
    target = doc["target_run"]
    lines = [head, f"the target's own closed loop: stabilized {target['stabilized']}, settling "
             f"{_number(target['settling_time'], '.4g')} s"]
    lines += _rows(doc, units)
    lines.append(f"fitted order {_order(doc)} (morph order {doc['expected_order']}); "
                 f"large enough: {_large(doc)}")
    fix = doc["corrected"]
    if fix is not None:
        lines.append("corrected law u = u_t + epsilon u1:")
        lines += _rows(fix, units)
        left = ("remaining -" + (f" ({fix['remaining_reason']})" if fix["remaining_reason"]
                                 else "") if fix["remaining"] is None
                else f"remaining {fix['remaining']:.3g} of the first-order difference")
        ratio = fix["large_enough_ratio"]
        lines.append(f"fitted order {_order(fix)}; large enough: {_large(fix)}"
                     + (f" (uncorrected over corrected: {ratio:.3g})" if ratio is not None else "")
                     + f"; {left}" + (f"; FAILED: {fix['failure']}" if fix["failure"] else ""))
    return "\n".join(lines)


def plot(doc: dict, path: str) -> None:
    """Log-log: the closed-loop distance against the growth value, the law's and the
    corrected law's; a value that did not stabilize is marked by a red x; the tolerance
    is a dotted line."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .figures import save

    fig, ax = plt.subplots(figsize=(5.5, 4), layout="constrained")
    parts = [("law", doc, "o-")]
    if doc["corrected"] is not None:
        parts.append(("corrected", doc["corrected"], "s--"))
    for label, part, style in parts:
        shown = [p for p in part["points"] if p["distance"]]
        if shown:
            ax.plot([p["value"] for p in shown], [p["distance"] for p in shown], style,
                    label=f"{label} (order {_order(part).split(' ')[0]})")
        failed = [p for p in part["points"] if not p["stabilized"]]
        if failed:
            ax.plot([p["value"] for p in failed], [1.0] * len(failed), "x", color="red", ms=9,
                    mew=2, clip_on=False, transform=ax.get_xaxis_transform())
    ax.axhline(doc["tolerance"], color="grey", ls=":", label=f"tolerance {doc['tolerance']:g}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(f"growth parameter {doc['parameter']} [{doc['parameter_unit']}]")
    ax.set_ylabel("closed-loop distance to the target's [dimensionless]")
    ax.set_title(f"{doc['target']}'s {doc['controller']} on {doc['system']} "
                 f"({doc['family']}); red x: not stabilized", fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    save(fig, path)
