"""Fixtures shared by every kind of test; helper functions live in helpers.py."""

from __future__ import annotations

import itertools

import pytest

import bedload


@pytest.fixture
def run_scene(tmp_path):
    """run_scene(scene, **kw) -> Result, each call in a fresh directory of tmp_path;
    run_scene.last is the directory of the latest call (also when it raised)."""
    counter = itertools.count()

    def _run(scene, **kw):
        _run.last = tmp_path / f"run{next(counter):04d}"
        return bedload.run(scene, out=_run.last, **kw)

    _run.last = None
    return _run


@pytest.fixture(scope="session")
def run_scene_session(tmp_path_factory):
    """As run_scene, for session-scoped fixtures that share an expensive run."""
    counter = itertools.count()

    def _run(scene, **kw):
        out = tmp_path_factory.mktemp("shared") / f"run{next(counter):04d}"
        return bedload.run(scene, out=out, **kw)

    return _run
