"""The ``morphval`` command line (the README's "Command line"): a thin layer over the API.

Exit status: 0 when every check passed and every run ended ``ok``; 1 when a
check failed, a run diverged or left its model's validity, a law did not
stabilize (``simulate --controller``), or morphval itself failed (a bug, said as
such); 2 on bad input, with one line naming the argument, its allowed range and
the value received; 130 (128 + SIGINT, as a shell reports a Ctrl-C) when
interrupted, the partial output removed; 141 (128 + SIGPIPE, as a shell reports
``seq 1e6 | head -1``'s writer) with nothing printed when stdout's reader has gone,
a ``| head`` that read enough. No traceback reaches a user. With ``--json``
stdout holds one JSON document and nothing else (no NaN or Infinity: null);
progress and tables go to stderr in that case.
"""
from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import re
import select
import signal
import sys
import warnings
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the annotations' name; the package loads when a command runs (main)
    from .systems import System

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2
#: what a shell reports for a process a signal stopped: 128 + the signal's number
EXIT_INTERRUPTED = 128 + int(signal.SIGINT)  # 130
EXIT_CLOSED_PIPE = 128 + int(signal.SIGPIPE)  # 141
#: the most random states per parameter set ``crosscheck`` and ``report`` take
#: (1e4 x 5 sets x 7 systems is ~3 min)
MAX_STATES = 10_000


class BadInput(Exception):
    """A one-line error for the user; exit status 2."""


# ---------------------------------------------------------------------------
# argument helpers
def parse_assignments(items, what: str) -> dict[str, float]:
    """NAME=VALUE pairs into a dict of finite floats."""
    values = {}
    for item in items or []:
        name, sep, text = item.partition("=")
        if not sep or not name:
            raise BadInput(f"{what} expects NAME=VALUE, got {item!r}")
        try:
            value = float(text)
        except ValueError:
            raise BadInput(f"{what} {name}: {text!r} is not a number") from None
        if not math.isfinite(value):
            raise BadInput(f"{what} {name}: must be finite, got {text}")
        values[name] = value
    return values


def parse_values(text: str | None) -> list[float] | None:
    """``--values V,V,...``: positive finite growth values (None: the command's default)."""
    if text is None:
        return None
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise BadInput(f"--values expects numbers separated by commas, got {text!r}") from None
    if any(not (math.isfinite(v) and v > 0) for v in values):
        raise BadInput(f"--values must be positive and finite, got {text}")
    return values


def make_system(name: str, assignments) -> System:
    from . import systems as S

    try:
        return S.get(name, **parse_assignments(assignments, "--set"))
    except ValueError as exc:  # ParameterError, or an unknown name
        raise BadInput(str(exc)) from None


def check_names(names):
    from . import systems as S

    for name in names or []:
        try:
            S.lookup(name)
        except ValueError as exc:
            raise BadInput(str(exc)) from None
    return names


def load_system_files(paths) -> list:
    """``--system-file``: register the systems (and laws) each file defines; returns them."""
    from . import systems as S

    loaded = []
    for path in paths or []:
        try:
            loaded += S.load_file(path)
        except ValueError as exc:
            raise BadInput(str(exc)) from None
        except Exception as exc:  # the user's own code failed to import
            raise BadInput(f"--system-file {path}: {type(exc).__name__}: {exc}") from None
    return loaded


@contextlib.contextmanager
def whole_or_none(path: str):
    """The file ``path`` as the block writes it, or none when the block fails midway (a
    Ctrl-C while a long CSV is written): never a partial file. Paths are checked before
    any work (``errors.output_file``), so a failure here is one in the middle of writing."""
    try:
        yield
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.remove(path)
        raise


def emit(doc, as_json: bool, text: str) -> None:
    from . import errors as E

    if as_json:
        print(json.dumps(E.jsonable(doc), indent=1, allow_nan=False))
    else:
        print(text)


def progress(message: str) -> None:
    from . import progress as P

    P.note(message)


def run_verdict(command: str, traj) -> int:
    """0 for a run that ended ok; else one line on stderr and 1."""
    if traj.ok:
        return EXIT_OK
    cause = re.sub(r" at t = [-+.\deE]+( s)?$", "", str(traj.cause))
    clock = "s" if traj.form == "full" else "t/gamma"
    print(f"morphval: {command}: {traj.system.name} {traj.status} at t = {traj.diverged_at:.6g}"
          f" {clock}: {cause}", file=sys.stderr)
    return EXIT_FAILED


# ---------------------------------------------------------------------------
# commands
def cmd_model(args) -> int:
    from . import errors as E
    from .systems.mjcf_util import compile_model, xml

    if args.output is not None:
        E.output_file("-o", args.output, (".xml",))
    system = make_system(args.system, args.set)
    system.check_variant(args.variant)
    root = system.mjcf(args.variant)
    compile_model(root)  # a model that does not compile is never written
    text = xml(root)
    if args.output is not None:
        with whole_or_none(args.output), open(args.output, "w") as f:
            f.write(text)
        progress(f"wrote {args.output} ({system.name}, {args.variant})")
    else:
        sys.stdout.write(text)
    return EXIT_OK


def cmd_crosscheck(args) -> int:
    from . import errors as E
    from . import systems as S
    from .checks import crosscheck

    E.integer("--states", args.states, lo=1, hi=MAX_STATES)
    E.integer("--seed", args.seed, lo=0, hi=2 ** 32 - 1)
    if args.stock:
        return crosscheck_stock(args)
    if args.engine in ("drake", "pinocchio"):
        return crosscheck_engine(args)
    if args.mjcf is not None:
        return crosscheck_mjcf(args)
    names = check_names(args.systems) or list(S.SYSTEMS)
    if args.sampled:
        return crosscheck_sampled(args, names)
    doc = crosscheck.run(names, states=args.states, seed=args.seed,
                         progress=lambda r: progress(f"  {r.name}: checked {r.states} states"))
    emit(doc, args.json, crosscheck.table(doc))
    return EXIT_OK if doc["passed"] else EXIT_FAILED


