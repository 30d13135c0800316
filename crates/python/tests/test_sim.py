"""Simulation, mesh stiffness and reading records against `gearlab simulate` / `gearlab
stiffness` / the simulated fixtures (bit-exact: the same code on the same input)."""

from __future__ import annotations

import csv

import numpy as np
import pytest

import gearlab
from conftest import SIM


def test_simulate_equals_gearlab_simulate(cli, tmp_path):
    args = dict(fault="BT3", speed_rps=45.0, seconds=0.05, seed=7, transient_s=0.05)
    rep = cli("simulate", "--fault", "BT3", "--speed-rps", "45", "--seconds", "0.05",
              "--seed", "7", "--transient-s", "0.05", "--plot", "none", "--out", tmp_path,
              "--stem", "r")
    rec = gearlab.simulate(**args)
    assert rec["fs_hz"] == rep["fs_hz"]
    assert rec["meta"]["config_hash"] == rep["config_hash"]
    for name in ("vertical", "horizontal", "axial"):
        np.testing.assert_array_equal(rec["channels"][name], np.load(tmp_path / f"r.{name}.npy"))
    np.testing.assert_array_equal(rec["tach"], np.load(tmp_path / "r.tach.npy"))
    np.testing.assert_array_equal(rec["meta"]["pulse_times_s"], np.load(tmp_path / "r.pulses.npy"))
    np.testing.assert_array_equal(rec["meta"]["gms_n_per_m"], np.load(tmp_path / "r.gms.npy"))
    assert rec["meta"]["state"] == "BT3" and rec["meta"]["seed"] == 7
    assert rec["meta"]["units"]["vertical"] == "g"


def test_stiffness_equals_gearlab_stiffness(cli, tmp_path):
    cli("stiffness", "--fault", "BT3", "--points", "256", "--out", tmp_path)
    with open(tmp_path / "gms-BT3.csv") as f:
        rows = list(csv.reader(f))
    cols = dict(zip(rows[0], np.array([[float(v) for v in r] for r in rows[1:]]).T))
    s = gearlab.stiffness(fault="BT3", points=256)
    np.testing.assert_array_equal(s["gms_n_per_m"], cols["gms_n_per_m"])
    np.testing.assert_array_equal(s["angle_rad"], cols["theta_gear_rad"])
    np.testing.assert_array_equal(s["pairs_in_contact"], cols["pairs_in_contact"])
    assert s["state"] == "BT3"


def test_read_a_simulated_record():
    d = SIM / "sim_bt3_45"
    rec = gearlab.read(d / "record.json")
    np.testing.assert_array_equal(rec["channels"]["vertical"], np.load(d / "record.vertical.npy"))
    np.testing.assert_array_equal(rec["meta"]["pulse_times_s"], np.load(d / "record.pulses.npy"))
    assert rec["fs_hz"] == 50_000.0


def test_a_record_shorter_than_one_gear_revolution_warns():
    # 0.5 s at 0.5 rps: 0.129 revolutions of the gear shaft (input × 18/35)
    with pytest.warns(UserWarning, match="0.129 revolutions of the gear shaft"):
        gearlab.simulate(speed_rps=0.5, seconds=0.5)
