"""brachium: a muscle-driven human elbow simulator.

Hill-type muscle-tendon complexes on a rapier rigid-body arm, Biodex
dynamometer protocols, calibration to measured torque and a discrepancy
workflow that names the physiological effect a model is missing. This
package is the Rust library's Python API (PyO3 + numpy); units are SI
(m, N, s, rad) and every name carries its unit.

Quick start::

    import numpy as np, brachium
    arm = brachium.Model.arm26()
    geo = arm.geometry(np.radians([30.0, 90.0]))          # lengths, lever arms
    iso = brachium.isometric(arm, np.radians([60, 90]), "flexors=1")
    sim = brachium.Simulation(arm, mode="free", elbow_rad=0.5)
    obs = sim.step(np.full(7, 0.2), n_steps=20)           # 10 ms at 0.5 ms

With gymnasium installed, ``import brachium`` registers ``brachium/Elbow-v0``
(see :mod:`brachium.envs`).
"""

from . import _native
from ._native import (
    BrachiumError,
    Model,
    Simulation,
    SimulationBatch,
    __version__,
    builtin_session,
    calibrate,
    discover,
    hidden_effects,
    isokinetic,
    isometric,
    run_protocol,
    synth_session,
)

# Geometry tables cached on disk are keyed on this module's file, so a
# rebuilt package never reads a table an older build wrote.
_native._set_code_file(_native.__file__)

try:  # the Gymnasium environment, when gymnasium is installed
    from .envs import register_envs as _register_envs
except ImportError:  # pragma: no cover - gymnasium is optional
    pass
else:
    _register_envs()

__all__ = [
    "BrachiumError",
    "Model",
    "Simulation",
    "SimulationBatch",
    "__version__",
    "builtin_session",
    "calibrate",
    "discover",
    "hidden_effects",
    "isokinetic",
    "isometric",
    "run_protocol",
    "synth_session",
]