def crosscheck_engine(args) -> int:
    """``crosscheck --engine drake|pinocchio``: each named system's MJCF in the engine
    against MuJoCo and the analytic equations, or with ``--mjcf FILE`` the engine's own
    parse of the file against MuJoCo's M and bias (exit 1 when they disagree: a finding);
    without the engine one line, "skipped: ...", and exit 0 (an optional engine is never
    a failure)."""
    import importlib

    from . import systems as S
    from .checks import engines

    engine = importlib.import_module(f".checks.{args.engine}", __package__)
    if args.sampled:
        raise BadInput(f"crosscheck: --engine {args.engine} does not take --sampled")
    if args.mjcf is not None:
        if args.systems:
            raise BadInput("crosscheck: give SYSTEM names or --mjcf FILE, not both")
        engines.compile_file(args.mjcf)
        why = engine.available()
        if why:
            print(f"skipped: {args.engine} cross-check: {why}")
            return EXIT_OK
        doc = engine.file_agreement(args.mjcf, states=args.states, seed=args.seed)
        emit(doc, args.json, engines.file_table(doc))
        return EXIT_FAILED if doc["passed"] is False else EXIT_OK
    names = check_names(args.systems) or list(S.SYSTEMS)
    doc = engine.run(names, states=args.states, seed=args.seed,
                     progress=lambda r: progress(f"  {r['name']}: checked {r['states']} states"))
    emit(doc, args.json, engine.table(doc))
    return EXIT_OK if doc["passed"] else EXIT_FAILED


def crosscheck_sampled(args, names) -> int:
    """``crosscheck --sampled``: MuJoCo's held law against the held ODE, the continuous law
    against the held one, and MuJoCo with the law at its RK4 stages against the continuous
    one, for each named system with a default law."""
    from .checks import sampled

    doc = sampled.run(names, progress=lambda name: progress(f"  {name}: sampled-data runs done"))
    emit(doc, args.json, sampled.table(doc))
    return EXIT_OK if doc["passed"] else EXIT_FAILED


def crosscheck_mjcf(args) -> int:
    """``crosscheck --mjcf FILE``: a planar file's derived equations against MuJoCo on that
    very file, and on every file our numeric rigid-body tree's M, bias, springs, dampers
    and B against MuJoCo's; a file without degrees of freedom has nothing to compare
    (exit 0, saying so)."""
    from .mechanism import from_mjcf

    if args.systems:
        raise BadInput("crosscheck: give SYSTEM names or --mjcf FILE, not both")
    doc = from_mjcf.crosscheck_file(args.mjcf, states=args.states, seed=args.seed)
    emit(doc, args.json, mjcf_table(doc))
    return EXIT_FAILED if doc["passed"] is False else EXIT_OK


def mjcf_table(doc: dict) -> str:
    """``crosscheck --mjcf``'s text: the planar line (planar path), the tree's errors, and
    what was not compared."""
    verdict = {True: "passed", False: "FAILED", None: "nothing to compare"}[doc["passed"]]
    lines = []
    if doc["path"] == "planar":
        lines.append(
            f"{doc['file']}: {doc['system']} ({', '.join(doc['coordinates'])}; inputs "
            f"{', '.join(doc['inputs']) or 'none'})\n"
            f"  M rel err {doc['mass_matrix_rel_err']:.1e}, bias {doc['bias_rel_err']:.1e}, "
            f"B {doc['input_map_err']:.1e}, regenerated model {doc['regenerated_rel_err']:.1e}")
        tree = doc["numeric"]
    else:
        lines.append(f"{doc['file']}: {doc['dofs']} dofs, checked on the numeric path "
                     f"({doc['planar_refusal']})")
        tree = doc
    terms = ", ".join(f"{name} {'-' if tree[key] is None else format(tree[key], '.1e')}"
                      for key, name in (("mass_matrix_rel_err", "M"), ("bias_rel_err", "bias"),
                                        ("spring_rel_err", "spring"),
                                        ("damper_rel_err", "damper"), ("input_map_err", "B")))
    lines.append(f"  numeric tree: {terms} (tolerance {doc['tolerance']:g}, {doc['states']} "
                 f"states, {doc['seconds']:.1f} s): {verdict}")
    lines += [f"  not compared: {reason}" for reason in doc["not_compared"]]
    return "\n".join(lines)


def crosscheck_stock(args) -> int:
    """``crosscheck --stock``: every model file of dm_control's suite and Gymnasium's MuJoCo
    assets (``mechanism.stock``), with Drake's and Pinocchio's agreement."""
    from .mechanism import stock

    if args.systems or args.mjcf is not None or args.sampled or args.engine != "mujoco":
        raise BadInput("crosscheck: --stock checks the stock model files; it takes no SYSTEM, "
                       "--mjcf, --sampled or --engine")
    doc = stock.table(states=args.states, seed=args.seed,
                      progress=lambda r: progress(f"  {r['file']}: {r['seconds']:.1f} s"))
    emit(doc, args.json, stock.text(doc))
    return EXIT_OK if doc["passed"] else EXIT_FAILED


def cmd_derive(args) -> int:
    from . import systems as S
    from .mechanism import from_mjcf, summary

    if (args.system is None) == (args.mjcf is None):
        raise BadInput("derive: give one SYSTEM or --mjcf FILE")
    source = from_mjcf.describe(args.mjcf) if args.mjcf else S.lookup(args.system)
    rules = {}
    for item in args.rule or []:
        name, sep, expr = item.partition("=")
        if not sep or not name.strip() or not expr.strip():
            raise BadInput(f"--rule expects NAME=EXPRESSION, got {item!r}")
        rules[name.strip()] = expr.strip()
    if rules and not args.grow:
        raise BadInput("--rule needs --grow P (the parameter the rules are written in)")
    repeating = args.repeating.split(",") if args.repeating is not None else None
    if repeating is not None and len(repeating) != 3:
        raise BadInput(f"--repeating expects LENGTH,MASS,GRAVITY, got {args.repeating!r}")
    doc = summary.document(source, grow=args.grow, family=args.family, rules=rules,
                           repeating=repeating)
    if args.latex:
        print(summary.latex(doc))
        return EXIT_OK
    emit(doc, args.json, summary.text(doc))
    return EXIT_OK if summary.passed(doc) else EXIT_FAILED


