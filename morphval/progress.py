"""Progress on long work: tqdm bars on stderr, quiet when stderr is not a terminal
or when asked (the command line's ``--quiet``, or ``MORPHVAL_QUIET=1``). tqdm loads with
the first bar or note, not with this module (a command that shows none never pays it)."""
from __future__ import annotations

import os
import shutil
import sys

_QUIET = False


def set_quiet(quiet: bool) -> None:
    global _QUIET
    _QUIET = bool(quiet)


def enabled() -> bool:
    return not (_QUIET or os.environ.get("MORPHVAL_QUIET") == "1" or not sys.stderr.isatty())


def bar(total=None, desc: str = "", unit: str = "it", **kwargs):
    """A tqdm bar on stderr (disabled where progress is quiet)."""
    from tqdm import tqdm

    kwargs.setdefault("disable", not enabled())
    width = shutil.get_terminal_size((80, 20)).columns or 80  # a pty may report 0 columns
    return tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, leave=False, ncols=width,
                **kwargs)


def note(message: str) -> None:
    """One line of progress text on stderr (above any bar), unless quiet."""
    if enabled():
        from tqdm import tqdm

        tqdm.write(message, file=sys.stderr)
