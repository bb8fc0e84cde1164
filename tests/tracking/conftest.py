"""Fixtures for the tracking tests: small synthetic runs, rendered once per session."""

from __future__ import annotations

import pytest

pytest.importorskip("cv2")

from tracking_support import Rendered, render  # noqa: E402


@pytest.fixture(scope="session")
def rendered(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Rendered]:
    """Four trajectories at the paper's 10 Hz, through H.264 video files."""
    tmp = tmp_path_factory.mktemp("videos")
    return {kind: render(tmp, kind) for kind in ("undulate", "circle", "spin", "wander")}
