"""Fixtures shared by every kind of test; the functions they share live in support/."""

from __future__ import annotations

import itertools
import os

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


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """With CI=true a skip fails the test: CI installs every engine, the browser and the
    test extras, so a skip there can only hide a broken setup or a check that did not
    run."""
    outcome = yield
    report = outcome.get_result()
    if os.environ.get("CI") == "true" and report.skipped and not hasattr(report, "wasxfail"):
        reason = report.longrepr[2] if isinstance(report.longrepr, tuple) else report.longrepr
        report.outcome = "failed"
        report.longrepr = f"CI=true: a skip is a failure here ({reason})"
