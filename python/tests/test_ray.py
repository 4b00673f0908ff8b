"""Scale-out on Ray: four synthetic subjects calibrated and discovered as
Ray tasks on a local two-CPU cluster give exactly the serial results."""

import os

import pytest

ray = pytest.importorskip("ray")

from brachium import cohort  # noqa: E402

# A short calibration (flexor and extensor strength) so the test stays quick;
# discovery with fewer candidates and refinement evaluations than the benchmark.
QUICK = """
format = "brachium-calibration/1"
calibrate = ["isometric_*_100", "isokinetic_*_100"]
validate = ["isometric_090_final"]
[annealing]
max_evals = 120
[refine]
max_evals = 40
[[parameters]]
name = "strength"
group = "flexors"
range = [0.5, 2.5]
relative = true
[[parameters]]
name = "strength"
group = "extensors"
range = [0.5, 2.5]
relative = true
"""
OPTIONS = {"screened": 2, "max_effects": 1, "refine_evals": 40}
SUBJECTS = [cohort.Subject(effect="strength", seed=1), cohort.Subject(effect="strength=0.8", seed=2), cohort.Subject(effect="none", seed=3), cohort.Subject(effect="torque_offset", seed=4)]


@pytest.fixture(scope="module")
def local_ray(tmp_path_factory):
    # Ray workers import from the driver's working directory: start them in an
    # empty one, so they import the installed package, not python/brachium's sources.
    here = os.getcwd()
    os.chdir(tmp_path_factory.mktemp("ray"))
    try:
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
        yield
    finally:
        ray.shutdown()
        os.chdir(here)


def test_ray_tasks_equal_the_serial_run(local_ray):
    serial = cohort.run(SUBJECTS, config_text=QUICK, discover=True, discover_options=OPTIONS)
    parallel = cohort.run(SUBJECTS, use_ray=True, config_text=QUICK, discover=True, discover_options=OPTIONS)
    assert parallel == serial
    # And the calibration found the hidden strengths (flexors × value, extensors × 1/value;
    # benchmark_subject's definition), within 10 % on this short calibration.
    for subject, result in zip(SUBJECTS, serial):
        value = {"strength": 1.25, "strength=0.8": 0.8}.get(subject.effect, 1.0)
        est = {e["label"]: e["value"] for e in result["calibration"]["estimates"]}
        assert est["strength[flexors]"] == pytest.approx(value, rel=0.10), (subject, est)
        assert est["strength[extensors]"] == pytest.approx(1.0 / value, rel=0.10), (subject, est)
        expected = "torque_offset" if subject.effect == "torque_offset" else "none"
        assert result["discovery"]["answer_label"] == expected, (subject, result["discovery"]["answer_label"])
