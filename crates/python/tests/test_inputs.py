"""NumPy input handling (non-contiguous views, float32, lists) and errors on bad input."""

from __future__ import annotations

import numpy as np
import pytest

import gearlab
from conftest import PHM, PHM_RIG


def tone(n=4096, orders=(5, 16, 32)):
    i = np.arange(n)
    return sum(np.cos(2 * np.pi * k * i / n + k) / k for k in orders)


def test_non_contiguous_and_float32_views_give_the_same_result():
    sa = tone()
    ref = gearlab.difference(sa, 16)
    wide = np.zeros((2, sa.size * 2))
    wide[0, ::2] = sa
    view = wide[0, ::2]
    assert not view.flags["C_CONTIGUOUS"]
    np.testing.assert_array_equal(gearlab.difference(view, 16), ref)
    np.testing.assert_array_equal(gearlab.difference(list(sa), 16), ref)
    f32 = sa.astype(np.float32)
    np.testing.assert_array_equal(
        gearlab.difference(f32, 16), gearlab.difference(f32.astype(np.float64), 16)
    )
    # Fortran-ordered 2-D: rows are still rows
    m = np.asfortranarray(np.vstack([sa, 2 * sa]))
    out = gearlab.difference(m, 16)
    np.testing.assert_array_equal(out[1], gearlab.difference(2 * sa, 16))
    cm = gearlab.condition_metrics(view, 16)
    assert cm["rms"] == gearlab.condition_metrics(sa, 16)["rms"]


def test_nan_is_refused_with_the_index():
    sa = tone()
    sa[123] = np.nan
    with pytest.raises(ValueError, match="sample 123"):
        gearlab.difference(sa, 16)
    with pytest.raises(ValueError, match="sample 123"):
        gearlab.condition_metrics(sa, 16)
    with pytest.raises(ValueError, match="sample 123"):
        gearlab.tsa(sa, 1000.0, [0.0, 1.0, 2.0, 3.0])
    t = tone()
    t[7] = np.inf
    with pytest.raises(ValueError, match="sample 7"):
        gearlab.tach_pulses(t, 1000.0)


def test_bad_arguments_raise_value_error():
    with pytest.raises(ValueError, match="1-D or 2-D"):
        gearlab.envelope(np.zeros((2, 2, 2)))
    with pytest.raises(ValueError, match="1-D"):
        gearlab.tach_pulses(np.zeros((3, 3)), 1000.0)
    with pytest.raises(ValueError, match="fs_hz"):
        gearlab.tach_pulses(np.zeros(100), -1.0)
    with pytest.raises(ValueError, match="pulse"):
        gearlab.tach_pulses(np.ones(100), 1000.0)  # no pulses in a constant signal
    with pytest.raises(ValueError, match="not after pulse"):
        gearlab.tsa(tone(), 1000.0, [0.0, 2.0, 1.0])
    with pytest.raises(ValueError, match="teeth"):
        gearlab.difference(tone(), "sixteen")
    with pytest.raises(ValueError, match="unknown fault"):
        gearlab.stiffness(fault="XX9", points=64)
    with pytest.raises(ValueError):
        gearlab.difference(np.array(["a", "b"]), 16)


def test_missing_files_raise_os_error(tmp_path):
    with pytest.raises(OSError, match="nope.txt"):
        gearlab.read(tmp_path / "nope.txt", rig=PHM_RIG)
    with pytest.raises(OSError, match="nope.toml"):
        gearlab.read(PHM / "helical1_30hz_High_1_clip.zip", rig=tmp_path / "nope.toml")
    with pytest.raises(OSError):
        gearlab.HealthModel.load(tmp_path / "model.json")
    with pytest.raises(OSError):
        gearlab.stiffness(config=tmp_path / "none.toml")
    with pytest.raises(ValueError, match="rig= is needed"):
        gearlab.read(PHM / "helical1_30hz_High_1_clip.zip")


def test_a_bad_config_raises_value_error_naming_it(tmp_path):
    cfg = tmp_path / "bad.toml"
    cfg.write_text("[gear]\nteeth_pinion = 18\n")
    with pytest.raises(ValueError, match="bad.toml"):
        gearlab.stiffness(config=cfg)
