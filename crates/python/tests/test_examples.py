"""The shipped examples run on the fixtures clips (so they cannot rot): each exits 0 and
prints what its docstring promises."""

from __future__ import annotations

import subprocess
import sys

from conftest import ROOT

EXAMPLES = ROOT / "crates" / "python" / "examples"


def run(name: str) -> str:
    p = subprocess.run([sys.executable, str(EXAMPLES / name)], cwd=ROOT,
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    return p.stdout


def test_phm09_hi_scores_the_chipped_clip():
    out = run("phm09_hi.py")
    assert "idler z24: sensitive HI median" in out


def test_phm09_diagnose_gives_one_verdict_per_recording():
    out = run("phm09_diagnose.py")
    lines = [l for l in out.splitlines() if l.startswith("helical2_")]
    # both chipped clips, each with its verdict and the channel that decided it
    assert len(lines) == 2, out
    assert all("decided by" in l and "threshold" in l for l in lines), out
