"""The paper's Tables 1-4 built from sweep aggregates, as CSV and as Markdown.

Table 1: lane change, one row per controller. Table 2: circular lane, same columns plus
the steady-window metrics. Table 3: added mass and cornering-stiffness scale. Table 4:
position and yaw noise, mean over the seeds (with the standard deviation over seeds).
"""

from __future__ import annotations

import math

import pandas as pd

from lkbench.registry import CONTROLLER_TITLES
from lkbench.sim.metrics import STEADY_METRICS, TRACKING_METRICS, friction_flag

PAPER_CONTROLLERS = ("cubic", "heading_hinf", "proposed_hinf")
METRIC_TITLES = {
    "delta_max_deg": "δ max [deg]", "t_s_s": "t_s [s]", "y_e_max_m": "y_e max [m]",
    "yaw_rate_max_deg_s": "γ max [deg/s]", "a_y_max_m_s2": "a_y max [m/s²]",
    "delta_std_deg": "δ STD [deg]", "y_e_mean_m": "y_e mean [m]",
}
ROBUSTNESS_METRICS = ("delta_std_deg", "y_e_mean_m")
MASS_KEY = "perturbation.added_mass_kg"
STIFFNESS_KEY = "perturbation.cornering_stiffness_scale"
NOISE_KEYS = {"position": "noise.position_m", "yaw": "noise.yaw_deg"}


def nominal_rows(aggregate: pd.DataFrame, grid_keys: list[str]) -> pd.DataFrame:
    """Rows of the grid point that sets no key (the nominal scenario)."""
    present = [k for k in grid_keys if k in aggregate.columns]
    mask = aggregate[present].isna().all(axis=1) if present else slice(None)
    return aggregate[mask]


def _ordered(frame: pd.DataFrame) -> pd.DataFrame:
    order = {name: i for i, name in enumerate(PAPER_CONTROLLERS)}
    return frame.sort_values("controller", key=lambda c: c.map(order), kind="stable")


def table_tracking(nominal: pd.DataFrame, steady: bool) -> pd.DataFrame:
    """Table 1 (``steady=False``) or Table 2 (``steady=True``): one row per controller."""
    columns = ["controller", *TRACKING_METRICS, *(STEADY_METRICS if steady else ()), "status"]
    table = _ordered(nominal).assign(status=_status(nominal))
    return table[columns].reset_index(drop=True)


def _status(rows: pd.DataFrame) -> pd.Series:
    """"ok", "ok; |a_y| > mu*g in ..." for a run flagged as beyond the friction limit
    (``friction_flag``), or "failed: <reason>" without the scenario name the reason starts
    with."""
    reasons = rows["error"].fillna("").astype(str).str.replace(r"^\w+: [^:]*: ", "", regex=True)
    flags = pd.Series([friction_flag(r) for r in rows.to_dict(orient="records")],
                      index=rows.index, dtype=object)
    ok = rows["status"].where(flags == "", "ok; " + flags)
    return ok.where(rows["status"] == "ok", "failed: " + reasons)


def mass_label(value: float) -> str:
    return "nominal" if value == 0.0 else f"+{value:g} kg"


def stiffness_label(scale: float) -> str:
    percent = round((scale - 1.0) * 100)
    return "nominal" if percent == 0 else f"{percent:+d} %"


def noise_label(kind: str, value: float) -> str:
    return "nominal" if value == 0.0 else f"±{value:g} {'m' if kind == 'position' else 'deg'}"


def table3(mass: pd.DataFrame, stiffness: pd.DataFrame) -> pd.DataFrame:
    """Robustness to model error: perturbation, level, controller, δ STD, y_e mean."""
    parts = []
    for name, frame, key, label in (("mass", mass, MASS_KEY, mass_label),
                                    ("cornering_stiffness", stiffness, STIFFNESS_KEY,
                                     stiffness_label)):
        part = frame.sort_values(key, kind="stable")
        parts.append(pd.DataFrame({
            "perturbation": name, "level": part[key].map(label),
            "controller": part["controller"],
            **{m: part[m] for m in ROBUSTNESS_METRICS},
        }))  # fmt: skip
    return _by_controller(pd.concat(parts, ignore_index=True), "perturbation")