def _add_synthesize_parser(sub, common) -> None:
    p = sub.add_parser("synthesize", parents=[common],
                       help="the inverse morph: small mechanisms whose limit is TARGET")
    p.add_argument("target", metavar="TARGET")
    p.add_argument("--bodies", default="2", metavar="N", help="at most N bodies (1 to 3, default 2)")
    p.add_argument("--workers", default=None, metavar="N", help="processes (default 2)")
    p.add_argument("--out", default=None, metavar="DIR",
                   help="also write synthesize_<TARGET>.json there (atomically)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_synthesize)


def cmd_synthesize(args) -> int:
    from .mechanism import synthesize

    def count(option, text):  # one line for a bad number, not argparse's usage
        try:
            return None if text is None else int(text)
        except ValueError:
            raise BadInput(f"{option} expects an integer, got {text!r}") from None
    doc = synthesize.synthesize(args.target, bodies=count("--bodies", args.bodies),
                                workers=count("--workers", args.workers), out=args.out,
                                progress=progress)
    emit(doc, args.json, synthesize.text(doc))
    if not doc["candidates"]:
        print(f"morphval: no candidate: no mechanism of up to {doc['bodies']} bodies has "
              f"{doc['target']} as its limit", file=sys.stderr)
    return EXIT_OK if synthesize.passed(doc) else EXIT_FAILED


def cmd_errata(args) -> int:
    from .checks.errata import ERRATA

    doc = {"errata": [e.asdict() for e in ERRATA]}
    lines = [f"{len(ERRATA)} printed equations of chapters 3-6 that do not hold:"]
    for e in ERRATA:
        lines += [f"\n({e.equation}) [{e.kind}]", f"  printed: {e.printed}",
                  f"  correct: {e.correct}", f"  {e.note}"]
    emit(doc, args.json, "\n".join(lines))
    return EXIT_OK


def parse_initial(system: System, form: str, items):
    """--ic NAME=VALUE (a coordinate of the form) or NAME_dot=VALUE (its rate)."""
    coords = system.form_coordinates(form)
    q, qd = [0.0] * len(coords), [0.0] * len(coords)
    for name, value in parse_assignments(items, "--ic").items():
        base, rate = (name[:-4], True) if name.endswith("_dot") else (name, False)
        if base not in coords:
            raise BadInput(f"--ic {name}: unknown coordinate for the {form} form of "
                           f"{system.name}; known: {', '.join(coords)} (and _dot rates)")
        (qd if rate else q)[coords.index(base)] = value
    return q, qd


def cmd_simulate(args) -> int:
    """``simulate``: one rollout; with a law, also its verdict (``studies.verdict``) and
    the final distance to the goal. Exit 1 when the run did not end ok, or when a law
    ran and did not stabilize (the law failed: a run can be valid and the law useless)."""
    from . import errors as E

    if args.out is not None:
        E.output_file("--out", args.out, (".csv", ".npz"))
    every = E.integer("--every", args.every, lo=1)
    system = make_system(args.system, args.set)
    system.check_form(args.form)
    q0, qd0 = parse_initial(system, args.form, args.ic)
    import controllers  # after the input's checks: a bad one is said before MuJoCo loads
    from .sim.simulate import simulate

    controller = (controllers.make(args.controller, system, args.form)
                  if args.controller is not None else None)
    traj = simulate(system, form=args.form, engine=args.engine, variant=args.variant,
                    controller=controller, q0=q0, qd0=qd0, duration=args.duration,
                    hold=args.hold, stages=args.stages, integrator=args.integrator,
                    timestep=args.timestep)
    if args.out is not None:
        with whole_or_none(args.out):
            traj.save(args.out)
    judged = judge_law(traj)
    text = (f"{system.name} ({args.form}, {args.engine}, {args.variant}) "
            f"controller={traj.controller}: {traj.status}"
            + (f" at t = {traj.diverged_at:.4g} ({traj.cause})" if not traj.ok else "")
            + (f"\n  final state at {state_text(traj)}" if len(traj.t) else "")
            + (f"\n  {judged['sentence']}" if judged else "")
            + (f"\n  written to {args.out}" if args.out else ""))
    doc = traj.asdict()
    for key in ("t", "q", "qd", "u"):
        doc[key] = doc[key][::every] + ([doc[key][-1]] if (len(doc[key]) - 1) % every else [])
    doc.update({key: judged.get(key) for key in ("stabilized", "goal", "goal_distance")})
    emit(doc, args.json, text)
    verdict = run_verdict("simulate", traj)
    if verdict == EXIT_OK and judged and not judged["stabilized"]:
        print(f"morphval: simulate: {system.name} under {traj.controller} did not stabilize: "
              f"{judged['goal_distance']:.3g} from the goal at the end", file=sys.stderr)
        return EXIT_FAILED
    return verdict


def judge_law(traj) -> dict:
    """A closed loop's verdict, the one judgement of ``studies.verdict`` in the run's own
    coordinates (the full form's rad and m, as the scenarios; the dimensionless ones, as
    the studies), about the law's goal: the equilibrium the growth studies and the LQR
    hold (``controllers.lqr.equilibrium``: upright, the scaling's q0 in full form, the
    origin otherwise). ``{}`` for a run without a law (nothing to judge)."""
    if traj.controller is None:
        return {}
    from controllers.lqr import equilibrium
    from .studies import verdict as V

    goal = equilibrium(traj.system, traj.form)
    stabilized = V.stabilized(traj.t, traj.q, goal, diverged=not traj.ok)
    distance = float(V.error_to_goal(traj.q, goal)[-1]) if len(traj.t) else math.nan
    window = f"within {V.SETTLE_BAND:g} of it over the last {V.SETTLE_WINDOW:.0%} of the run"
    sentence = (f"{traj.controller} {'stabilized' if stabilized else 'did not stabilize'} "
                f"it: at the end {distance:.3g} from the goal ({goal_text(traj, goal)}) in "
                f"its farthest coordinate; stabilized means {window}")
    return {"stabilized": stabilized, "goal": goal.tolist(), "goal_distance": distance,
            "sentence": sentence}


def form_units(traj) -> list[str]:
    """Each coordinate's unit in the run's form: in full form the model's joint's (m for
    a slide, rad for a hinge); in a dimensionless form an angle kept under its own name
    stays in rad, and every other coordinate (a length over the reference length) is a
    pure number, ''."""
    from .output.figures import coordinate_units

    behind = traj.model_system
    units = dict(zip(behind.coordinates, coordinate_units(behind)))
    if traj.form == "full":
        return [units[c] for c in traj.coordinates]
    return ["rad" if units.get(c) == "rad" else "" for c in traj.coordinates]


def _named(names, values, units) -> str:
    return ", ".join(f"{n} = {v + 0.0:.4g}" + (f" {u}" if u else "")  # + 0.0: no "-0"
                     for n, v, u in zip(names, values, units))


def state_text(traj) -> str:
    """'t = 10 s: x = 0.0028 m, theta = 0.0031 rad; x' = ... m/s, theta' = ... rad/s' for
    the last sample (rates per unit of t/gamma in a dimensionless form)."""
    units = form_units(traj)
    names = traj.coordinates
    rates = [n + "'" for n in names]
    if traj.form == "full":
        rate_units = [f"{u}/s" for u in units]
        return (f"t = {traj.t[-1]:.4g} s: {_named(names, traj.q[-1], units)}; "
                f"{_named(rates, traj.qd[-1], rate_units)}")
    return (f"t/gamma = {traj.t[-1]:.4g}: {_named(names, traj.q[-1], units)}; "
            f"{_named(rates, traj.qd[-1], units)} (rates per unit t/gamma)")


def goal_text(traj, goal) -> str:
    return _named(traj.coordinates, goal, form_units(traj))


def cmd_scenario(args) -> int:
    from . import errors as E
    from .studies import scenarios

    table = scenarios.by_name()
    for name in args.names:
        E.choice("scenario", name, table)
    results = []
    for name in args.names or list(table):
        progress(f"  running {name} ...")
        results.append(scenarios.run(table[name])[0])
    emit({"scenarios": results}, args.json, scenarios.table(results))
    return EXIT_OK if all(r["passed"] for r in results) else EXIT_FAILED


def cmd_study(args) -> int:
    from . import errors as E
    from .studies import study

    check_names([args.system])
    values = parse_values(args.values)
    E.real("--tolerance", args.tolerance, lo=0, lo_open=True)
    E.output_dir("--out", args.out)
    doc = study.study(args.system, family=args.family, values=values, out=args.out,
                      tolerance=args.tolerance, workers=args.workers,
                      closed_loop=not args.open_loop_only, progress=progress,
                      scheduler=args.scheduler, controller=args.controller,
                      integrator=args.integrator, timestep=args.timestep)
    study.plot(doc, f"{args.out}/{doc['original']}_{doc['family']}.png")
    emit(doc, args.json, study.table(doc) + f"\nwritten to {args.out}/ ({doc['original']}_"
                                            f"{doc['family']}.json, .csv, .png)")
    return EXIT_OK if doc["order_passed"] else EXIT_FAILED


def cmd_lqr(args) -> int:
    from . import errors as E
    import os

    from .studies import lqr

    check_names([args.system])
    values = parse_values(args.values)
    if args.out is not None:
        E.output_dir("--out", args.out)
    doc = lqr.lqr(args.system, family=args.family, values=values, progress=progress)
    text = lqr.table(doc)
    if args.out is not None:
        os.makedirs(args.out, exist_ok=True)
        stem = os.path.join(args.out, f"lqr_{doc['system']}_{doc['family']}")
        with open(stem + ".json", "w", encoding="utf-8") as f:
            json.dump(E.jsonable(doc), f, indent=1, allow_nan=False)
        lqr.plot(doc, stem + ".png")
        text += f"\nwritten to {stem}.json and .png"
    emit(doc, args.json, text)
    return EXIT_OK


def _add_learn_parser(sub, common) -> None:
    p = sub.add_parser("learn", parents=[common],
                       help="a policy learned on a target's balance task, carried to its "
                            "originals as they grow: dimensionless, naive (SI) and the LQR")
    p.add_argument("target", metavar="TARGET")
    p.add_argument("--timesteps", type=int, default=None, metavar="N",
                   help="PPO's environment steps (default 50000)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--episodes", type=int, default=None, metavar="N",
                   help="balance episodes per law and size (default 5)")
    p.add_argument("--values", metavar="V,V,...", help="growth values [m] (default: 3 decades)")
    p.add_argument("--out", default="learn", metavar="DIR",
                   help="the policies' cache and learn_<target>.json, .txt, .png")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_learn)


