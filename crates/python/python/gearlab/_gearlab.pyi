"""Type stubs of the compiled module gearlab._gearlab (float64 NumPy arrays, SI units)."""

from __future__ import annotations

import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, TypedDict, Union

import numpy as np
import numpy.typing as npt

__version__: str

PathLike = Union[str, os.PathLike[str]]
ArrayLike = npt.ArrayLike
F64 = npt.NDArray[np.float64]

class Signals(TypedDict):
    """A record: sampling rate (Hz), channels by name, tachometer, metadata."""

    fs_hz: float
    channels: Dict[str, F64]
    tach: Optional[F64]
    meta: Dict[str, Any]

class Analysis(TypedDict):
    sa: F64
    residual: F64
    difference: F64
    envelope: F64
    spectrum: F64
    blocks: F64
    shaft: str
    channel: str
    speed_hz: float
    speed_min_hz: float
    speed_max_hz: float
    samples_per_rev: int
    revolutions: int
    anti_alias_cutoff_hz: Optional[float]

class Stiffness(TypedDict):
    angle_rad: F64
    mesh_cycles: F64
    gms_n_per_m: F64
    pairs_in_contact: F64
    contact_length_m: F64
    load_centre_m: F64
    excitation_m: F64
    state: str
    iso6336_mean_n_per_m: float
    contact_ratio_total: float

class Baseline(TypedDict):
    residual_variance: float
    envelope_variance: float

def simulate(
    config: Optional[PathLike] = None,
    fault: str = "healthy",
    speed_rps: Optional[float] = 45.0,
    seconds: Optional[float] = 1.0,
    seed: Optional[int] = 0,
    catalogue: Optional[PathLike] = None,
    transient_s: Optional[float] = None,
) -> Signals:
    """Simulates one record (channels in g, tach in V, speed in rev/s, durations in s)."""

def read(path: PathLike, rig: Optional[PathLike] = None) -> Signals:
    """Reads a measured file with a rig TOML (None only for a gearlab record .json)."""

def analyze(
    path: PathLike,
    rig: Optional[PathLike] = None,
    shaft: Optional[str] = None,
    channel: Optional[str] = None,
    revs_per_block: Optional[int] = None,
    samples_per_rev: Optional[int] = None,
) -> Analysis:
    """The order-tracking chain of `gearlab analyze` on one file."""

def image_periods(ratio_to_tach: float, other_ratios: Sequence[float]) -> List[int]: ...
def tach_pulses(
    tach: ArrayLike, fs_hz: float, threshold: Optional[float] = None, hysteresis: float = 0.1
) -> F64:
    """Pulse times (s) of a tachometer signal sampled at fs_hz (Hz)."""

def tachorpm(
    tach: ArrayLike,
    fs_hz: float,
    pulses_per_rev: int = 1,
    threshold: Optional[float] = None,
    hysteresis: float = 0.1,
) -> Tuple[F64, F64]:
    """(rpm, t): tachometer-shaft speed (rev/min) at every sample time t (s)."""

def tsa(
    x: ArrayLike,
    fs_hz: float,
    pulse_times_s: ArrayLike,
    pulses_per_rev: int = 1,
    samples_per_rev: Optional[int] = None,
    revs_per_block: Optional[int] = None,
    ratio_to_tach: float = 1.0,
    anti_alias: bool = True,
) -> F64:
    """Synchronous average: 1-D over every whole revolution, 2-D (blocks × samples) with
    revs_per_block."""

def regular(
    sa: ArrayLike, teeth: Union[int, Sequence[int]], sidebands: int = 2, shaft_orders: int = 7
) -> F64:
    """Regular signal (shaft orders, gearmesh harmonics and sidebands) of SA(s)."""

def residual(sa: ArrayLike, teeth: Union[int, Sequence[int]]) -> F64:
    """SA(s) without the gearmesh harmonics."""

def difference(
    sa: ArrayLike, teeth: Union[int, Sequence[int]], sidebands: int = 2, shaft_orders: int = 7
) -> F64:
    """SA(s) without the regular signal."""

def envelope(x: ArrayLike) -> F64:
    """Hilbert envelope of periodic signal(s)."""

