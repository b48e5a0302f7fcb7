"""docs/contracts.md against the code, both ways (python-control's ``docstrings_test``
habit): every command-line option of ``morphval.cli.build_parser()`` is in the page's
synopsis of its command, every option the page (or the README) names exists, and every
JSON key the page documents is produced by the code.

The page is parsed, not copied: section 4.2's table gives each command's synopsis (its
first cell), section 4.3 each document's keys (the ``{"key", ...}`` skeleton after its
title and the first cell of its table, ``.x`` continuing the previous key's prefix).
A key is checked on a real document where one is cheap to make (``DOCUMENTS``), and
otherwise as a string the package's source contains. When an option or a key is added,
add it to the page; the test names what is missing where.
"""
import argparse
import ast
import contextlib
import io
import json
import pathlib
import re

import pytest

from morphval.cli import build_parser, main

ROOT = pathlib.Path(__file__).resolve().parent.parent
PAGE = (ROOT / "docs" / "contracts.md").read_text()
#: options documented once for every command in section 4.1, not in each synopsis
EVERY_COMMAND = {"--quiet"}
#: documents cheap to make (about a second each): their documented keys are checked on
#: the document itself, each key path present
DOCUMENTS = {
    "errata": ["errata"],
    "simulate": ["simulate", "cart_pole", "--controller", "lqr", "--duration", "0.05"],
    "crosscheck": ["crosscheck", "rotary_pendulum", "--states", "1"],
}
OPTION = re.compile(r"(?<![\w-])(--?[a-z][a-z-]*)")


def section(title):
    """The text of the page's section ``### title`` up to the next heading."""
    start = PAGE.index(f"### {title}")
    end = PAGE.find("\n#", start + 1)
    return PAGE[start:end]


# ---- options ------------------------------------------------------------------------
def subcommands():
    """{command: its argparse parser}."""
    (sub,) = [a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction)]
    return dict(sub.choices)


def options(parser):
    """The parser's optional arguments but help: [(option strings, choices)]."""
    return [(a.option_strings, a.choices) for a in parser._actions
            if a.option_strings and not isinstance(a, argparse._HelpAction)]


def synopses():
    """{command: the first cells of its rows in section 4.2, joined}."""
    out = {}
    for cell in re.findall(r"^\| `morphval ([^|]*(?:\\\|[^|]*)*)` \|", section("4.2 Commands"),
                           re.MULTILINE):
        command = cell.split()[0]
        out[command] = out.get(command, "") + " " + cell.replace("\\|", "|")
    return out


def test_every_command_has_a_synopsis_and_no_other():
    assert sorted(synopses()) == sorted(subcommands())


def test_every_top_level_option_is_documented():
    documented = set(OPTION.findall(section("4.1 Rules for every command")))
    for strings, _ in options(build_parser()):
        assert set(strings) & documented, f"{strings}: not in section 4.1"


@pytest.mark.parametrize("command", sorted(subcommands()))
def test_every_option_is_in_its_synopsis(command):
    text = synopses()[command]
    written = set(OPTION.findall(text))
    for strings, choices in options(subcommands()[command]):
        if set(strings) & EVERY_COMMAND:
            assert set(strings) & set(OPTION.findall(section("4.1 Rules for every command")))
            continue
        assert set(strings) & written, f"{command} {strings}: not in its synopsis"
        for choice in choices or ():
            assert re.search(rf"\b{choice}\b", text), f"{command} {strings}: choice {choice!r}"


@pytest.mark.parametrize("page, least", [("docs/contracts.md", 50), ("README.md", 30)])
def test_every_option_a_page_names_exists(page, least):
    """Every ``morphval CMD ... --opt`` or ``CMD --opt`` in backticks, anywhere on the page."""
    parsers = subcommands()
    named = 0
    for command, rest in re.findall(r"`(?:morphval )?([a-z]+)((?: [^`]*)?)`",
                                    (ROOT / page).read_text()):
        if command not in parsers:
            continue
        known = {s for strings, _ in options(parsers[command]) for s in strings}
        own = rest.replace("\\|", "\0").split(" | ")[0]   # not what a shell pipe runs next
        for option in OPTION.findall(own.replace("\0", "|")):
            named += 1
            assert option in known, f"{page} names `{command} {option}`: no such option"
    assert named >= least  # the parse found them (measured: 92 and 35)