def _cmd_learn(args) -> int:
    from . import errors as E
    from . import learned

    E.output_dir("--out", args.out)
    doc = learned.learn(args.target, out=args.out, seed=args.seed,
                        timesteps=learned.TIMESTEPS if args.timesteps is None else args.timesteps,
                        episodes=learned.EPISODES if args.episodes is None else args.episodes,
                        values=parse_values(args.values))
    stem = os.path.join(args.out, f"learn_{doc['target']}")
    text = learned.table(doc)
    with open(stem + ".json", "w", encoding="utf-8") as f:
        json.dump(E.jsonable(doc), f, indent=1, allow_nan=False)
    with open(stem + ".txt", "w", encoding="utf-8") as f:
        f.write(text + "\n")
    learned.plot(doc, stem + ".png")
    emit(doc, args.json, text + f"\nwritten to {stem}.json, .txt and .png")
    return EXIT_OK


def cmd_basin(args) -> int:
    """``basin``: exit 0 when the basins ran and were written, whatever they show (a law
    that stabilizes nothing is a result, not a failure), 1 when no state of any basin
    ended ok (nothing to read but the causes); 2 on bad input (a timestep above the
    closed loop's bar among it)."""
    from . import errors as E
    from .studies import basin

    check_names([args.system])
    values = parse_values(args.values)
    ranges = None
    if args.ranges is not None:
        try:
            lo_x, hi_x, lo_a, hi_a = (float(v) for v in args.ranges.split(","))
        except ValueError:
            raise BadInput(f"--ranges expects four numbers POS_LO,POS_HI,ANGLE_LO,ANGLE_HI, "
                           f"got {args.ranges!r}") from None
        ranges = ((lo_x, hi_x), (lo_a, hi_a))
    E.output_dir("--out", args.out)
    doc = basin.basin(args.system, values=values, grid=args.grid, controller=args.controller,
                      family=args.family, horizon=args.horizon, timestep=args.timestep,
                      ranges=ranges, mirror=not args.no_mirror, out=args.out, progress=progress,
                      scheduler=args.scheduler, integrator=args.integrator)
    name = f"{doc['system']}_{doc['family']}_basin"
    emit(doc, args.json, basin.table(doc) + f"\nwritten to {args.out}/ ({name}.json, .png)")
    return EXIT_OK if doc["ended_ok"] else EXIT_FAILED


