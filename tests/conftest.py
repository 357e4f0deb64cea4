"""Shared fixtures: the shipped skier and the MyoSuite reference models (if present)."""

from __future__ import annotations

import pytest

import skier_pin as sp
from skier_pin.build import find_reference
from skier_pin.errors import ReferenceDataError


@pytest.fixture(scope="session")
def skier() -> sp.SkierModel:
    return sp.load_skier()


@pytest.fixture(scope="session")
def reference():
    """Path of MyoSuite's myo_sim folder; tests that need it skip with the reason."""
    try:
        return find_reference()
    except ReferenceDataError as exc:  # CI has ../shared; a bare clone may not
        pytest.skip(f"reference models not available: {exc}")


@pytest.fixture(scope="session")
def mujoco_mod():
    return pytest.importorskip("mujoco", reason="mujoco (test extra) is needed for references")
