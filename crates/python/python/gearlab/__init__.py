"""gearlab: gear vibration simulation, order tracking, condition indicators and health
indicators, over NumPy arrays (float64, SI units).

The numerical work is done by the Rust crates of gearlab (the compiled module
``gearlab._gearlab``); this package re-exports it and adds helpers that only read files
(``load_campaign``). Errors raise ``ValueError`` (bad input, bad config) or ``OSError``
(a file could not be read or written) with the library's message.
"""

from __future__ import annotations

import csv
import json
import os
from typing import Any, Dict, Union

from ._gearlab import (
    HealthModel,
    __version__,
    analyze,
    condition_metrics,
    diagnose_recordings,
    difference,
    envelope,
    evaluate_manifest,
    image_periods,
    read,
    regular,
    residual,
    run_campaign,
    simulate,
    stiffness,
    tach_pulses,
    tachorpm,
    tsa,
)

__all__ = [
    "HealthModel",
    "__version__",
    "analyze",
    "condition_metrics",
    "diagnose_recordings",
    "difference",
    "envelope",
    "evaluate_manifest",
    "image_periods",
    "load_campaign",
    "read",
    "regular",
    "residual",
    "run_campaign",
    "simulate",
    "stiffness",
    "tach_pulses",
    "tachorpm",
    "tsa",
]


def _table(path: str) -> Any:
    """A CSV table as a pandas DataFrame, or (without pandas) as a dict of column lists."""
    try:
        import pandas as pd  # type: ignore[import-not-found]
    except ImportError:
        with open(path, newline="", encoding="utf-8") as f:
            rows = list(csv.DictReader(f))
        cols: Dict[str, list] = {k: [] for k in (rows[0].keys() if rows else [])}
        for r in rows:
            for k, v in r.items():
                cols[k].append(v)
        return cols
    return pd.read_csv(path)


def load_campaign(out: Union[str, os.PathLike]) -> Dict[str, Any]:
    """Loads the outputs of a campaign folder (``gearlab experiment --out DIR``).

    Returns a dict with, for each file present: ``"evaluation"`` and ``"features"`` (the CSV
    tables, as pandas DataFrames when pandas is installed, else dicts of column lists),
    ``"evaluation_json"`` and ``"features_json"`` (the JSON outputs), ``"campaign"`` (the
    resolved campaign, ``resolved/campaign.json``) and ``"run_log"`` (``run-log.json``).
    Raises ``OSError`` when ``out`` is not a folder or holds none of them.
    """
    root = os.fspath(out)
    if not os.path.isdir(root):
        raise OSError(f"{root}: not a campaign output folder")
    found: Dict[str, Any] = {}
    for key, rel in [("evaluation", "evaluation.csv"), ("features", "features.csv")]:
        p = os.path.join(root, rel)
        if os.path.isfile(p):
            found[key] = _table(p)
    for key, rel in [
        ("evaluation_json", "evaluation.json"),
        ("features_json", "features.json"),
        ("campaign", os.path.join("resolved", "campaign.json")),
        ("run_log", "run-log.json"),
    ]:
        p = os.path.join(root, rel)
        if os.path.isfile(p):
            with open(p, encoding="utf-8") as f:
                found[key] = json.load(f)
    if not found:
        raise OSError(
            f"{root}: no campaign outputs (evaluation.csv, features.csv, evaluation.json, "
            "resolved/campaign.json)"
        )
    return found