def cmd_render(args) -> int:
    from . import errors as E
    from . import systems as S
    import controllers
    from .output import replay
    from .output.camera import RenderUnavailable, check_extent
    from .sim.simulate import simulate
    from .studies import pair

    E.output_file("-o", args.output, (".mp4",))
    system = make_system(args.system, args.set)
    E.real("--duration", args.duration, lo=0, lo_open=True)
    try:
        if args.side_by_side:
            if system.target is None:
                raise BadInput(f"{system.name} does not morph; --side-by-side needs one of "
                               f"{', '.join(S.morphing())}")
            q0, qd0 = parse_initial(system.target(), "dimensionless", args.ic)
            check_extent(system)
            value = getattr(system.params, system.growth_parameter)
            original, target = pair.run_pair(type(system)(), value, args.family, q0, qd0,
                                             args.duration, controller=args.controller,
                                             closed_loop=args.controller is not None,
                                             integrator=args.integrator, timestep=args.timestep)
            info = replay.render_side_by_side(original, target, args.output,
                                              duration=args.duration)
            runs = (original, target)
        else:
            q0, qd0 = parse_initial(system, "full", args.ic)
            check_extent(system)
            ctrl = (controllers.make(args.controller, system, "full")
                    if args.controller is not None else None)
            traj = simulate(system, controller=ctrl, q0=q0, qd0=qd0, duration=args.duration,
                            variant=args.variant, integrator=args.integrator,
                            timestep=args.timestep)
            info = replay.render_trajectory(traj, args.output, variant=args.variant,
                                            duration=args.duration)
            runs = (traj,)
    except RenderUnavailable as exc:
        print(f"morphval: error: {exc}", file=sys.stderr)
        return EXIT_FAILED
    print(f"wrote {info['path']}: {info['frames']} frames at {info['fps']:g} fps, "
          f"{info['width']}x{info['height']}", file=sys.stderr)
    return max(run_verdict("render", traj) for traj in runs)


def parse_list(option: str, text: str | None, convert=str) -> list | None:
    """``--option A,B,...`` as a list (None: the command's default)."""
    if text is None:
        return None
    try:
        items = [convert(item.strip()) for item in text.split(",")]
    except ValueError:
        raise BadInput(f"{option} expects values separated by commas, got {text!r}") from None
    if not items or any(item == "" for item in items):
        raise BadInput(f"{option} expects values separated by commas, got {text!r}")
    return items


def atlas_system(args) -> System:
    """The system of ``atlas``: SYSTEM (with --set), the one system --system-file defines,
    or the system an --mjcf file describes (its truth is that system's ODE; a file the
    planar reader cannot describe has none)."""
    from . import errors as E
    from .mechanism import from_mjcf

    given = [args.system is not None, args.mjcf is not None]
    if sum(given) > 1:
        raise BadInput("atlas: give SYSTEM or --mjcf FILE, not both")
    if args.mjcf is not None:
        path = from_mjcf.mjcf_path(args.mjcf)  # a missing file is that, not a file without truth
        try:
            return from_mjcf.file_system(path)()
        except E.InputError as exc:
            raise BadInput(f"atlas: --mjcf {args.mjcf}: no analytic truth: the planar reader "
                           f"cannot describe the file ({exc})") from None
    if args.system is None:
        loaded = getattr(args, "loaded", [])
        if len(loaded) != 1:
            raise BadInput("atlas: give SYSTEM, --mjcf FILE, or a --system-file that defines "
                           f"one system ({len(loaded)} defined: name one)")
        args.system = loaded[0].name
    return make_system(args.system, args.set)


def cmd_atlas(args) -> int:
    """``atlas``: exit 0 when every loop has a recommended setting that its rerun verified,
    1 when a loop has none (no setting measured meets the tolerance) or its rerun missed."""
    from . import errors as E
    from .atlas import document, view

    E.output_dir("--out", args.out)
    system = atlas_system(args)
    system.check_variant(args.variant)
    integrators = parse_list("--integrators", args.integrators)
    timesteps = parse_list("--timesteps", args.timesteps, float)
    doc = document.document(
        system, variant=args.variant, timesteps=timesteps, tolerance=args.tolerance,
        horizon=args.horizon, states=args.states, seed=args.seed, progress=progress,
        **({} if integrators is None else
           {"integrators_": document.check_integrators(integrators)}))
    paths = view.write(doc, args.out)
    emit(doc, args.json, view.table(doc) + f"\nwritten to {', '.join(paths)}")
    return EXIT_OK if document.passed(doc) else EXIT_FAILED


def cmd_bench(args) -> int:
    from . import bench

    doc = bench.run(progress=progress, peers=args.peers)
    emit(doc, args.json, bench.table(doc))
    return EXIT_OK


