"""Collision frequency and free path: from the native model's count, from the contacts of
the saved frames, from the touched flag."""

import numpy as np
import pytest

from bedload.analysis import analyze
from support.synthetic import D, FRAME, scene, times, tracks, write_result


def moving_pair(t):
    """Two grains side by side at y/d = 2.25 and 4.25, moving at 0.2 m/s."""
    return dict(x_unwrapped=np.array([[0.5], [2.5]]) * D + 0.2 * t,
                y=np.array([[2.25], [4.25]]) * D, vx=0.2)


def test_the_kernel_count_gives_the_exact_frequency_and_free_path(tmp_path):
    t = times(1.0)
    counts = np.zeros((2, t.size), np.int64)
    counts[0, ::5] = 2  # grain 0: two contacts begun every fifth frame; grain 1: none
    result = write_result(tmp_path / "r", scene(), t,
                          tracks(2, t.size, collisions=counts, **moving_pair(t)))
    a = analyze(result, t_from=0.0)
    c = a.collisions.set_index("y_over_d")
    assert a.collision_method == "kernel" and set(c["method"]) == {"kernel"}
    steps = t.size - 1
    starts = counts[0, 1:].sum()
    assert c.loc[2.25, "starts"] == starts
    assert c.loc[2.25, "collision_frequency"] == pytest.approx(starts / (steps * FRAME))
    assert c.loc[2.25, "free_path_over_d"] == pytest.approx(0.2 * steps * FRAME / D / starts)
    assert c.loc[4.25, "collision_frequency"] == 0.0 and np.isnan(c.loc[4.25, "free_path_over_d"])


def test_contacts_of_the_saved_frames_give_their_starts(tmp_path):
    t = times(0.1)
    present = [3, 4, 5, 10, 20, 21]  # frames with the pair in contact: starts at 3, 10, 20
    contacts = dict(t=t[present], i=np.zeros(6, np.int64), j=np.ones(6, np.int64),
                    fn=np.ones(6), fs=np.zeros(6), fx=np.ones(6), fy=np.zeros(6),
                    overlap=np.full(6, 1e-8))
    ncontact = np.zeros((2, t.size), np.int64)
    ncontact[:, present] = 1
    result = write_result(tmp_path / "r", scene(**{"output.contacts": True}), t,
                          tracks(2, t.size, ncontact=ncontact, touched=ncontact > 0,
                                 **moving_pair(t)), contacts=contacts)
    a = analyze(result, t_from=0.0)
    c = a.collisions.set_index("y_over_d")
    assert a.collision_method == "contacts"
    assert c.loc[2.25, "starts"] == 3 and c.loc[4.25, "starts"] == 3
    assert "lower bound" in a.record()["collisions"]["meaning"]


def test_without_contacts_the_touched_flag_gives_a_lower_bound(tmp_path):
    t = times(0.1)
    touched = np.zeros((2, t.size), bool)
    touched[0, [7, 8, 30]] = True  # contacts begun and ended between frames: 2 starts seen
    result = write_result(tmp_path / "r", scene(), t,
                          tracks(2, t.size, touched=touched, **moving_pair(t)))
    a = analyze(result, t_from=0.0)
    assert a.collision_method == "touched"
    assert a.collisions.set_index("y_over_d").loc[2.25, "starts"] == 3  # ncontact is 0 throughout
