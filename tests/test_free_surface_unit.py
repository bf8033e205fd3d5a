"""benchmarks/free_surface.py's wall gap (docs/engine.md 7, "The fluid's contact with the
wall") against placements whose answer is known: particles on circles of known radius."""
from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

_spec = importlib.util.spec_from_file_location(
    "free_surface", Path(__file__).resolve().parents[1] / "benchmarks" / "free_surface.py")
free_surface = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(free_surface)


def _ring(radius: float, angles_deg: np.ndarray, x: np.ndarray) -> np.ndarray:
    a = np.radians(angles_deg)
    X, A = np.meshgrid(x, a, indexing="ij")
    return np.column_stack([X.ravel(), radius * np.sin(A).ravel(), -radius * np.cos(A).ravel()])


def test_wall_gap_is_the_boundary_radius_less_the_outermost_particles_by_sector():
    """Particles on a circle 1.5 mm inside R = 20 mm below the axis and 3 mm inside it on the
    right side (+y), with an inner circle that must not count: each sector reads its own gap to
    1e-12 m, and a sector without particles reads NaN."""
    R, x = 0.02, np.linspace(0.0, 0.095, 20)
    bottom = _ring(R - 0.0015, np.arange(-40.0, 41.0, 5.0), x)
    side = _ring(R - 0.003, np.arange(50.0, 71.0, 5.0), x)
    inner = _ring(R - 0.008, np.arange(-90.0, 91.0, 5.0), x)
    gaps = free_surface.wall_gap_by_angle(np.vstack([bottom, side, inner]),
                                          np.arange(0.0, 0.1001, 0.016), R)
    assert gaps[0] == pytest.approx(0.0015, abs=1e-12)
    assert gaps[-30] == pytest.approx(0.0015, abs=1e-12)
    assert gaps[60] == pytest.approx(0.003, abs=1e-12)
    assert gaps[-60] == pytest.approx(0.008, abs=1e-12)   # only the inner circle there
    assert np.isnan(free_surface.wall_gap_by_angle(bottom, np.arange(0.0, 0.1001, 0.016), R)[90])