def cmd_report(args) -> int:
    from . import errors as E
    from .report import write_report

    E.output_dir("--out", args.out)
    E.integer("--states", args.states, lo=1, hi=MAX_STATES)
    passed = write_report(args.out, states=args.states, log=progress)
    return EXIT_OK if passed else EXIT_FAILED


# ---------------------------------------------------------------------------
class PackageVersion(argparse.Action):
    """``--version``: the installed package's version, read from its metadata when asked
    (not at every start), then exit 0."""

    def __init__(self, option_strings, dest, **kwargs):
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS,
                         help="print morphval's version (the installed package's) and exit")

    def __call__(self, parser, namespace, values, option_string=None):
        from importlib import metadata

        try:
            version = metadata.version("morphval")
        except metadata.PackageNotFoundError:
            version = "(not installed: no package metadata)"
        print(f"morphval {version}")
        parser.exit()


def add_system_file(p) -> None:
    p.add_argument("--system-file", action="append", metavar="PATH.py",
                   help="load the systems (and laws) a Python file defines; repeatable")


def add_system_arguments(p, ic_help: str) -> None:
    """SYSTEM, --system-file, --set, --ic and --controller, shared by simulate and render."""
    p.add_argument("system")
    add_system_file(p)
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="a parameter value")
    p.add_argument("--ic", action="append", metavar="NAME=VALUE", help=ic_help)
    p.add_argument("--controller", metavar="NAME")


def add_mujoco_settings(p, timestep: bool = True) -> None:
    """--integrator and --timestep: MuJoCo's, for every run of the command (the settings
    ``morphval atlas`` recommends)."""
    from .sim import INTEGRATORS

    p.add_argument("--integrator", choices=INTEGRATORS, default=None,
                   help="MuJoCo's integrator (default: the model's own, RK4)")
    if timestep:
        p.add_argument("--timestep", type=float, default=None, metavar="DT",
                       help="MuJoCo's timestep [s] (default: the model's own, 1e-3; contact 1e-4)")


def add_transfer_parser(sub, common) -> None:
    """``morphval transfer``: the target's law carried to the original as it grows."""
    p = sub.add_parser("transfer", parents=[common],
                       help="a law of the target carried to the original at each size: "
                            "stabilized, distance, settling, peak input, large enough")
    p.add_argument("system", metavar="ORIGINAL")
    add_system_file(p)
    p.add_argument("--controller", metavar="LAW", default=None,
                   help="a law of the target (default: its own, else lqr; a --system-file "
                        "may register one)")
    p.add_argument("--family", help="growth family (arms: tip, uniform_rod)")
    p.add_argument("--values", metavar="V,V,...", help="growth values [m] (default: 3 decades)")
    p.add_argument("--corrected", action="store_true",
                   help="also the corrected law u_t + epsilon u1 (first order cancelled)")
    p.add_argument("--tolerance", type=float, default=1e-2,
                   help="the closed-loop distance 'large enough' keeps below")
    p.add_argument("--horizon", type=float, default=None, metavar="T",
                   help="closed-loop horizon, t/gamma (default: 10 of the target's slowest "
                        "time constants)")
    p.add_argument("--scheduler", metavar="ADDRESS|local", default=None,
                   help="run the values on a Dask cluster: a scheduler's address or 'local'")
    p.add_argument("--out", default="transfer", metavar="DIR")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_transfer)


