"""The README is what a user reads first and the docs hold the studies: the README's code blocks
run as shown and print what they say, every ``oi`` command shown parses with the real parser,
and every figure quoted from a results file is that file's (``oi.experiments.report``).

``OI_UPDATE_DOCS=1 python -m pytest tests/test_docs.py`` rewrites the generated regions instead of
failing on them (after a results file or a command's options changed; read the diff).
"""

from __future__ import annotations

import argparse
import difflib
import json
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from oi.cli.main import build_parser
from oi.experiments.report import REGION, regions, render

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
PAGES = [README, *sorted((ROOT / "docs").rglob("*.md"))]
UPDATE = os.environ.get("OI_UPDATE_DOCS") == "1"
FENCE = re.compile(r"^```(?P<lang>\w*)\n(?P<code>.*?)^```", re.MULTILINE | re.DOTALL)


def _name(path: Path) -> str:
    return str(path.relative_to(ROOT))


def _subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


def _command(words: list[str]) -> argparse.ArgumentParser:
    """The parser of ``oi WORDS...`` (as many words as name sub-commands)."""
    parser = build_parser()
    for word in words:
        subs = _subparsers(parser)
        if word not in subs:
            break
        parser = subs[word]
    return parser


def _flags(parser: argparse.ArgumentParser) -> list[str]:
    return [max(a.option_strings, key=len) for a in parser._actions
            if a.option_strings and not isinstance(a, argparse._HelpAction)]


def _option_strings(parser: argparse.ArgumentParser) -> set[str]:
    return {s for a in parser._actions for s in a.option_strings}


def reproduce_commands() -> dict[str, tuple[str, list[str]]]:
    """``{name: (help, [--flag, ...])}`` of every ``oi reproduce`` command, as the parser has them."""
    group = next(a for a in _subparsers(build_parser())["reproduce"]._actions
                 if isinstance(a, argparse._SubParsersAction))
    helps = {a.dest: a.help or "" for a in group._choices_actions}
    return {name: (helps[name], _flags(sub)) for name, sub in group.choices.items()}


# ---------------------------------------------------------------------------------- generated figures
@pytest.mark.parametrize("path", PAGES, ids=_name)
def test_every_generated_region_is_what_its_results_file_gives(path: Path) -> None:
    text = path.read_text()
    rendered = render(text, path.parent, reproduce_commands())
    if rendered != text and UPDATE:
        path.write_text(rendered)
        return
    diff = "".join(difflib.unified_diff(text.splitlines(True), rendered.splitlines(True),
                                        "as written", "from the results files", n=1))
    assert rendered == text, f"{_name(path)} is not what its results files give " \
                             f"(OI_UPDATE_DOCS=1 rewrites it):\n{diff}"


def test_the_readme_results_come_from_the_results_files() -> None:
    """The README's results summary quotes Table I, Fig. 4, Fig. 6 and the explorer table through
    regions, each with a results file in the repository, and the options of every reproduce
    command through the parser's table."""
    found = {name: files for name, files, _ in regions(README.read_text())}
    assert {"table1", "fig4", "fig4-ahead", "fig6-gap", "explorer-brief",
            "reproduce-options"} <= set(found)
    for name, files in found.items():
        for f in files:
            assert (ROOT / f).is_file(), f"README region {name!r} names {f}, which is not in the repository"


#: Numbers the README's results section may state outside a generated region: the commands'
#: sizes and seeds, the paper's own figures, and dates of runs named with their command.
RESULTS_SECTION_NUMBERS = {
    "0", "1", "2", "3", "4", "5", "6", "16", "20", "50", "95", "100", "1000",  # sizes, seeds, A2C, Fig.
    "143", "14", "200", "2018",                                          # the paper's figures
    "2026", "12", "15",                                                  # the date of a run
}


def test_the_readme_results_section_quotes_no_figure_outside_a_region() -> None:
    text = README.read_text()
    section = text[text.index("## Results"):text.index("## Commands")]
    prose = REGION.sub("", section)
    prose = re.sub(r"`[^`]*`|\]\([^)]*\)|!\[[^\]]*\]", " ", prose)  # code, link targets, alt texts
    numbers = set(re.findall(r"\d+(?:[.,]\d+)*", prose))
    assert numbers <= RESULTS_SECTION_NUMBERS, (
        f"the README's results section states {sorted(numbers - RESULTS_SECTION_NUMBERS)} outside a "
        "generated region: quote figures through a region of its results file")


