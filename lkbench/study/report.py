"""``docs/results.md``: the regenerated tables beside the paper's, and the claims list."""

from __future__ import annotations

import math
from collections import Counter
from pathlib import Path

import pandas as pd

from lkbench.data import paper_dir
from lkbench.outputs import write_text
from lkbench.study.calibrate import CALIBRATION_FILES
from lkbench.study.claims import FLOORS, RULES, ClaimResult, Outcome, Tables, evaluate_claims
from lkbench.study.tables import (
    CONTROLLER_TITLES,
    METRIC_TITLES,
    PAPER_CONTROLLERS,
    ROBUSTNESS_METRICS,
)


def _num(value: object) -> str:
    if value is None:
        return "—"
    number = float(value)  # type: ignore[arg-type]
    return "—" if math.isnan(number) else f"{number:.4g}"


def _paper(name: str) -> pd.DataFrame | None:
    path = paper_dir() / f"{name}.csv"
    return pd.read_csv(path) if path.exists() else None


def paper_tables(directory: Path | None = None) -> Tables:
    """The paper's Tables 1, 3, 4 as the claim checker reads tables; its Table 2 (no body in
    the text) from the nominal rows of Table 3, as results/paper/README.md says."""
    directory = directory if directory is not None else paper_dir()
    tables = {name: pd.read_csv(directory / f"{name}.csv")
              for name in ("table1", "table3", "table4")}
    table3 = tables["table3"]
    nominal = table3[(table3["perturbation"] == "mass") & (table3["level"] == "nominal")]
    tables["table2"] = nominal[["controller", *ROBUSTNESS_METRICS]].reset_index(drop=True)
    return tables


def tracking_side_by_side(ours: pd.DataFrame, paper: pd.DataFrame | None, title: str) -> str:
    """Metrics as rows; per controller a cell "lkbench / paper"."""
    controllers = [c for c in PAPER_CONTROLLERS if c in set(ours["controller"])]
    ours_by = ours.set_index("controller")
    paper_by = paper.set_index("controller") if paper is not None else None
    lines = [f"**{title}** (lkbench / paper)", "",
             "| metric | " + " | ".join(CONTROLLER_TITLES[c] for c in controllers) + " |",
             "| --- |" + " ---: |" * len(controllers)]
    for metric in ours.columns[1:]:
        if metric == "status":
            continue
        cells = []
        for c in controllers:
            theirs = (paper_by.loc[c, metric] if paper_by is not None
                      and metric in paper_by.columns else None)
            cells.append(f"{_num(ours_by.loc[c, metric])} / {_num(theirs)}")
        lines.append(f"| {METRIC_TITLES.get(metric, metric)} | " + " | ".join(cells) + " |")
    for controller, status in zip(ours["controller"], ours["status"], strict=True):
        if status != "ok":
            lines.append(f"\n{CONTROLLER_TITLES[controller]}: {status}")
    return "\n".join(lines) + "\n"