def cmd_transfer(args) -> int:
    """Exit 0 when some sampled size is large enough (and a correction asked for did not
    fail), else 1: nothing large enough is a law that does not carry."""
    from . import errors as E
    from .studies import transfer

    check_names([args.system])
    values = parse_values(args.values)
    E.real("--tolerance", args.tolerance, lo=0, lo_open=True)
    E.output_dir("--out", args.out)
    doc = transfer.transfer(args.system, controller=args.controller, family=args.family,
                            values=values, corrected=args.corrected, tolerance=args.tolerance,
                            horizon=args.horizon, scheduler=args.scheduler, progress=progress)
    paths = transfer.write(doc, args.out)
    from .output import transfer_view

    emit(doc, args.json, transfer_view.table(doc) + f"\nwritten to {', '.join(paths)}")
    failed = doc["corrected"] is not None and doc["corrected"]["failure"]
    return EXIT_OK if doc["large_enough"] is not None and not failed else EXIT_FAILED


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="morphval", description="Physics validation of morphing mechanical systems (MuJoCo).")
    parser.add_argument("--version", action=PackageVersion)
    sub = parser.add_subparsers(dest="command", required=True)
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--quiet", action="store_true", help="no progress on stderr")

    p = sub.add_parser("model", parents=[common], help="write a system's MJCF model")
    p.add_argument("system")
    add_system_file(p)
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="a parameter value")
    p.add_argument("--variant", default="joint", help="joint (all) or contact (ball_beam, ball_arc)")
    p.add_argument("-o", "--output", metavar="FILE", help="write here instead of stdout")
    p.set_defaults(func=cmd_model)

    p = sub.add_parser("crosscheck", parents=[common], help="analytic equations against MuJoCo, and the morphs")
    p.add_argument("systems", nargs="*", metavar="SYSTEM")
    add_system_file(p)
    p.add_argument("--states", type=int, default=100, help="random states per parameter set")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--mjcf", metavar="FILE", help="an existing MJCF file: its planar derivation "
                   "(where the planar reader reads it) and our numeric tree against MuJoCo")
    p.add_argument("--stock", action="store_true",
                   help="every model file of dm_control's suite and Gymnasium's MuJoCo assets")
    p.add_argument("--sampled", action="store_true",
                   help="the held law (MuJoCo's) against the continuous one, per default law")
    p.add_argument("--engine", choices=("mujoco", "drake", "pinocchio"), default="mujoco",
                   help="drake, pinocchio: the same MJCF in Drake's MultibodyPlant or "
                        "Pinocchio's Model against MuJoCo and the equations; with --mjcf, the "
                        "engine's own parse of the file against MuJoCo (pip install -e "
                        "'.[drake]' or '.[pinocchio]'; skipped without it)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_crosscheck)

    p = sub.add_parser("derive", parents=[common],
                       help="equations, pi groups and the morph, derived from a description")
    p.add_argument("system", nargs="?", metavar="SYSTEM")
    add_system_file(p)
    p.add_argument("--mjcf", metavar="FILE", help="an existing planar MJCF, read into a description")
    p.add_argument("--grow", metavar="P", help="the growing length (default: the system's)")
    p.add_argument("--family", help="the system's growth family (default: its first)")
    p.add_argument("--rule", action="append", metavar="NAME=EXPR",
                   help="with --grow: how a parameter scales with P (others held)")
    p.add_argument("--repeating", metavar="L,M,G", help="repeating variables (length, mass, gravity)")
    p.add_argument("--latex", action="store_true", help="the equations as LaTeX")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_derive)

    p = sub.add_parser("simulate", parents=[common], help="roll a system out, in MuJoCo or as the analytic ODE")
    add_system_arguments(p, "an initial coordinate, or its rate with the suffix _dot")
    p.add_argument("--form", default="full", choices=("full", "dimensionless", "morphed"))
    p.add_argument("--engine", default="mujoco", choices=("mujoco", "analytic"))
    p.add_argument("--variant", default="joint", choices=("joint", "contact"))
    p.add_argument("--duration", type=float, default=5.0, help="in the form's time units")
    p.add_argument("--out", metavar="FILE", help="save the trajectory (.csv or .npz)")
    p.add_argument("--hold", type=float, metavar="DT",
                   help="analytic: evaluate the law every DT and hold it (MuJoCo's per-step hold)")
    p.add_argument("--stages", action="store_true",
                   help="mujoco: evaluate the law at every RK4 stage (mjcb_control), not once "
                        "per step: RK4 of the continuous law")
    add_mujoco_settings(p)
    p.add_argument("--every", type=int, default=1, metavar="N",
                   help="--json: keep every Nth sample (and the last)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("scenario", parents=[common], help="the thesis's simulations in MuJoCo, with verdicts")
    p.add_argument("names", nargs="*", metavar="NAME")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_scenario)

    p = sub.add_parser("study", parents=[common], help="how fast the original becomes its target as R or L1 grows")
    p.add_argument("system")
    add_system_file(p)
    p.add_argument("--family", help="growth family (arms: tip, uniform_rod)")
    p.add_argument("--values", metavar="V,V,...", help="growth values [m] (default: 3 decades)")
    p.add_argument("--out", default="study", metavar="DIR")
    p.add_argument("--tolerance", type=float, default=1e-2, help="for the large-enough value")
    p.add_argument("--workers", type=int, default=None,
                   help="processes (default: up to two, at most the CPUs)")
    p.add_argument("--controller", metavar="NAME", default=None,
                   help="the closed loop's law (default: the system's; lqr for any)")
    p.add_argument("--scheduler", metavar="ADDRESS|local", default=None,
                   help="run the points on a Dask cluster: a scheduler's address "
                        "(tcp://host:8786) or 'local' (pip install -e '.[dask]')")
    p.add_argument("--open-loop-only", action="store_true")
    add_mujoco_settings(p)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_study)

    p = sub.add_parser("lqr", parents=[common],
                       help="LQR morphing: the original's dimensionless LQR gains and MuJoCo "
                            "closed loop against the target's as R or L1 grows")
    p.add_argument("system")
    add_system_file(p)
    p.add_argument("--family", help="growth family (arms: tip, uniform_rod)")
    p.add_argument("--values", metavar="V,V,...", help="growth values [m] (default: 3 decades)")
    p.add_argument("--out", default=None, metavar="DIR",
                   help="also write DIR/lqr_<system>_<family>.json and .png")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_lqr)
    _add_learn_parser(sub, common)

    add_transfer_parser(sub, common)

    p = sub.add_parser("basin", parents=[common],
                       help="basins of attraction of the law as R or L1 grows, beside the target's")
    p.add_argument("system")
    add_system_file(p)
    p.add_argument("--values", metavar="V,V,...", help="growth values [m] (default: the system's 10)")
    p.add_argument("--grid", type=int, default=None, metavar="N",
                   help="N x N initial states (default: the system's, 30 for most)")
    p.add_argument("--controller", metavar="NAME", help="the law (default: the system's)")
    p.add_argument("--family", help="growth family (arms: tip, uniform_rod)")
    p.add_argument("--horizon", type=float, default=None, metavar="T",
                   help="closed-loop horizon, t/gamma (default: the system's, measured)")
    p.add_argument("--timestep", type=float, default=None, metavar="DT",
                   help="the models' timestep [s] (default: the system's, measured)")
    add_mujoco_settings(p, timestep=False)
    p.add_argument("--ranges", metavar="LO,HI,LO,HI",
                   help="the grid's box: position (rho) then angle, target's dimensionless units")
    p.add_argument("--scheduler", metavar="ADDRESS|local", default=None,
                   help="run the values on a Dask cluster: a scheduler's address or 'local'")
    p.add_argument("--no-mirror", action="store_true",
                   help="run every state, even where the closed loop is odd")
    p.add_argument("--out", default="basin", metavar="DIR")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_basin)

    p = sub.add_parser("render", parents=[common], help="a rollout to mp4, or a system beside its target")
    add_system_arguments(p, "initial coordinate or _dot rate (side by side: the target's "
                            "dimensionless coordinates)")
    p.add_argument("--duration", type=float, default=5.0,
                   help="seconds; dimensionless time with --side-by-side")
    p.add_argument("--side-by-side", action="store_true", help="the system beside its target")
    p.add_argument("--family", help="growth family for --side-by-side")
    p.add_argument("--variant", default="joint", choices=("joint", "contact"))
    p.add_argument("-o", "--output", required=True, metavar="FILE.mp4")
    add_mujoco_settings(p)
    p.set_defaults(func=cmd_render)

    p = sub.add_parser("atlas", parents=[common],
                       help="MuJoCo's integrators and timesteps against the analytic ODE: "
                            "error, energy drift, cost, order, and the setting to use")
    p.add_argument("system", nargs="?", metavar="SYSTEM")
    add_system_file(p)
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="a parameter value")
    p.add_argument("--mjcf", metavar="FILE",
                   help="a planar MJCF file: its truth is the ODE of the system it describes")
    p.add_argument("--integrators", metavar="LIST",
                   help="comma-separated, of Euler, implicitfast, implicit, RK4 (default: all)")
    p.add_argument("--timesteps", metavar="LIST",
                   help="comma-separated [s] (default: 4 per decade, from a decade below the "
                        "model's own to 1.5 above)")
    p.add_argument("--tolerance", type=float, default=1e-6,
                   help="the error the recommended setting must keep below (natural units)")
    p.add_argument("--horizon", type=float, default=1.0, metavar="T", help="seconds")
    p.add_argument("--variant", default="joint", choices=("joint", "contact"))
    p.add_argument("--states", type=int, default=4, help="seeded states per loop")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="atlas", metavar="DIR")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_atlas)

    _add_synthesize_parser(sub, common)

    p = sub.add_parser("bench", parents=[common], help="speed, as ratios measured in one run")
    add_system_file(p)
    p.add_argument("--json", action="store_true")
    p.add_argument("--peers", action="store_true",
                   help="also time python-control, scipy, dm_control and Drake on the "
                        "cart-pole task (~1 min; each an optional extra, skipped if absent)")
    p.set_defaults(func=cmd_bench)

    p = sub.add_parser("errata", parents=[common], help="printed thesis equations that do not hold")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_errata)

    p = sub.add_parser("report", parents=[common], help="the main job: every check, with a summary and figures")
    p.add_argument("--out", default="report", metavar="DIR")
    p.add_argument("--states", type=int, default=100)
    p.set_defaults(func=cmd_report)
    return parser


