"""Shared fixtures: data files on disk under tests/fixtures."""

from __future__ import annotations

from pathlib import Path

import pytest

FIXTURES = Path(__file__).parent / "fixtures"


@pytest.fixture
def fixtures() -> Path:
    return FIXTURES


# Shared two-core machines are often loaded: slow input generation and slow examples are not
# failures of the laws under test.
from hypothesis import HealthCheck, settings  # noqa: E402

settings.register_profile("cdi", suppress_health_check=[HealthCheck.too_slow], deadline=None)
settings.load_profile("cdi")
