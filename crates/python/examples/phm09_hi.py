"""From a PHM09 gearbox file to the sensitive health indicator, notebook style.

Run from the repository root (after `pip install ./crates/python`):

    python crates/python/examples/phm09_hi.py [HEALTHY.zip FAULTY.zip] [--plot out.png]

Without arguments it uses the clips in fixtures/phm09 (12 idler revolutions each): the healthy
gearbox ("helical1") trains the model, the one with a chipped 24-tooth idler gear ("helical2")
is scored. The PHM Society 2009 challenge files themselves (helical*_30hz_High_1.zip, the same
three columns) work the same way and give many more blocks.
"""

# %% setup
import sys
from pathlib import Path

import numpy as np

import gearlab

root = Path(__file__).resolve().parents[3]
rig = root / "configs" / "phm09-helical.toml"
args = [a for a in sys.argv[1:] if not a.startswith("--")]
plot_to = sys.argv[sys.argv.index("--plot") + 1] if "--plot" in sys.argv else None
if plot_to in args:
    args.remove(plot_to)
healthy, faulty = (
    [Path(a) for a in args[:2]]
    if len(args) >= 2
    else [root / "fixtures" / "phm09" / f"helical{i}_30hz_High_1_clip.zip" for i in (1, 2)]
)

# %% the measured file: channels in V (10 mV/g), tachometer at 10 pulses per input revolution
rec = gearlab.read(faulty, rig=rig)
fs = rec["fs_hz"]
pulses = gearlab.tach_pulses(rec["tach"], fs)
rpm, t = gearlab.tachorpm(rec["tach"], fs, pulses_per_rev=10)
print(f"{faulty.name}: {len(pulses)} pulses, input shaft {rpm[len(rpm) // 2]:.1f} rpm")

# %% synchronous average of the idler shaft (16/48 of the input speed), 2 revolutions per block
blocks = gearlab.tsa(rec["channels"]["input_side"], fs, pulses, pulses_per_rev=10,
                     ratio_to_tach=16 / 48, revs_per_block=2)
sa = blocks.mean(axis=0)
print(f"{blocks.shape[0]} blocks of {blocks.shape[1]} samples per idler revolution")

# %% classic condition metrics of the 24-tooth idler gear, per block
cm = gearlab.condition_metrics(blocks, 24, shaft_teeth=[48, 24])
print("FM4 per block:", np.round(cm["fm4"], 2))

# %% health model fitted on the healthy file (the same as `gearlab fit`), then the HIs in σ
model = gearlab.HealthModel.fit(healthy, rig=rig, shafts=["idler"], revs_per_block=2)
rows = model.score(faulty)
for gear in ("z24", "z48"):
    s = [r["sensitive_hi_sigma"] for r in rows if r["gear"] == gear]
    tr = [r["traditional_hi_sigma"] for r in rows if r["gear"] == gear]
    print(f"idler {gear}: sensitive HI median {np.median(s):6.2f} σ, "
          f"traditional {np.median(tr):6.2f} σ")

# %% plot (skipped without matplotlib)
try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("matplotlib not installed: no plot")
else:
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6))
    a1.plot(np.arange(sa.size) / sa.size, sa, lw=0.6)
    a1.set(xlabel="idler angle (rev)", ylabel="SA (V)", title=f"{faulty.name}: idler SA")
    for gear in ("z24", "z48"):
        s = [r["sensitive_hi_sigma"] for r in rows if r["gear"] == gear]
        a2.plot(s, "o-", label=f"sensitive HI, {gear}")
    a2.axhline(3, color="grey", ls="--", lw=0.8)
    a2.set(xlabel="block", ylabel="HI (σ)", title="sensitive HI per block")
    a2.legend()
    fig.tight_layout()
    out = plot_to or "phm09_hi.png"
    fig.savefig(out, dpi=120)
    print(f"plot: {out}")