def test_the_option_critic_page_quotes_its_results_files() -> None:
    """docs/option_critic.md's table has columns no results file holds (t=100, t=500); its t=0,
    t=999, n<50 and n<20 cells are compared with the files here."""
    text = (ROOT / "docs" / "option_critic.md").read_text()
    files = {"`option_critic_code`": "table1_option_critic_code.json",
             "`fourrooms` (our default)": "table1.json"}
    for label, name in files.items():
        row = next(line for line in text.splitlines() if line.startswith(f"| {label}"))
        cells = [c.strip() for c in row.strip("|").split("|")]
        oc = json.loads((ROOT / "docs" / "results" / name).read_text())["methods"]["oc"]

        def shown(value: dict) -> str:
            if "mean" in value:
                return f"{value['mean']:.2f} [{value['ci95_low']:.2f}, {value['ci95_high']:.2f}]"
            return f"{value['episode']} [{value['ci95_low']}, {value['ci95_high']}]"

        assert [cells[1], cells[4], cells[5], cells[6]] == [
            shown(oc["t0"]), shown(oc["t1000"]), shown(oc["n_below_50"]), shown(oc["n_below_20"])], label


# ---------------------------------------------------------------------------------- code blocks
def _blocks(text: str, *langs: str) -> list[str]:
    return [m["code"] for m in FENCE.finditer(text) if m["lang"] in langs]


PYTHON_BLOCKS = _blocks(README.read_text(), "python")
PRINTS = re.compile(r"#\s*prints\s(?P<out>.*)$")


def _expected_output(code: str) -> list[str]:
    expected = []
    for number, line in enumerate(code.splitlines(), 1):
        if re.match(r"\s*print\(", line):
            said = PRINTS.search(line)
            assert said, f"line {number} prints without saying what (`# prints ...`): {line.strip()}"
            expected.append(said["out"].rstrip())
    return expected


def test_the_readme_has_its_three_examples() -> None:
    assert len(PYTHON_BLOCKS) == 3
    assert all(_expected_output(code) for code in PYTHON_BLOCKS)


