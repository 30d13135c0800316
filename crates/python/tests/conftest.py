"""Shared fixtures: the workspace root, the `gearlab` binary the Python results are compared
with, and a runner for it (`--json` output parsed).

The binary is $GEARLAB_BIN, else target/debug/gearlab, else target/release/gearlab (`cargo
xtask ci` sets GEARLAB_BIN to the one it built). Without one, the CLI comparisons are skipped
with a visible reason.
"""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
PHM = ROOT / "fixtures" / "phm09"
SIM = ROOT / "fixtures" / "sim"
PHM_RIG = ROOT / "configs" / "phm09-helical.toml"
SIM_RIG = SIM / "rig.toml"


def _find_bin() -> Path | None:
    env = os.environ.get("GEARLAB_BIN")
    if env:
        return Path(env)
    for prof in ("debug", "release"):
        p = ROOT / "target" / prof / "gearlab"
        if p.is_file():
            return p
    return None


@pytest.fixture(scope="session")
def gearlab_bin() -> Path:
    b = _find_bin()
    if b is None or not b.is_file():
        pytest.skip("no gearlab binary (build it with `cargo build -p gearlab` or set GEARLAB_BIN)")
    return b


@pytest.fixture(scope="session")
def cli(gearlab_bin):
    """Runs `gearlab --json ARGS…` from the workspace root; returns the parsed JSON."""

    def run(*args: str | os.PathLike) -> dict:
        cmd = [str(gearlab_bin), "--json", *map(str, args)]
        p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
        if p.returncode != 0:
            raise AssertionError(f"{' '.join(cmd)} failed:\n{p.stdout}\n{p.stderr}")
        return json.loads(p.stdout)

    return run


@pytest.fixture(scope="session")
def phm_model(cli, tmp_path_factory):
    """`gearlab fit` on the healthy 30 Hz PHM09 clip, idler shaft, 2 revolutions per block
    (the regression suite's model)."""
    out = tmp_path_factory.mktemp("phm_model") / "model.json"
    cli(
        "fit", "--rig", PHM_RIG, "--shaft", "idler", "--revs-per-block", "2",
        "--healthy", PHM / "helical1_30hz_High_1_clip.zip", "--out", out,
    )
    return out
