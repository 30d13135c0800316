"""Alarm and damaged gear per recording from both PHM09 accelerometers, notebook style.

Run from the repository root (after `pip install ./crates/python`):

    python crates/python/examples/phm09_diagnose.py [DIR]

DIR holds the PHM Society 2009 helical files (helical{1..6}_{30,50}hz_{High,Low}_{1,2}.zip):
the healthy build's run 1 (both speeds and loads) trains one model per accelerometer, and
every other file gets one verdict (the study of docs/phm09-study.md, split 1). Without DIR
the clips in fixtures/phm09 are used (12 idler revolutions each; two healthy clips train, so
the alarm threshold is high and the example only shows the calls).
"""

# %% setup
import sys
import tempfile
import warnings
from collections import Counter
from pathlib import Path

import gearlab

root = Path(__file__).resolve().parents[3]
rig = root / "configs" / "phm09-helical.toml"
work = Path(tempfile.mkdtemp(prefix="gearlab-diagnose-"))

if len(sys.argv) > 1:
    data = Path(sys.argv[1])
    files = sorted(data.glob("helical*_*hz_*_*.zip"))
    train = [f for f in files if f.name.startswith("helical1_") and f.stem.endswith("_1")]
    test = [f for f in files if f not in train]
    revs_per_block = 4
else:
    clips = root / "fixtures" / "phm09"
    train = [clips / f"helical1_{s}hz_High_1_clip.zip" for s in (30, 50)]
    test = [clips / f"helical2_{s}hz_High_1_clip.zip" for s in (30, 50)]
    revs_per_block = 2


def load_of(path: Path) -> str:
    """The operating condition of a PHM09 file: its load (the speed comes from the tachometer)."""
    return "High" if "_High_" in path.name else "Low"


def manifest(name: str, paths) -> Path:
    p = work / name
    p.write_text("path,condition\n" + "".join(f"{f},{load_of(f)}\n" for f in paths))
    return p


# %% one model per accelerometer, one healthy reference per load and speed
models = [
    gearlab.HealthModel.fit(manifest=manifest("train.csv", train), rig=rig, channel=ch,
                            revs_per_block=revs_per_block)
    for ch in ("input_side", "output_side")
]

# %% one verdict per recording
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    verdicts = gearlab.diagnose_recordings(models, manifest=manifest("test.csv", test))
for v in verdicts:
    gear = f"{v['shaft']}/{v['teeth']}" if v["kind"] == "gear" else "-"
    print(f"{Path(v['file']).name:28} alarm {str(v['alarm']):5} {v['kind']:7} {gear:9} "
          f"{v['sigma']:8.2f}σ (threshold {v['threshold']:.2f}σ, decided by {v['deciding_channel']})")
print(Counter(v["kind"] for v in verdicts), f"({len(caught)} warnings)")