@pytest.mark.parametrize("index", range(len(PYTHON_BLOCKS)), ids=lambda i: f"block{i + 1}")
def test_each_readme_python_block_runs_as_shown_and_prints_what_it_says(index: int, tmp_path: Path) -> None:
    """In a fresh folder, with ``tests/`` on the path (the deep example's module lives there)."""
    code = PYTHON_BLOCKS[index]
    expected = _expected_output(code)
    env = {**os.environ, "OMP_NUM_THREADS": "1",
           "PYTHONPATH": os.pathsep.join(p for p in (str(ROOT / "tests"), os.environ.get("PYTHONPATH")) if p)}
    (tmp_path / "example.py").write_text(code)
    done = subprocess.run([sys.executable, "example.py"], cwd=tmp_path, env=env, capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    assert done.stdout.splitlines() == expected


# ---------------------------------------------------------------------------------- commands shown
def _oi_command_lines(text: str) -> list[list[str]]:
    """Every ``oi ...`` command of the ```bash blocks, as argument lists (comments dropped)."""
    found = []
    for code in _blocks(text, "bash"):
        for line in code.splitlines():
            for part in line.split("&&"):
                words = shlex.split(part, comments=True)
                if words and words[0] == "oi":
                    found.append(words[1:])
    return found


SHOWN = [(path, words) for path in PAGES for words in _oi_command_lines(path.read_text())]


def test_the_readme_shows_its_commands() -> None:
    assert ["reproduce", "fourrooms"] in [w for p, w in SHOWN if p == README]


@pytest.mark.parametrize(("path", "words"), SHOWN, ids=[f"{_name(p)}: oi {' '.join(w)}" for p, w in SHOWN])
def test_every_command_shown_parses(path: Path, words: list[str]) -> None:
    try:
        args = build_parser().parse_args(words)
    except SystemExit as stop:
        pytest.fail(f"{_name(path)} shows `oi {' '.join(words)}`, which does not parse (exit {stop.code})")
    assert callable(args.func)


def _synopses(text: str) -> list[str]:
    """The ``oi ...`` synopses of plain ``` blocks (optional parts in brackets), continuation
    lines joined."""
    found: list[str] = []
    for code in _blocks(text, ""):
        for line in code.splitlines():
            if line.startswith("oi "):
                found.append(line)
            elif line.startswith(" ") and found and line.strip().startswith("["):
                found[-1] += " " + line.strip()
    return [line.split("  #")[0] for line in found]


SYNOPSES = [(path, line) for path in PAGES for line in _synopses(path.read_text())]


@pytest.mark.parametrize(("path", "line"), SYNOPSES, ids=[f"{_name(p)}: {line[:60]}" for p, line in SYNOPSES])
def test_every_synopsis_shown_parses_and_has_the_options_it_names(path: Path, line: str) -> None:
    words = shlex.split(_synopsis(line))[1:]
    try:
        build_parser().parse_args(words)
    except SystemExit:
        pytest.fail(f"{_name(path)} shows `{line}`, whose `oi {' '.join(words)}` does not parse")
    named = set(re.findall(r"(?<![\w-])--[a-z][a-z-]*", line))
    missing = named - _option_strings(_command(words))
    assert not missing, f"{_name(path)}: `oi {' '.join(words[:2])}` has no {sorted(missing)}"


def _table_rows(text: str, heading: str) -> list[list[str]]:
    section = text[text.index(heading):]
    section = section[:section.find("\n## ", 1)]
    return [[c.strip() for c in re.split(r"(?<!\\)\|", line.strip())[1:-1]]
            for line in section.splitlines() if line.startswith("| `")]


COMMAND_ROWS = _table_rows(README.read_text(), "## Commands")


def _synopsis(cell: str) -> str:
    """The command of a table cell without its optional parts: ``oi x [--a B] --c {d,e}`` ->
    ``oi x --c d``."""
    text = cell.strip("`").replace("\\|", "|")
    text = re.sub(r"\[[^\]]*\]", " ", text)
    text = re.sub(r"\{([^,}]*)[^}]*\}", r"\1", text)
    return " ".join(text.split())


def test_the_commands_table_lists_every_command() -> None:
    listed = {tuple(_synopsis(row[0]).split()[1:3]) for row in COMMAND_ROWS}
    top = _subparsers(build_parser())
    for verb, parser in top.items():
        subs = _subparsers(parser)
        for name in subs or [None]:
            key = (verb, name) if name else (verb,)
            assert any(entry[:len(key)] == key for entry in listed), \
                f"`oi {' '.join(key)}` is not in the commands table"


@pytest.mark.parametrize("row", COMMAND_ROWS, ids=[r[0] for r in COMMAND_ROWS])
def test_every_command_of_the_table_parses_and_has_the_options_it_names(row: list[str]) -> None:
    words = shlex.split(_synopsis(row[0]))[1:]
    try:
        build_parser().parse_args(words)
    except SystemExit:
        pytest.fail(f"`oi {' '.join(words)}` does not parse")
    known = _option_strings(_command(words))
    named = set(re.findall(r"(?<![\w-])--[a-z][a-z-]*", " ".join(row)))
    assert named <= known, f"`oi {' '.join(words[:2])}` has no {sorted(named - known)}"


#: Commands of the README cheap enough to run here as shown (seconds), with what they print
#: (`oi explore` compiles the exploration kernels first: a minute on a loaded machine).
CHEAP = {
    ("generate-map", "--rooms", "6", "--seed", "3", "--out", "house.json"): "house.json",
}


@pytest.mark.parametrize("words", list(CHEAP), ids=" ".join)
def test_the_cheap_commands_of_the_table_run(words: tuple[str, ...], tmp_path: Path) -> None:
    assert f"`oi {' '.join(words)}`" in README.read_text()
    done = subprocess.run([sys.executable, "-m", "oi.cli.main", *words], cwd=tmp_path, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert CHEAP[words] in done.stdout + done.stderr