def main(argv=None) -> int:
    """Parse (the standard library only: ``--help``, ``--version`` and a usage error load
    none of the package), then run the command, which imports what it needs. A Ctrl-C
    is an interrupt wherever it lands (``ctrl_c_seen``)."""
    with ctrl_c_seen() as seen:
        try:
            code = run(build_parser().parse_args(argv))
        except SystemExit as exc:  # argparse: --help, --version, its usage errors (bad input)
            return EXIT_BAD_INPUT if exc.code else EXIT_OK
        except BadInput as exc:
            return bad_input(exc)
        except KeyboardInterrupt:
            return interrupted()
        except BrokenPipeError as exc:
            return closed_pipe(exc)
        except Exception as exc:  # noqa: BLE001 - the boundary: bad input, else a bug, said as one
            from .errors import InputError

            if seen or caused_by_ctrl_c(exc):
                return interrupted()
            return bad_input(exc) if isinstance(exc, InputError) else internal_error(exc)
        return interrupted() if seen else code


def interrupted() -> int:
    print("morphval: interrupted", file=sys.stderr)
    return EXIT_INTERRUPTED


@contextlib.contextmanager
def ctrl_c_seen():
    """A list that is non-empty once SIGINT has arrived while the block ran (in the main
    thread; Python's own handler otherwise). A Ctrl-C raises ``KeyboardInterrupt`` as
    usual, but one that lands in a C extension's import comes out as ``ImportError:
    initialization failed`` (pybind11, MuJoCo's bindings), or in a ctypes call as an
    ``ArgumentError``, and a library that tries an optional import goes on without it:
    the run then ends as if no key had been pressed. The list says it was."""
    import threading

    seen = []
    if threading.current_thread() is not threading.main_thread():
        yield seen
        return

    def note(signum, frame):
        seen.append(signum)
        signal.default_int_handler(signum, frame)
    previous = signal.signal(signal.SIGINT, note)
    try:
        yield seen
    finally:
        signal.signal(signal.SIGINT, previous)


def caused_by_ctrl_c(exc: BaseException) -> bool:
    """Whether ``exc`` was raised by a ``KeyboardInterrupt`` (its causes and contexts)."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False


def run(args) -> int:
    """The parsed command, with the registry's described systems provided
    (``morphval.mechanism``), the files of ``--system-file`` loaded and each
    ``AccuracyWarning`` shown as one line."""
    from . import errors as E
    from . import mechanism  # noqa: F401 - provides the described systems to systems.SYSTEMS
    from . import progress as P

    P.set_quiet(args.quiet)
    with warnings.catch_warnings():
        warnings.simplefilter("always", E.AccuracyWarning)
        warnings.showwarning = _one_line_warning
        args.loaded = load_system_files(getattr(args, "system_file", None))
        code = args.func(args)
        sys.stdout.flush()  # a reader that has gone shows here, not at exit
        return code


def bad_input(exc: Exception) -> int:
    print(f"morphval: error: {exc}", file=sys.stderr)
    return EXIT_BAD_INPUT


def internal_error(exc: BaseException) -> int:
    print(f"morphval: internal error (a bug in morphval, please report it): "
          f"{type(exc).__name__}: {exc}", file=sys.stderr)
    return EXIT_FAILED


def closed_pipe(exc: BrokenPipeError) -> int:
    """stdout's reader has gone (``morphval ... | head``): normal use, so nothing is
    printed, and what is still buffered goes to os.devnull (Python's documented cure:
    its flush at exit would fail again). A broken pipe of anything else is a bug."""
    if not stdout_reader_gone():
        return internal_error(exc)
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())
    os.close(devnull)
    return EXIT_CLOSED_PIPE


def stdout_reader_gone() -> bool:
    """Whether stdout is a pipe whose read end is closed (poll reports an error on its
    write end); False for a stdout that is no file (a test's capture)."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):
        return False
    poller = select.poll()
    poller.register(fd, select.POLLOUT)
    return any(events & select.POLLERR for _, events in poller.poll(0))


def _one_line_warning(message, category, filename, lineno, file=None, line=None):
    print(f"morphval: warning: {message}", file=sys.stderr)


if __name__ == "__main__":
    sys.exit(main())
