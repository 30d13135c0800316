"""Order tracking from Python against `gearlab analyze` on the PHM09 clips: pulses, SA (to
1e-9 relative), blocks, residual / difference / envelope, and the speed."""

from __future__ import annotations

import csv

import numpy as np
import pytest

import gearlab
from conftest import PHM, PHM_RIG

CLIP = PHM / "helical2_30hz_High_1_clip.zip"
IDLER_RATIO = 1.0 / 3.0  # configs/phm09-helical.toml: 16/48
FS = 66666.67


def rel_close(a, b, rtol=1e-9):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape, (a.shape, b.shape)
    scale = max(np.max(np.abs(b)), 1e-300)
    err = np.max(np.abs(a - b)) / scale
    assert err <= rtol, f"max relative error {err:.3e} > {rtol:.0e}"


@pytest.fixture(scope="module")
def cli_idler(cli, tmp_path_factory):
    out = tmp_path_factory.mktemp("analyze")
    rep = cli("analyze", "--rig", PHM_RIG, "--shaft", "idler", "--revs-per-block", "2",
              CLIP, "--out", out)
    (entry,) = rep["files"]
    d = out / CLIP.stem
    blocks_csv = d / "blocks.csv"
    with open(blocks_csv) as f:
        rows = list(csv.reader(f))
    blocks = np.array([[float(v) for v in r[1:]] for r in rows[1:]]).T
    return entry, d, blocks


@pytest.fixture(scope="module")
def clip():
    return gearlab.read(CLIP, rig=PHM_RIG)


def test_read_gives_the_rig_channels(clip):
    assert clip["fs_hz"] == pytest.approx(FS)
    assert set(clip["channels"]) == {"input_side", "output_side"}
    assert clip["tach"] is not None and clip["tach"].dtype == np.float64
    assert clip["tach"].shape == clip["channels"]["input_side"].shape
    assert clip["meta"]["rig"]["tach"]["pulses_per_rev"] == 10


def test_tsa_equals_the_cli_sa_and_blocks(clip, cli_idler):
    entry, d, cli_blocks = cli_idler
    p = gearlab.tach_pulses(clip["tach"], clip["fs_hz"])
    # the CLI's mean idler speed is (pulses − 1) / 10 · (16/48) / span
    speed = (len(p) - 1) / 10 * IDLER_RATIO / (p[-1] - p[0])
    assert speed == pytest.approx(entry["speed_hz"], rel=1e-12)
    x = clip["channels"]["input_side"]
    sa = gearlab.tsa(x, clip["fs_hz"], p, pulses_per_rev=10, ratio_to_tach=IDLER_RATIO)
    assert sa.ndim == 1 and sa.size == entry["samples_per_rev"]
    rel_close(sa, np.load(d / "sa.npy"))
    blocks = gearlab.tsa(x, clip["fs_hz"], p, pulses_per_rev=10, ratio_to_tach=IDLER_RATIO,
                         revs_per_block=2)
    assert blocks.shape == (entry["blocks"], entry["samples_per_rev"])
    rel_close(blocks, cli_blocks)


def test_derived_signals_equal_the_cli(cli_idler):
    _, d, _ = cli_idler
    sa = np.load(d / "sa.npy")
    teeth = [48, 24]  # the idler's gears
    rel_close(gearlab.residual(sa, teeth), np.load(d / "residual.npy"))
    diff = gearlab.difference(sa, teeth)
    rel_close(diff, np.load(d / "difference.npy"))
    rel_close(gearlab.envelope(diff), np.load(d / "envelope.npy"))
    # regular + difference = SA without DC (the two partition the non-DC orders)
    rel_close(gearlab.regular(sa, teeth) + diff, sa - sa.mean(), rtol=1e-12)


def test_analyze_equals_the_cli(cli_idler):
    entry, d, cli_blocks = cli_idler
    a = gearlab.analyze(CLIP, rig=PHM_RIG, shaft="idler", revs_per_block=2)
    assert a["revolutions"] == entry["revolutions"]
    assert a["samples_per_rev"] == entry["samples_per_rev"]
    assert a["speed_hz"] == entry["speed_hz"]
    rel_close(a["sa"], np.load(d / "sa.npy"))
    rel_close(a["spectrum"], np.load(d / "spectrum.npy"))
    rel_close(a["blocks"], cli_blocks)


def test_two_d_input_is_processed_per_row(cli_idler):
    _, _, blocks = cli_idler
    d2 = gearlab.difference(blocks, [48, 24])
    assert d2.shape == blocks.shape
    rel_close(d2[1], gearlab.difference(blocks[1], [48, 24]), rtol=0)


def test_tachorpm_on_a_constant_speed_train():
    # Reference: a 0/5 V pulse train at exactly 25 rev/s, 4 pulses/rev, 10 kHz: 1500 rpm
    # between the first and the last pulse.
    fs, f, ppr = 10_000.0, 25.0, 4
    i = np.arange(20_000)
    tach = np.where(i % 100 < 30, 5.0, 0.0)  # a pulse every 100 samples: 100 pulses/s
    rpm, tt = gearlab.tachorpm(tach, fs, pulses_per_rev=ppr)
    assert rpm.shape == tach.shape and tt[1] == pytest.approx(1 / fs)
    assert np.allclose(rpm[100:-100], 60 * f, rtol=1e-9)


def test_tachorpm_mean_matches_the_cli_speed(clip, cli_idler):
    entry, _, _ = cli_idler
    rpm, t = gearlab.tachorpm(clip["tach"], clip["fs_hz"], pulses_per_rev=10)
    p = gearlab.tach_pulses(clip["tach"], clip["fs_hz"])
    inside = (t >= p[0]) & (t <= p[-1])
    # input-shaft speed ×(16/48) = idler speed; PCHIP's mean derivative over the span
    assert rpm[inside].mean() / 60 * IDLER_RATIO == pytest.approx(entry["speed_hz"], rel=2e-3)
