"""The figures the README and the docs quote, generated from the results files that the
``oi reproduce`` commands write (``docs/results/*.json``).

A Markdown file marks each generated part as a region::

    <!-- results: NAME FILE [FILE ...] -->generated text<!-- end results -->

``NAME`` is a generator of :data:`GENERATORS` (or ``reproduce-options``, the options of every ``oi
reproduce`` command as the parser has them), the files are results files, relative to the Markdown
file's folder. A region is a block (tables, its text on lines of its own) or inline (a figure
inside a sentence). :func:`render` recomputes every region of a text; ``tests/test_docs.py``
asserts that the README and the docs pages are their own render, so a figure that is quoted cannot
drift from the file it comes from, and ``OI_UPDATE_DOCS=1 python -m pytest tests/test_docs.py``
rewrites them after a results file changed.
"""

from __future__ import annotations

import itertools
import json
import re
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from oi.errors import ConfigError
from oi.experiments.stats import mean_band

__all__ = ["GENERATORS", "REGION", "ReportError", "regions", "render", "reproduce_options"]

#: A generated region: its generator, its files and its current text.
REGION = re.compile(r"<!-- results: (?P<name>[\w-]+)(?P<files>(?: [^ >]+)*) -->(?P<body>.*?)"
                    r"<!-- end results -->", re.DOTALL)

#: A generator: the loaded results files in, the region's text out.
Generator = Callable[[Sequence[Any]], str]


class ReportError(ConfigError):
    """A region names an unknown generator, a missing file, or a file without the expected
    fields."""


# ---------------------------------------------------------------------------------- formatting
def _ci(low: float, high: float, digits: int = 2) -> str:
    return f"[{low:.{digits}f}, {high:.{digits}f}]"


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def _one(docs: Sequence[Any], name: str) -> Any:
    if len(docs) != 1:
        raise ReportError(f"generator {name!r} takes one results file, got {len(docs)}")
    return docs[0]


# ---------------------------------------------------------------------------------- Table I
#: Table I's rows, in the paper's order.
TABLE1_ORDER = ("ac", "oc", "oi", "noint")


def _crossing(value: dict[str, Any] | None) -> str:
    if value is None or value.get("episode") in (None, "-"):  # starts below: no crossing
        return "-"
    return f"{value['episode']} [{value['ci95_low']}, {value['ci95_high']}]"


def _table1(doc: dict[str, Any], paper: bool) -> str:
    methods = doc["methods"]
    header = ["method", "t=0", "t=last", "n<50", "n<20"]
    if paper:
        header.append("paper: t=0, t=1000, n<50, n<20")
    rows = []
    for key in sorted(methods, key=lambda m: (*TABLE1_ORDER, m).index(m)):
        row = methods[key]
        cells = [row["label"],
                 f"{row['t0']['mean']:.2f} {_ci(row['t0']['ci95_low'], row['t0']['ci95_high'])}",
                 f"{row['t1000']['mean']:.2f} "
                 f"{_ci(row['t1000']['ci95_low'], row['t1000']['ci95_high'])}",
                 _crossing(row["n_below_50"]), _crossing(row["n_below_20"])]
        if paper:
            p = doc["paper"][key]
            cells.append(", ".join("-" if p[k] is None else f"{p[k]}"
                                   for k in ("t0", "t1000", "n_below_50", "n_below_20")))
        rows.append(cells)
    return _table(header, rows)


def table1(docs: Sequence[Any]) -> str:
    """Table I (``table1.json``): t=0, t=last, n<50, n<20 with their intervals, and the paper's."""
    return _table1(_one(docs, "table1"), paper=True)


def table1_ours(docs: Sequence[Any]) -> str:
    """Table I without the paper's columns (for another slip model or preset)."""
    return _table1(_one(docs, "table1-ours"), paper=False)


