"""Shared fixtures of the Python tests: the repository's paths and the arm26 model."""

from pathlib import Path

import pytest

import brachium

REPO = Path(__file__).resolve().parents[2]
FIXTURES = REPO / "tests" / "fixtures"


@pytest.fixture(scope="session")
def arm26() -> brachium.Model:
    return brachium.Model.arm26()