def condition_metrics(
    sa: ArrayLike,
    teeth: int,
    shaft_teeth: Optional[Sequence[int]] = None,
    bandwidth_orders: Optional[int] = None,
    segment_width_orders: Optional[int] = None,
    sidebands_removed: int = 2,
    difference_sidebands: int = 2,
    difference_shaft_orders: int = 7,
    baseline: Optional[Baseline] = None,
    all_features: bool = False,
) -> Dict[str, Any]:
    """Features of an SA ({name: float}) or of SAs by row ({name: array})."""

def stiffness(
    config: Optional[PathLike] = None,
    fault: str = "healthy",
    catalogue: Optional[PathLike] = None,
    points: Optional[int] = None,
) -> Stiffness:
    """Mesh stiffness (N/m) over one gear revolution."""

def run_campaign(config: Optional[PathLike], out: PathLike) -> Dict[str, Any]:
    """Runs a campaign TOML (None: the embedded paper campaign) into `out`; tables written."""

def diagnose_recordings(
    models: Sequence[HealthModel],
    data: Union[PathLike, Sequence[PathLike], None] = None,
    manifest: Optional[PathLike] = None,
    rig: Optional[PathLike] = None,
) -> List[Dict[str, Any]]:
    """One verdict per recording from one model per channel (`gearlab score --model A --model B`)."""

def evaluate_manifest(
    manifest: PathLike,
    rig: PathLike,
    shaft: Optional[str] = None,
    gear: Optional[int] = None,
    channels: Optional[Sequence[str]] = None,
    hi: str = "sensitive",
    revs_per_block: int = 4,
    bandwidth_orders: Optional[int] = None,
    calibration: str = "leave-one-out",
    test_fraction: float = 0.1,
    seed: int = 0,
) -> Dict[str, Any]:
    """`gearlab evaluate --manifest`: the dict it writes to `OUT/evaluation.json`."""

class HealthModel:
    """Fitted traditional and sensitive HIs per gear, in the `gearlab fit` JSON format."""

    @staticmethod
    def fit(
        healthy: Union[PathLike, Sequence[PathLike], None] = None,
        rig: Optional[PathLike] = None,
        channel: Optional[str] = None,
        shafts: Optional[Sequence[str]] = None,
        revs_per_block: int = 4,
        calibration: str = "leave-one-out",
        bandwidth_orders: Optional[int] = None,
        manifest: Optional[PathLike] = None,
    ) -> HealthModel:
        """Fit on healthy files or a manifest (`path,condition`); `rig` is required."""
    @staticmethod
    def fit_sa(
        sa: ArrayLike,
        teeth: int,
        shaft_teeth: Optional[Sequence[int]] = None,
        bandwidth_orders: Optional[int] = None,
        calibration: str = "leave-one-out",
        groups: Optional[Sequence[str]] = None,
        rig: str = "arrays",
        shaft: str = "shaft",
        speed_hz: Optional[float] = None,
        condition: str = "default",
        image_periods: Optional[Sequence[int]] = None,
    ) -> HealthModel: ...
    @staticmethod
    def load(path: PathLike) -> HealthModel: ...
    @staticmethod
    def from_json(text: str) -> HealthModel: ...
    def save(self, path: PathLike) -> None: ...
    def to_json(self) -> str: ...
    def score(
        self,
        data: Union[PathLike, Sequence[PathLike], ArrayLike],
        shaft: Optional[str] = None,
        gear: Optional[str] = None,
        rig: Optional[PathLike] = None,
        all_features: bool = False,
    ) -> List[Dict[str, Any]]:
        """One dict per block and gear, HIs in σ of the model's calibration."""
    def diagnose(
        self,
        data: Union[PathLike, Sequence[PathLike], None] = None,
        manifest: Optional[PathLike] = None,
        rig: Optional[PathLike] = None,
    ) -> List[Dict[str, Any]]:
        """One alarm/localisation dict per file, as `gearlab score --json` `localisation`."""
    def baseline(self, shaft: Optional[str] = None, gear: Optional[str] = None) -> Optional[Baseline]: ...
    @property
    def gears(self) -> List[Dict[str, Any]]: ...
    @property
    def models(self) -> List[Dict[str, Any]]: ...
    @property
    def provenance(self) -> Any: ...