def table1_cell(method: str, column: str) -> Generator:
    """One figure of Table I, inline: ``column`` is ``t0``, ``t1000`` (means), ``n_below_50``,
    ``n_below_20`` (episodes) or ``all`` (the mean over all episodes and runs)."""
    def generate(docs: Sequence[Any]) -> str:
        row = _one(docs, "table1 cell")["methods"][method]
        if column == "all":
            return f"{row['mean_length_all_episodes']:.2f}"
        value = row[column]
        return f"{value['mean']:.2f}" if "mean" in value else str(value["episode"])
    return generate


# ---------------------------------------------------------------------------------- Fig. 4
def fig4(docs: Sequence[Any]) -> str:
    """Fig. 4 (``fig4.json``): episode length, option duration and interrupted share, last fifth."""
    doc = _one(docs, "fig4")
    tail = max(1, doc["episodes"] // 5)
    labels = {"oi": "with interruption", "noint": "without interruption"}
    rows = [[labels.get(key, row["label"]), f"{row['episode_length_last_fifth']:.2f}",
             f"{row['option_duration_last_fifth']:.2f}",
             f"{100 * row['option_endings']['interrupted']:.1f}%"]
            for key, row in sorted(doc["methods"].items(), key=lambda kv: kv[0] != "oi")]
    return _table([f"last {tail} episodes", "episode length", "option duration",
                   "options interrupted"], rows)


def fig4_ahead(docs: Sequence[Any]) -> str:
    """The episode from which interruption gives shorter episodes, inline."""
    ahead = _one(docs, "fig4-ahead")["interruption_ahead_from_episode"]
    return "never" if ahead is None else str(ahead)


def blocked_analysis(docs: Sequence[Any]) -> str:
    """Wait for the blocked hallway or go round (``fig4.json``'s ``wait_or_detour``): expected
    steps to the goal from the room, exact, and the learned greedy choice."""
    doc = _one(docs, "blocked-analysis")
    rows = []
    for row in doc["wait_or_detour"]:
        learned = "-"
        if "learned_cells_toward_blocked" in row:
            learned = f"{row['learned_cells_toward_blocked']}, {row['learned_cells_agreeing']}"
        rows.append([str(tuple(row["blocked_hallway"])).replace(" ", ""),
                     str(tuple(row["other_hallway"])).replace(" ", ""),
                     f"{row['expected_steps_toward_blocked']:.2f}",
                     f"{row['expected_steps_detour']:.2f}",
                     f"{row['cells_where_waiting_is_shorter']} of {row['room_cells']} cells",
                     learned])
    return _table(["blocked", "room's other hallway", "wait", "go round", "waiting shorter in",
                   "learned greedy: cells waiting, agreeing"], rows)


# ---------------------------------------------------------------------------------- schedule
def _window_start(label: str) -> int:
    return int(label.split()[-1].split("-")[0])


def _variant_order(name: str) -> tuple[int, str]:
    return (0 if name.startswith("interruption") else 2 if name.startswith("no ") else 1, name)


def schedule(docs: Sequence[Any]) -> str:
    """The interruption schedule (``schedule.json``): mean episode length per window."""
    doc = _one(docs, "schedule")
    table = doc["mean_episode_length"]
    windows = sorted({w for row in table.values() for w in row}, key=_window_start)
    rows = [[name, *(f"{table[name][w]['mean']:.1f}" if w in table[name] else "-" for w in windows)]
            for name in sorted(table, key=_variant_order)]
    return _table(["mean episode length", *windows], rows)


# ---------------------------------------------------------------------------------- Fig. 6
def fig6_gap(docs: Sequence[Any]) -> str:
    """Fig. 6's largest gap AC − OI (``fig6.json``), inline, as ``oi reproduce exploration``
    prints it."""
    gap = _one(docs, "fig6-gap")["largest_gap"]
    return f"{gap['steps']:.1f} steps at episode {gap['episode']}"


def _fig6_windows(episodes: int) -> list[tuple[int, int]]:
    edges = [0, *(e for e in (5, 10) if e < episodes), *range(20, episodes, 10), episodes]
    return list(itertools.pairwise(edges))


def fig6_windows(docs: Sequence[Any]) -> str:
    """Fig. 6's curves (``fig6.json``): mean episode length of OI and AC per window of episodes."""
    doc = _one(docs, "fig6-windows")
    oi, ac = doc["curves"]["oi"], doc["curves"]["ac"]
    rows = []
    for start, end in _fig6_windows(len(oi)):
        label = f"{start + 1}" if end == start + 1 else f"{start + 1}-{end}"
        rows.append([label, f"{sum(oi[start:end]) / (end - start):.0f}",
                     f"{sum(ac[start:end]) / (end - start):.0f}"])
    return _table(["episodes", "OI mean length", "AC mean length"], rows)


def fig6_bands(docs: Sequence[Any]) -> str:
    """Fig. 6 over several runs (``fig6.json`` with ``run_curves``): per window of episodes, each
    agent's mean over runs of the runs' window means with a 95% Student-t interval over runs
    (:func:`oi.experiments.stats.mean_band`), then the largest gap with its Welch interval."""
    doc = _one(docs, "fig6-bands")
    runs = doc.get("run_curves")
    if not runs or min(len(runs[name]) for name in ("oi", "ac")) < 2:
        raise ReportError("fig6-bands needs fig6.json of at least 2 runs per agent (--runs 2 or more)")
    stacks = {name: np.asarray(runs[name], dtype=float) for name in ("oi", "ac")}
    header = ["episodes", *(f"{_AGENT_NAMES[n]} ({len(stacks[n])} runs)" for n in ("oi", "ac"))]
    rows = []
    for start, end in _fig6_windows(stacks["oi"].shape[1]):
        label = f"{start + 1}" if end == start + 1 else f"{start + 1}-{end}"
        cells = []
        for name in ("oi", "ac"):
            mean, low, high = mean_band(stacks[name][:, start:end].mean(axis=1, keepdims=True),
                                        student=True)
            cells.append(f"{mean[0]:.0f} [{low[0]:.0f}, {high[0]:.0f}]")
        rows.append([label, *cells])
    gap = doc["largest_gap"]
    low, high = gap["ci"]
    return (_table(header, rows) + f"\nLargest gap AC − OI: {gap['steps']:.1f} steps at episode "
            f"{gap['episode']}, Welch 95% interval [{low:.1f}, {high:.1f}] (the paper: "
            f"{doc['paper']['steps']} at episode {doc['paper']['episode']}).\n")


_AGENT_NAMES = {"oi": "Option-Interruption", "ac": "AC"}


def _eval_summary(summary: dict[str, Any]) -> str:
    successes = round(summary["success_rate"] * summary["episodes"])
    return (f"{successes} of {summary['episodes']} starts, "
            f"{summary['mean_steps_to_threshold']:.0f} steps to 95%")


def deep_eval(docs: Sequence[Any]) -> str:
    """A trained run deployed (``eval.json`` of ``oi eval RUN_DIR``), inline: successes and mean
    steps to the coverage threshold."""
    return _eval_summary(_one(docs, "deep-eval")["summary"])


def deep_eval_frontier(docs: Sequence[Any]) -> str:
    """The frontier explorer from the same starts (``eval.json``), inline."""
    frontier = _one(docs, "deep-eval-frontier")["frontier"]
    if frontier is None:
        raise ReportError("deep-eval-frontier: the eval was run with --no-frontier")
    return _eval_summary(frontier["summary"])


# ---------------------------------------------------------------------------------- explorer
#: The learned explorer's table: (label, key in ``explorer.json``'s summary), in reading order;
#: ``None`` starts a section.
EXPLORER_ROWS: tuple[tuple[str, str | None], ...] = (
    ("**OI over planner options**", "OI over planner options"),
    ("OI over planner options, sampled (its own behaviour)", "OI over planner options (sampled)"),
    ("No-Interruption over planner options", "No-Interruption over planner options"),
    ("No-Interruption over planner options, sampled", "No-Interruption over planner options (sampled)"),
    ("OI over the paper's move options", "OI over move options (the paper's)"),
    ("AC (the paper's baseline)", "AC (the paper's baseline)"),
    ("nearest frontier (classic)", "nearest frontier (classic)"),
    ("gain / distance + early switch (best classic)", "gain / distance + early switch (best classic)"),
    ("lookahead planner (reference)", "lookahead planner (reference, slow)"),
    ("*variants, run only when named (`--policies KEY`):*", None),
    ("OI from the paper's uniform start, no prior (`oi-planners-uniform`)",
     "OI over planner options, uniform start"),
    ("the same, sampled", "OI over planner options, uniform start (sampled)"),
    ("OI over ranked planner options, γ 0.998 (`oi-ranked-long`)",
     "OI over ranked planner options, long horizon"),
    ("the same, sampled", "OI over ranked planner options, long horizon (sampled)"),
    ("the same, advantages scaled (`oi-ranked-scaled`)",
     "OI over ranked planner options, long horizon, scaled advantages"),
    ("the same, sampled", "OI over ranked planner options, long horizon, scaled advantages (sampled)"),
    ("the same, learning rate / 10, entropy 0.05 (`oi-ranked-slow`)",
     "OI over ranked planner options, long horizon, scaled advantages, slow"),
    ("the same, sampled",
     "OI over ranked planner options, long horizon, scaled advantages, slow (sampled)"),
    ("the same, the candidates shown (`targets` channel; `oi-ranked-seen`)",
     "OI over ranked planner options, candidates shown"),
    ("the same, sampled", "OI over ranked planner options, candidates shown (sampled)"),
)

#: The README's short version: the rows that answer "does learning beat the classic rule?".
EXPLORER_BRIEF = ("OI over planner options", "OI over move options (the paper's)",
                  "AC (the paper's baseline)", "nearest frontier (classic)",
                  "gain / distance + early switch (best classic)",
                  "lookahead planner (reference, slow)")


def _signed(x: float) -> str:
    return f"{100 * x:+.1f}%"


def _explorer_row(label: str, s: dict[str, Any], reference: bool) -> list[str]:
    path = "-" if s["path_to_95_m"] is None else (
        f"{s['path_to_95_m']:.1f} {_ci(s['path_to_95_ci'][0], s['path_to_95_ci'][1], digits=1)}")
    steps = "-" if s["steps_to_95"] is None else f"{s['steps_to_95']:.0f}"
    if reference:
        shorter = "(reference)"
    elif s["shorter_than_best_classic"] is None:
        shorter = "-"
    else:
        low, high = s["shorter_than_best_classic_ci"]
        shorter = f"{_signed(s['shorter_than_best_classic'])} [{100 * low:+.1f}, {100 * high:+.1f}]"
    return [label, str(s["episodes"]), f"{s['success_rate']:.0%}", path, steps,
            f"{s['collisions']:.0f}", f"{s['auc']:.3f}", shorter]


EXPLORER_HEADER = ("policy", "episodes", "success", "path to 95% (m)", "steps to 95%",
                   "collisions", "AUC", "shorter than gain / distance (paired, 95% CI)")


def _explorer(docs: Sequence[Any], keys: Sequence[tuple[str, str | None]], name: str) -> str:
    summary = _one(docs, name)["summary"]
    rows = []
    for label, key in keys:
        if key is None:
            rows.append([label] + [""] * (len(EXPLORER_HEADER) - 1))
        elif key in summary:
            rows.append(_explorer_row(label, summary[key], reference="best classic" in key))
    return _table(EXPLORER_HEADER, rows)


def explorer(docs: Sequence[Any]) -> str:
    """The learned explorer on unseen houses (``explorer.json``), every row."""
    return _explorer(docs, EXPLORER_ROWS, "explorer")


def explorer_brief(docs: Sequence[Any]) -> str:
    """The learned explorer on unseen houses, the rows that answer the question."""
    rows = [(label, key) for label, key in EXPLORER_ROWS if key in EXPLORER_BRIEF]
    return _explorer(docs, rows, "explorer-brief")


# ---------------------------------------------------------------------------------- deployment
#: Deployment tasks in reading order, with what their figure is.
DEPLOYMENT_TASKS = {
    "fourrooms": "Four-Rooms (1 at the goal), steps",
    "blocked": "blocked world, steps",
    "cliff": "CliffWalking (−1/step, −100)",
    "cliff-slippery": "CliffWalking, slippery",
    "frozenlake": "FrozenLake 8x8, slippery (1 at the goal)",
    "taxi": "Taxi (−1/step, +20, −10)",
    "taxi-rainy": "Taxi, rainy (slippery moves)",
}
#: Deployment policies as columns (key in ``deployment.json``'s summary, header).
DEPLOYMENT_COLUMNS = (
    ("sampled", "sampled"),
    ("greedy_sampled", "greedy, **sampled β** (default)"),
    ("greedy_threshold", "greedy, β > 1/2"),
    ("greedy_preferred", "greedy, β > 1/2 and another option preferred"),
    ("greedy_value", "greedy, value (`Q_Ω`)"),
    ("greedy_never", "greedy, never interrupt"),
    ("greedy_loop_free", "greedy, loop-free memory"),
)


def _deployment_cell(task: str, key: str, v: dict[str, float]) -> str:
    if task in ("fourrooms", "blocked"):
        text = f"{v['steps']:.1f}"
    else:
        text = f"{v['return']:.2f}" if abs(v["return"]) < 100 else f"{v['return']:.1f}"
    notes = []
    if v["capped"] >= 0.01:
        notes.append(f"{v['capped']:.0%} capped")
    if key != "sampled" and v["worse_than_sampled"]:
        notes.append(f"{v['worse_than_sampled']} below")
    return text.replace("-", "−") + (f" ({', '.join(notes)})" if notes else "")


def deployment(docs: Sequence[Any]) -> str:
    """Trained agents deployed greedily under every rule, against their sampled behaviour
    (``deployment.json``): mean over seeds, capped share, seeds below sampled."""
    summary = _one(docs, "deployment")["summary"]
    rows = [[DEPLOYMENT_TASKS.get(task, task), *(_deployment_cell(task, key, summary[task][key])
                                                 for key, _ in DEPLOYMENT_COLUMNS)]
            for task in sorted(summary, key=lambda t: [*DEPLOYMENT_TASKS, t].index(t))]
    return _table(["task (rewards)", *(h for _, h in DEPLOYMENT_COLUMNS)], rows)


def frozenlake(docs: Sequence[Any]) -> str:
    """Slippery FrozenLake (``frozenlake.json`` of ``oi reproduce frozenlake``): the exact
    ceilings of the user's options, then success per learner
    (:func:`oi.experiments.studies.frozenlake.format_table`)."""
    from oi.experiments.studies.frozenlake import format_table

    return format_table(_one(docs, "frozenlake"))


def frozenlake_cell(variant: str, episodes: int, policy: str) -> Generator:
    """One learner's mean success (``frozenlake.json``), inline."""
    def cell(docs: Sequence[Any]) -> str:
        v = _one(docs, "frozenlake")["summary"][variant][str(episodes)][policy]
        return f"{v['mean']:.2f} [{v['ci95_low']:.2f}, {v['ci95_high']:.2f}]"
    return cell


def frozenlake_ceiling(options: str, key: str) -> Generator:
    """One exact ceiling of ``frozenlake.json``, inline."""
    return lambda docs: f"{_one(docs, 'frozenlake')['ceilings'][options][key]:.3f}"


# ---------------------------------------------------------------------------------- imitation stages
def imitation(docs: Sequence[Any]) -> str:
    """The learned explorer's stages against the strongest classic and the teacher
    (``imitation.json`` of ``oi reproduce imitation``): its own tables, one per map set."""
    from oi.experiments.studies.imitation import format_tables

    summary = _one(docs, "imitation").get("summary")
    if not isinstance(summary, dict) or "evaluation" not in summary:
        raise ReportError("imitation needs a results file of oi reproduce imitation (summary by map set)")
    return format_tables(summary)


def imitation_shorter(row: str) -> Generator:
    """One stage's path to 95% against the strongest classic (``imitation.json``'s evaluation
    houses), inline: how much shorter, with its paired 95% interval (negative: longer)."""
    def cell(docs: Sequence[Any]) -> str:
        v = _one(docs, "imitation")["summary"]["evaluation"][row]
        low, high = v["shorter_than_best_classic_ci"]
        return f"{_signed(v['shorter_than_best_classic'])} [{_signed(low)}, {_signed(high)}]"
    return cell


def shipped_longer(docs: Sequence[Any]) -> str:
    """The shipped explorer against its reference (its ``provenance.json``), inline: how much
    longer its path to 95% is per episode, with the paired 95% interval, and on how many episodes."""
    e = _one(docs, "shipped-longer")["evaluation"]
    d = e["paired_path_to_95"]
    return (f"{_signed(d['mean'])} [{_signed(d['ci95_low'])}, {_signed(d['ci95_high'])}] "
            f"than {e['reference']} over {d['episodes']} episodes")


def posterior_shorter(docs: Sequence[Any]) -> str:
    """A posterior lookahead's path to 95% against ``frontier-gain-nodes`` (a results file of
    ``docs/results/scripts/methods_posterior.py``), inline: how much shorter per episode, its
    paired 95% interval, on how many episodes, success and collisions."""
    s = _one(docs, "posterior-shorter")["summary"]
    r = s["reduction"]
    return (f"{_signed(r['mean'])} [{_signed(r['ci95_low'])}, {_signed(r['ci95_high'])}] over "
            f"{r['episodes']} episodes, {100 * s['success']:.0f}% success and {s['collisions']} collisions")


def paired_shorter(docs: Sequence[Any]) -> str:
    """Any chooser's path to 95% against ``frontier-gain-nodes`` from a results file with the
    summary of :func:`posterior_shorter` (e.g. ``docs/results/scripts/distill_deploy.py``'s),
    inline, as :func:`posterior_shorter` writes it."""
    s = _one(docs, "paired-shorter")["summary"]
    r = s["reduction"]
    return (f"{_signed(r['mean'])} [{_signed(r['ci95_low'])}, {_signed(r['ci95_high'])}] over "
            f"{r['episodes']} episodes, {100 * s['success']:.0f}% success and {s['collisions']} collisions")


# ---------------------------------------------------------------------------------- the CLI
def reproduce_options(commands: Mapping[str, tuple[str, Sequence[str]]]) -> str:
    """Every ``oi reproduce`` command, what it does and the options it takes
    (``{name: (help, [--flag, ...])}`` in the parser's order, read from the parser by the caller):
    a table, then the options they all take."""
    if not commands:
        raise ReportError("reproduce-options needs the reproduce commands, got none")
    flags = [fl for _, fl in commands.values()]
    common = [f for f in flags[0] if all(f in fl for fl in flags)]
    rows = [[f"`oi reproduce {name}`", text, " ".join(f"`{f}`" for f in fl)]
            for name, (text, fl) in commands.items()]
    said = ", ".join(f"`{f}`" for f in common) if common else "no option in common"
    return (_table(["command", "what it does", "options"], rows)
            + f"\nAll of them take {said}; `oi reproduce NAME --help` says what each option does.\n")


# ---------------------------------------------------------------------------------- rendering
#: The generators a region may name.
GENERATORS: dict[str, Generator] = {
    "table1": table1,
    "table1-ours": table1_ours,
    **{f"table1-{m}-{c}": table1_cell(m, c) for m in TABLE1_ORDER
       for c in ("t0", "t1000", "n_below_50", "n_below_20", "all")},
    "fig4": fig4,
    "fig4-ahead": fig4_ahead,
    "blocked-analysis": blocked_analysis,
    "schedule": schedule,
    "fig6-gap": fig6_gap,
    "fig6-windows": fig6_windows,
    "fig6-bands": fig6_bands,
    "deep-eval": deep_eval,
    "deep-eval-frontier": deep_eval_frontier,
    "explorer": explorer,
    "explorer-brief": explorer_brief,
    "deployment": deployment,
    "frozenlake": frozenlake,
    "frozenlake-user-oi": frozenlake_cell("OI, user options", 10000, "greedy"),
    "frozenlake-both-oi": frozenlake_cell("OI, user + primitive options, lr_meta 0.1", 10000, "greedy"),
    "frozenlake-primitives-oi": frozenlake_cell("OI, primitive options only, lr_meta 0.1", 10000, "greedy"),
    "frozenlake-ac": frozenlake_cell("AC (primitive actions)", 10000, "greedy"),
    "frozenlake-ceiling-any": frozenlake_ceiling("user options", "every_action"),
    "frozenlake-ceiling-oi": frozenlake_ceiling("user options", "options_interrupted_at_every_step"),
    "frozenlake-ceiling-noint": frozenlake_ceiling("user options", "options_to_their_end"),
    "imitation": imitation,
    "imitation-teacher": imitation_shorter("teacher (simulates its starts, reference)"),
    "imitation-dagger": imitation_shorter("imitation (DAgger iteration 1)"),
    "imitation-oi": imitation_shorter("imitation + Eq. 6/7 (OI) (Eq. 8 reward, γ 0.99)"),
    "shipped-longer": shipped_longer,
    "posterior-shorter": posterior_shorter,
    "paired-shorter": paired_shorter,
}


def regions(text: str) -> list[tuple[str, list[str], str]]:
    """Every region of ``text``: its generator, its files and its current body."""
    return [(m["name"], m["files"].split(), m["body"]) for m in REGION.finditer(text)]


def _load(base: Path, name: str) -> Any:
    path = base / name
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise ReportError(f"results file {str(path)!r} does not exist") from None
    except json.JSONDecodeError as err:
        raise ReportError(f"results file {str(path)!r} is not JSON: {err}") from None


def render(text: str, base: str | Path,
           reproduce_commands: Mapping[str, tuple[str, Sequence[str]]] | None = None) -> str:
    """``text`` with every region regenerated from its results files (relative to ``base``);
    ``reproduce-options`` regions from ``reproduce_commands`` (see :func:`reproduce_options`;
    left as they are without it).

    Raises:
        ReportError: an unknown generator, a missing or malformed file, or a file without the
            fields its generator reads.
    """
    base = Path(base)

    def replace(match: re.Match[str]) -> str:
        name, files = match["name"], match["files"].split()
        if name == "reproduce-options":
            if reproduce_commands is None:
                return match[0]
            body = reproduce_options(reproduce_commands)
        elif name in GENERATORS:
            docs = [_load(base, f) for f in files]
            try:
                body = GENERATORS[name](docs)
            except (KeyError, TypeError, IndexError, ValueError) as err:
                raise ReportError(f"region {name!r}: {' '.join(files)} lacks what it reads "
                                  f"({type(err).__name__}: {err})") from None
        else:
            raise ReportError(f"unknown region {name!r}; expected one of "
                              f"{sorted([*GENERATORS, 'reproduce-options'])}")
        if "\n" in body:
            body = "\n" + body
        return f"<!-- results: {name}{match['files']} -->{body}<!-- end results -->"

    return REGION.sub(replace, text)