# ---- JSON keys ----------------------------------------------------------------------
def documents():
    """{document title: [documented key paths]} from section 4.3; ``[]`` marks a list's
    elements, ``<...>`` a placeholder (a system's name)."""
    text = section("4.3 JSON documents")
    parts = re.split(r"^\*\*`([^`]+)`\*\*", text, flags=re.MULTILINE)
    return {title: skeleton_keys(body) + table_keys(body)
            for title, body in zip(parts[1::2], parts[2::2])}


def skeleton_keys(body):
    """Top-level names of the ``{"key": [...], "key2"}`` skeleton, and the nested names
    prefixed by their parents (``sampled_data[].points[].hold``)."""
    match = re.match(r"[^`]*`(\{.*?\})`", body, re.DOTALL)
    if not match:
        return []
    keys, stack, last = [], [], None
    for name, bracket in re.findall(r'"(\w+)"|([\[\]])', match.group(1)):
        if name:
            last = ".".join(stack + [name])
            keys.append(last)
        elif bracket == "[":
            stack.append(f"{last.rsplit('.', 1)[-1]}[]")
        elif stack:
            stack.pop()
    return keys


def table_keys(body):
    """The keys of the table's first cells; in a meaning cell, the element keys of a
    ``[{"a", "b"}]`` and the siblings named after "also" or "(with"."""
    prefix = "scenarios[]." if re.match(r"[^\n]*`\{\"(\w+)\": \[\.\.\.\]\}`, each with", body) else ""
    keys = []
    for cell, meaning in re.findall(r"^\| ([^|]*(?:\\\|[^|]*)*) \| (.*) \|$", body, re.MULTILINE):
        if cell.strip() in ("key", "---"):
            continue
        row = []
        for key in re.findall(r"`([^`]+)`", cell):
            if key.startswith(".") and row:
                key = row[-1].rsplit(".", 1)[0] + key
            row.append(key)
        for inner in re.findall(r'`\[\{([^`]*)\}\]`', meaning):
            row += [f"{row[-1]}[].{name}" for name in re.findall(r'"(\w+)"', inner)]
        siblings = row[-1].rsplit(".", 1)[0] + "." if "." in row[-1] else ""
        for listed in re.findall(r"\balso (.*)$|\(with ([^)]*)\)", meaning):
            row += [siblings + name for name in re.findall(r"`(\w+)`", "".join(listed))]
        keys += [prefix + key for key in row]
    return keys


def source_strings():
    """Every string constant of the package's source (the documents' keys among them)."""
    found = set()
    for path in (ROOT / "morphval").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Constant) and isinstance(node.value, str):
                found.add(node.value)
    return found


def names(path):
    """The key names of a documented path, placeholders left out."""
    return [n for n in re.split(r"\.|\[\]", path) if n and not n.startswith("<")]


def test_the_page_documents_every_document():
    titles = documents()
    assert {"crosscheck", "derive", "simulate", "study", "lqr", "basin", "bench"} <= set(titles)
    assert all(titles.values()), [t for t, keys in titles.items() if not keys]


def test_every_documented_key_is_in_the_source():
    strings = source_strings()
    missing = [f"{title}: {path}" for title, paths in documents().items()
               for path in paths for name in names(path) if name not in strings]
    assert not missing, missing


def document(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv + ["--json"])
    assert code == 0, err.getvalue()
    return json.loads(out.getvalue())


def present(doc, path):
    """Whether ``path`` (``a.b``, ``a[].b``) exists in ``doc`` (in every element of a list)."""
    head, _, rest = path.partition(".")
    is_list = head.endswith("[]")
    head = head.removesuffix("[]")
    if not isinstance(doc, dict) or head not in doc:
        return False
    value = doc[head]
    if is_list:
        return bool(value) and all(present(v, rest) if rest else True for v in value)
    return present(value, rest) if rest else True


@pytest.mark.parametrize("title", sorted(DOCUMENTS))
def test_every_documented_key_is_in_the_document(title):
    doc = document(DOCUMENTS[title])
    paths = documents()[title]
    missing = [p for p in paths if not present(doc, p)]
    assert not missing, missing
    top = {names(p)[0] for p in paths}
    assert set(doc) <= top, f"{title}: undocumented keys {sorted(set(doc) - top)}"
