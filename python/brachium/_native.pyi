"""Type stubs of brachium's extension module (SI units: m, N, s, rad)."""

from os import PathLike
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import numpy.typing as npt

__version__: str

_Path = str | PathLike[str]
_Levels = str | Sequence[float] | npt.NDArray[np.float64]
TrialDict = dict[str, Any]
"""A trial's series: name, mtc_names, time_s, elbow_rad, elbow_speed_rad_s,
torque_nm, mtc_torque_nm (rows,), excitation, activation, force_n, length_m,
fiber_length_m, lever_arm_m (rows × MTCs), measured {column: (rows,)}."""

class BrachiumError(ValueError):
    """An error brachium reports, naming the file or argument, the field, the problem and the fix."""

class Model:
    """A brachium model (immutable; simulations share it)."""

    @staticmethod
    def load(path: _Path) -> Model:
        """Load a model directory (DIR/model.toml and its URDF) or a model file."""
    @staticmethod
    def arm26() -> Model:
        """The shipped arm26 model (TRIlong, TRIlat, TRImed, BIClong, BICshort, BRA, BRD)."""
    @property
    def name(self) -> str: ...
    @property
    def mtc_names(self) -> list[str]:
        """MTC names in model order: the order of every per-MTC array."""
    @property
    def mtc_groups(self) -> list[list[str]]: ...
    @property
    def max_isometric_force_n(self) -> list[float]: ...
    @property
    def optimal_fiber_length_m(self) -> list[float]: ...
    @property
    def tendon_slack_length_m(self) -> list[float]: ...
    @property
    def coordinate_names(self) -> list[str]: ...
    @property
    def elbow_range_rad(self) -> list[float]: ...
    def geometry(self, elbow_rad: npt.NDArray[np.float64], shoulder_rad: float = 0.0, opensim46_lengths: bool = False) -> dict[str, npt.NDArray[np.float64]]:
        """MTC lengths and elbow lever arms: elbow_rad (n,), length_m and lever_arm_m (n × MTCs)."""

class Simulation:
    """One arm stepped with excitations; mode free, isometric, isotonic or isokinetic.

    Observation: [elbow_rad, elbow_speed_rad_s, activation × MTCs,
    force / F_max × MTCs, length_m × MTCs, dynamometer_torque_nm].
    """

    def __init__(
        self,
        model: Model,
        mode: str = "free",
        elbow_rad: float = 1.0,
        to_rad: float | None = None,
        speed_rad_s: float = 0.0,
        load_nm: float = 0.0,
        shoulder_rad: float = 0.0,
        dt_s: float = 5e-4,
        gravity: bool = True,
        gravity_correction: bool = True,
        muscle_model: str | None = None,
        excitations: npt.NDArray[np.float64] | None = None,
        coupling: str = "trapezoidal",
        exclude: Sequence[str] = (),
    ) -> None: ...
    def reset(self, elbow_rad: float, speed_rad_s: float = 0.0, excitations: npt.NDArray[np.float64] | None = None) -> npt.NDArray[np.float64]: ...
    def step(self, excitations: npt.NDArray[np.float64], n_steps: int = 1) -> npt.NDArray[np.float64]: ...
    def observe(self) -> npt.NDArray[np.float64]: ...
    def state(self) -> dict[str, Any]:
        """time_s, elbow_rad, elbow_speed_rad_s, excitation, activation, force_n, length_m,
        fiber_length_m, lever_arm_m (per MTC), mtc_torque_nm, gravity_torque_nm, dynamometer_torque_nm."""
    @property
    def time_s(self) -> float: ...
    @property
    def dt_s(self) -> float: ...
    @property
    def observation_size(self) -> int: ...

class SimulationBatch:
    """num_envs arms of one setup stepped in parallel (GIL released)."""

    def __init__(
        self,
        model: Model,
        num_envs: int,
        mode: str = "free",
        elbow_rad: float = 1.0,
        to_rad: float | None = None,
        speed_rad_s: float = 0.0,
        load_nm: float = 0.0,
        shoulder_rad: float = 0.0,
        dt_s: float = 5e-4,
        gravity: bool = True,
        gravity_correction: bool = True,
        muscle_model: str | None = None,
        coupling: str = "trapezoidal",
        exclude: Sequence[str] = (),
    ) -> None: ...
    def reset(self, indices: Sequence[int], elbow_rad: npt.NDArray[np.float64], speed_rad_s: npt.NDArray[np.float64]) -> None: ...
    def step(self, excitations: npt.NDArray[np.float64], n_steps: int = 1) -> npt.NDArray[np.float64]:
        """excitations (envs × MTCs) held for n_steps; observations (envs × size)."""
    def observe(self) -> npt.NDArray[np.float64]: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def observation_size(self) -> int: ...
    @property
    def dt_s(self) -> float: ...

def isometric(
    model: Model,
    elbow_rad: npt.NDArray[np.float64],
    levels_spec: _Levels | None = None,
    hold_s: float = 0.5,
    as_activation: bool = True,
    shoulder_rad: float = 0.0,
    dt_s: float = 5e-4,
    muscle_model: str | None = None,
    exclude: Sequence[str] = (),
) -> dict[str, Any]:
    """Steady isometric torque per angle: elbow_rad, mtc_torque_nm, torque_nm (n,), force_n (n × MTCs)."""

def isokinetic(
    model: Model,
    from_rad: float,
    to_rad: float,
    speed_rad_s: float,
    levels_spec: _Levels | None = None,
    as_activation: bool = True,
    preactivate_s: float = 0.3,
    ramp_s: float = 0.0,
    driven: bool = False,
    shoulder_rad: float = 0.0,
    dt_s: float = 5e-4,
    record_every: int = 10,
    muscle_model: str | None = None,
    exclude: Sequence[str] = (),
) -> TrialDict: ...
def builtin_session(model: Model, seed: int = 1) -> list[TrialDict]: ...
def run_protocol(protocol: _Path, model: Model | None = None) -> list[TrialDict]: ...
def hidden_effects() -> list[tuple[str, float, str]]:
    """(name, default value, meaning) of every effect synth_session can hide."""

def synth_session(out: _Path, effect: str = "none", seed: int = 7, noise_nm: float = 0.3, model: Model | None = None, force: bool = False) -> list[Path]: ...
def calibrate(session: _Path | Sequence[_Path], model: Model | None = None, config: _Path | None = None, out: _Path | None = None, force: bool = False) -> dict[str, Any]:
    """The calibration result (as calibration.json): estimates, trials, objective, ..."""

def discover(
    session: _Path | Sequence[_Path],
    model: Model | None = None,
    config: _Path | None = None,
    out: _Path | None = None,
    envelope: str = "sanger2007",
    force: bool = False,
    screened: int | None = None,
    max_effects: int | None = None,
    refine_evals: int | None = None,
) -> dict[str, Any]:
    """The discovery result (as discovery.json) plus answer_label ('history', 'none', 'delay or ...')."""

def _set_code_file(path: _Path) -> None: ...
