"""Fixtures for the tracking tests: small synthetic runs, rendered once per session."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def rendered(tmp_path_factory: pytest.TempPathFactory) -> dict:
    """Four trajectories at the paper's 10 Hz, through H.264 video files (needs OpenCV)."""
    pytest.importorskip("cv2")
    from tracking_support import render

    tmp = tmp_path_factory.mktemp("videos")
    return {kind: render(tmp, kind) for kind in ("undulate", "circle", "spin", "wander")}
