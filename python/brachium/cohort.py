"""Calibrate and discover on many subjects, serially or as Ray tasks.

One subject is one self-contained job: :func:`subject_job` writes the
subject's synthetic session into a temporary directory on whichever machine
runs it (or reads a session from a path every worker can see), calibrates,
optionally runs the discrepancy workflow, and returns plain dicts. Nothing
is shared between jobs, so the same call runs in a loop, on a local
``ray.init(num_cpus=2)`` or on a Ray cluster (``ray.init(address="auto")``)
unchanged, and gives the same numbers in each (brachium is deterministic:
same inputs and seed, same bytes).

Example::

    import ray
    from brachium import cohort
    jobs = [cohort.Subject(effect="strength", seed=s) for s in range(1, 5)]
    ray.init(num_cpus=2)
    results = cohort.run(jobs, use_ray=True, discover=True)
"""

from __future__ import annotations

import dataclasses
import tempfile
from pathlib import Path
from typing import Any, Sequence

from . import _native

# Fields of a discovery result that depend on the machine, not on the data.
_MACHINE_DEPENDENT = ("timings",)


@dataclasses.dataclass(frozen=True)
class Subject:
    """One subject: a synthetic one (``effect``, ``seed``, ``noise_nm``, as
    ``brachium synth-session``) or a measured ``session`` directory."""

    effect: str = "none"
    seed: int = 1
    noise_nm: float = 0.3
    session: str | None = None
    trials: tuple[str, ...] = ()
    """Sidecar file names to use (all when empty)."""


def subject_job(
    subject: Subject,
    config_text: str | None = None,
    discover: bool = False,
    discover_options: dict[str, int] | None = None,
) -> dict[str, Any]:
    """Calibrate (and with ``discover``, run discovery on) one subject.

    ``config_text``: a brachium-calibration/1 file's text for the
    calibration (default: seed 003's parameter set); discovery calibrates
    its own baseline set, as ``brachium discover`` without ``--config``. Returns ``{"subject", "calibration", "discovery"}``
    with the machine-dependent timings removed from the discovery result.
    """
    with tempfile.TemporaryDirectory(prefix="brachium-subject-") as tmp:
        tmp_path = Path(tmp)
        if subject.session is None:
            session_dir = tmp_path / "session"
            _native.synth_session(session_dir, effect=subject.effect, seed=subject.seed, noise_nm=subject.noise_nm)
        else:
            session_dir = Path(subject.session)
        session: Any = [session_dir / t for t in subject.trials] if subject.trials else session_dir
        config = None
        if config_text is not None:
            config = tmp_path / "calibration.toml"
            config.write_text(config_text)
        out: dict[str, Any] = {"subject": dataclasses.asdict(subject)}
        out["calibration"] = _native.calibrate(session, config=config)
        if discover:
            d = _native.discover(session, **(discover_options or {}))
            for key in _MACHINE_DEPENDENT:
                d.pop(key, None)
            out["discovery"] = d
        return out


def run(
    subjects: Sequence[Subject],
    *,
    use_ray: bool = False,
    config_text: str | None = None,
    discover: bool = False,
    discover_options: dict[str, int] | None = None,
) -> list[dict[str, Any]]:
    """:func:`subject_job` for every subject, in order: in this process, or
    as one Ray task per subject (Ray must be initialised; each task asks
    for one CPU)."""
    if not use_ray:
        return [subject_job(s, config_text, discover, discover_options) for s in subjects]
    import ray

    if not ray.is_initialized():
        raise RuntimeError("use_ray=True needs ray.init(...) first (e.g. ray.init(num_cpus=2), or ray.init(address='auto') on a cluster)")
    task = ray.remote(num_cpus=1)(subject_job)
    return ray.get([task.remote(s, config_text, discover, discover_options) for s in subjects])