def table4(nominal: pd.DataFrame, noise: pd.DataFrame) -> pd.DataFrame:
    """Robustness to sensor noise: noise, level, controller, mean and std over the seeds."""
    parts = []
    for kind, key in NOISE_KEYS.items():
        rows = noise[noise[key].notna()]
        grouped = rows.groupby(["controller", key], sort=False)[list(ROBUSTNESS_METRICS)]
        mean, spread = grouped.mean(), grouped.std(ddof=1)
        count = grouped.size()
        base = nominal.set_index("controller")
        for controller in PAPER_CONTROLLERS:
            if controller not in base.index:
                continue
            parts.append({"noise": kind, "level": "nominal", "controller": controller,
                          **{m: base.loc[controller, m] for m in ROBUSTNESS_METRICS},
                          **{f"{m}_sd": 0.0 for m in ROBUSTNESS_METRICS}, "seeds": 1})
        for (controller, level), values in mean.iterrows():
            parts.append({"noise": kind, "level": noise_label(kind, level),
                          "controller": controller, **values.to_dict(),
                          **{f"{m}_sd": spread.loc[(controller, level), m]
                             for m in ROBUSTNESS_METRICS},
                          "seeds": int(count.loc[(controller, level)])})  # fmt: skip
    return _by_controller(pd.DataFrame(parts), "noise")


def _by_controller(frame: pd.DataFrame, group: str) -> pd.DataFrame:
    order = {name: i for i, name in enumerate(PAPER_CONTROLLERS)}
    frame = frame.assign(_c=frame["controller"].map(order), _g=frame[group].map(
        {g: i for i, g in enumerate(dict.fromkeys(frame[group]))}))
    frame["_l"] = frame.groupby(["_g", "_c"]).cumcount()
    return frame.sort_values(["_c", "_g", "_l"]).drop(columns=["_c", "_g", "_l"]).reset_index(
        drop=True)


def _cell(value: float, digits: int = 4) -> str:
    return "n/a" if value is None or not math.isfinite(float(value)) else f"{value:.{digits}f}"


def markdown_tracking(table: pd.DataFrame, title: str) -> str:
    """Paper layout: metrics as rows, controllers as columns."""
    controllers = list(table["controller"])
    lines = [f"**{title}**", "",
             "| metric | " + " | ".join(CONTROLLER_TITLES.get(c, c) for c in controllers) + " |",
             "| --- |" + " ---: |" * len(controllers)]
    for metric in table.columns[1:]:
        if metric == "status":
            continue
        cells = " | ".join(_cell(v) for v in table[metric])
        lines.append(f"| {METRIC_TITLES.get(metric, metric)} | {cells} |")
    flagged = [f"{CONTROLLER_TITLES.get(c, c)}: {status.removeprefix('ok; ')}"
               for c, status in zip(table["controller"], table["status"], strict=True)
               if status.startswith("ok; ")]
    if flagged:
        lines += ["", "Beyond the friction limit (no tire gives this): " + "; ".join(flagged)]
    return "\n".join(lines) + "\n"


def markdown_robustness(table: pd.DataFrame, group: str, title: str, spread: bool) -> str:
    """Paper layout: (group, level) rows; per controller δ STD and y_e mean columns.

    With ``spread`` the cells read "mean ± std" over the seeds.
    """
    controllers = [c for c in PAPER_CONTROLLERS if c in set(table["controller"])]
    header = "| | level | " + " | ".join(
        f"{CONTROLLER_TITLES[c]} δ STD [deg] | {CONTROLLER_TITLES[c]} y_e mean [m]"
        for c in controllers) + " |"
    lines = [f"**{title}**", "", header, "| --- | --- |" + " ---: |" * (2 * len(controllers))]
    keys = list(dict.fromkeys(zip(table[group], table["level"], strict=True)))
    indexed = table.set_index([group, "level", "controller"])
    for g, level in keys:
        cells = []
        for c in controllers:
            row = indexed.loc[(g, level, c)]
            for m in ROBUSTNESS_METRICS:
                text = _cell(row[m])
                if spread and row.get("seeds", 1) > 1:
                    text += f" ± {_cell(row[f'{m}_sd'])}"
                cells.append(text)
        lines.append(f"| {g} | {level} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