def robustness_side_by_side(ours: pd.DataFrame, paper: pd.DataFrame, group: str,
                            title: str) -> str:
    controllers = [c for c in PAPER_CONTROLLERS if c in set(ours["controller"])]
    header = "| | level | " + " | ".join(
        f"{CONTROLLER_TITLES[c]} {METRIC_TITLES[m]}" for c in controllers
        for m in ROBUSTNESS_METRICS) + " |"
    lines = [f"**{title}** (lkbench / paper)", "", header,
             "| --- | --- |" + " ---: |" * (len(controllers) * len(ROBUSTNESS_METRICS))]
    ours_by = ours.set_index([group, "level", "controller"])
    paper_by = paper.set_index([group, "level", "controller"])
    for g, level in dict.fromkeys(zip(ours[group], ours["level"], strict=True)):
        cells = []
        for c in controllers:
            for m in ROBUSTNESS_METRICS:
                key = (g, level, c)
                theirs = paper_by.loc[key, m] if key in paper_by.index else None
                cells.append(f"{_num(ours_by.loc[key, m])} / {_num(theirs)}")
        lines.append(f"| {g} | {level} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _score(results: list[ClaimResult]) -> str:
    counts = Counter(result.outcome for result in results)
    return f"{len(results)} claims: " + ", ".join(f"{counts[o]} {o.value}" for o in Outcome)


def floors_table() -> str:
    """The noise floors of the claim checker, with the reason for each value."""
    lines = ["| metric | absolute | relative | why |", "| --- | ---: | ---: | --- |"]
    for metric, floor in FLOORS.items():
        lines.append(f"| `{metric}` | {floor.absolute:g} {floor.unit} | "
                     f"{floor.relative:.0%} | {floor.why} |")
    return "\n".join(lines) + "\n"


def claims_section(tables: Tables, notes: dict[str, str], paper: Tables | None) -> str:
    """The claims with their outcomes, the score, and how the checker judges.

    ``paper``: the paper's own tables; a claim they do not support says so.
    """
    results = evaluate_claims(tables)
    theirs = {r.key: r for r in evaluate_claims(paper)} if paper is not None else {}
    score = f"**Score: {_score(results)}.**"
    if theirs:
        score += (f" The same checker on the paper's own Tables 1, 3, 4 (Table 2 from their "
                  f"nominal rows): {_score(list(theirs.values()))}.")
    lines = ["## The paper's claims\n", score + "\n", RULES + "\n",
             "Noise floors (`lkbench/claims.py`, `FLOORS`):\n", floors_table()]
    for claim in results:
        lines.append(f"- **{claim.outcome.value}**: {claim.text} — {claim.reason}")
        lines.append(f"  - paper: {claim.source}")
        own = theirs.get(claim.key)
        if own is not None and own.outcome is not Outcome.REPRODUCED:
            lines.append(f"  - on the paper's own numbers: {own.outcome.value} — {own.reason}")
        if claim.outcome is not Outcome.REPRODUCED and claim.key in notes:
            lines.append(f"  - why: {notes[claim.key]}")
    return "\n".join(lines) + "\n"


CalibrationTables = dict[str, pd.DataFrame]
"""``lkbench calibrate``'s tables by file stem (``calibration``, ``calibration_readings``, ...)."""


def read_calibration(folder: Path) -> CalibrationTables | None:
    """``lkbench calibrate``'s tables in ``folder`` (OUT/tables), or None where there is no
    calibration.csv."""
    if not (folder / CALIBRATION_FILES[0]).is_file():
        return None
    return {Path(name).stem: pd.read_csv(folder / name) for name in CALIBRATION_FILES
            if (folder / name).is_file()}


def hypotheses_lines(calibration: pd.DataFrame) -> list[str]:
    """Rows "| hypothesis | L | chi^2 | ... |" from calibration.csv's hypothesis rows."""
    rows = calibration[calibration["item"].str.startswith("hypothesis.")]
    values: dict[str, dict[str, str]] = {}
    for item, value in zip(rows["item"], rows["value"], strict=True):
        _, name, key = item.split(".", 2)
        values.setdefault(name, {})[key] = str(value)
    lines = ["| hypothesis | L [m] per group | χ² | numbers / lengths | p | supported | "
             "critical ρ | worst number (z) |",
             "| --- | --- | ---: | ---: | ---: | --- | ---: | --- |"]
    for name, v in values.items():
        lines.append(
            f"| `{name}` | {v['preview_distance_m']} | {_num(v['chi_square'])} | "
            f"{v['evaluable_numbers']} / {v['fitted_lengths']} | {_num(v['p_value'])} | "
            f"{v['supported']} | {_num(v['critical_tolerance'])} | "
            f"`{v['worst']}` ({float(v['worst_z']):+.2f}) |")
    return lines


def readings_lines(readings: pd.DataFrame) -> list[str]:
    """The fitted readings of y_e max and t_s beside the ones the paper's words name."""
    lines = ["| metric | paper's word → reading | fitted reading | paper | fit | fitted run "
             "read by the word | best fit read by the words |",
             "| --- | --- | --- | ---: | ---: | ---: | --- |"]
    for r in readings.itertuples():
        lines.append(
            f"| `{r.metric}` | \"{r.paper_word}\" → `{r.word_reading}` | `{r.fitted_reading}`"
            f"{'' if r.agrees else ' (contradicts the word)'} | {_num(r.paper)} | "
            f"{_num(r.fitted)} | {_num(r.fitted_run_by_word)} | {_num(r.words_fit)} "
            f"({r.words_fit_case}; Table 1 χ² {_num(r.words_fit_chi_square)} against "
            f"{_num(r.fitted_chi_square)}) |")
    return lines


def calibration_section(calibration: CalibrationTables | None) -> str:
    """The settings ``lkbench calibrate`` fitted, the cubic rows' residuals, the hypotheses
    and their verdict, and the fitted readings beside the paper's words."""
    lines = ["## Calibration of what the paper leaves open\n",
             "The paper gives no preview distance, does not say how its lane change is posed "
             "and defines neither y_e max nor t_s. The cubic-curve law has no parameter but "
             "L, so every cubic number of the paper (Table 1, the circle row, Table 3 as "
             "ratios to nominal, Table 4) is evidence about them (`lkbench calibrate`, on the "
             "single-track plant; method, rule and the candidates that fit worse: "
             "docs/model.md, \"Calibration\"; every number: "
             "`tables/calibration_evidence.csv`). The H∞ rows are then predictions.\n"]
    if calibration is None:
        lines.append("(no `tables/calibration.csv` beside the tables: run `lkbench "
                     "calibrate`)\n")
        return "\n".join(lines)
    table = calibration["calibration"]
    settings = table[table["kind"] == "setting"]
    metrics = table[table["kind"] == "metric"]
    lines += ["| setting | value |", "| --- | --- |"]
    lines += [f"| `{row.item}` | {row.value} |" for row in settings.itertuples()]
    lines += ["", "| metric (cubic) | fit | paper | residual |", "| --- | ---: | ---: | ---: |"]
    for row in metrics.itertuples():
        lines.append(f"| `{row.item}` | {_num(row.value)} | {_num(row.paper)} | "
                     f"{float(row.residual):+.1%} |")
    verdict = table.set_index("item")["value"]["verdict"]
    lines += ["", "**Hypotheses on every cubic number** (z = (model − paper)/σ, σ from the "
              "printed digits, the seed spread and ρ × the effect; supported: χ² passes at "
              "the significance above; critical ρ: the smallest tolerance at which the "
              "fitted values pass):", "", *hypotheses_lines(table), "",
              f"Verdict: **{verdict}** (the supported hypothesis with fewest fitted lengths, "
              "unless more lengths lower χ² by more than the χ² quantile of their number: a "
              "likelihood-ratio test; `scenarios` scores the scenarios' own settings and is "
              "not a candidate).\n"]
    if "calibration_readings" in calibration:
        lines += ["**Readings against the paper's words** (Sec. 4.2: \"settling time t_s, "
                  "lateral overshoot\"):", "", *readings_lines(calibration["calibration_readings"]),
                  ""]
    return "\n".join(lines)


def write_results_doc(
    tables: dict[str, pd.DataFrame], path: Path, header: str, notes: dict[str, str],
    calibration: CalibrationTables | None = None, findings: tuple[str, ...] = (),
) -> None:
    """The comparison report; ``notes`` maps a claim's key to why it is not reproduced
    (or not evaluable); ``calibration`` are ``lkbench calibrate``'s tables; ``findings``
    are measured results beyond the claims, one paragraph each."""
    parts = [
        "# Results: lkbench against the paper\n",
        "Generated by `lkbench reproduce`; do not edit by hand.\n",
        header + "\n",
        "## Tables\n",
        tracking_side_by_side(tables["table1"], _paper("table1"),
                              "Table 1. Lane change (3.5 m) at 22 m/s."),
        tracking_side_by_side(tables["table2"], None,
                              "Table 2. Circular lane (radius 300 m) at 22 m/s. The paper's "
                              "Table 2 has no body in the available text."),
        robustness_side_by_side(tables["table3"], _paper("table3"), "perturbation",
                                "Table 3. Robustness against modelling uncertainties."),
        robustness_side_by_side(tables["table4"], _paper("table4"), "noise",
                                "Table 4. Robustness against sensing noise (mean over seeds; "
                                "the paper gives one realisation)."),
        calibration_section(calibration),
        claims_section(tables, notes, paper_tables()),
    ]
    if findings:
        parts += ["## Other findings\n", *(f"- {finding}" for finding in findings)]
    write_text(path, "\n".join(parts) + "\n")
