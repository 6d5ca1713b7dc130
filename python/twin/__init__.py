"""The twin as a Python package: the simulated vision-guided peg-in-hole cell.

Every function is a binding over the Rust library (``twin._twin``); the names follow the
command line's words (``twin render``, ``twin recognize``, ``twin run``, ``twin dataset``,
``twin train``). See docs/python.md.
"""

from __future__ import annotations

from typing import Any, Optional

from ._twin import (  # noqa: F401  (the package's API)
    Batch,
    DatasetError,
    EnvError,
    Episode,
    FrameError,
    FuzzyArtmap,
    ModelError,
    PatternError,
    RenderError,
    RunError,
    Scene,
    SceneError,
    TwinError,
    __version__,
    dataset,
    load_frame,
    recognize,
    render,
    step_many,
)
from ._twin import run as _run

__all__ = [
    "Batch",
    "DatasetError",
    "EnvError",
    "Episode",
    "FrameError",
    "FuzzyArtmap",
    "ModelError",
    "PatternError",
    "RenderError",
    "RunError",
    "Scene",
    "SceneError",
    "TwinError",
    "dataset",
    "load_frame",
    "recognize",
    "render",
    "run",
    "step_many",
    "to_pandas",
]


def run(
    cycles: Optional[int] = None,
    seed: int = 1,
    scene: Optional[Scene] = None,
    protocol: Optional[str] = None,
    jobs: int = 1,
) -> Batch:
    """Runs a batch of assembly cycles as ``twin run`` does (18 chapter cycles by default).

    ``.rows`` is Table 1 (one dict per cycle, table1.csv's columns), ``.summary`` the
    summary and validation of table1.json, ``.write(dir)`` writes twin run's files, and
    ``to_pandas(batch)`` (or ``batch.to_pandas()``) gives a DataFrame when pandas is
    installed.
    """
    return _run(cycles=cycles, seed=seed, scene=scene, protocol=protocol, jobs=jobs)


def to_pandas(batch: Batch) -> Any:
    """Table 1 of ``batch`` as a pandas DataFrame (needs pandas)."""
    return batch.to_pandas()

try:  # The Gymnasium environment, when gymnasium is installed.
    from . import env as _env

    _env.register_envs()
except ImportError:  # pragma: no cover - gymnasium is optional
    pass
