"""The native model's count of impacts (output.collisions): each contact a grain begins
after its pair had been apart by more than output.collision_gap d is counted once, in
the frame interval it begins in, for both of its grains, in the serial and the threaded
build alike; the ringing of a packed bed, whose contacts open and close by nanometres,
is not.

The reference is independent of the kernel's counter: the pairs in the contact output
of consecutive frames. With frames closer than a contact lasts (Table 1 contacts last
about 1e-5 s), no contact can begin and end between two frames, so a pair present in a
frame and absent from the one before is exactly one start."""

from __future__ import annotations

import numpy as np

from support.scenes import D, explicit_scene, shipped


def _box(rng):
    width, height = 10 * D, 6 * D
    walls = [dict(x=(k + 0.5) * D, y=y, fixed=True) for y in (0.0, height) for k in range(10)]
    loose = []
    while len(loose) < 12:
        p = np.array([rng.uniform(0.0, width), rng.uniform(1.2 * D, height - 1.2 * D)])
        if all(np.hypot(min(abs(p[0] - q["x"]), width - abs(p[0] - q["x"])), p[1] - q["y"])
               > 1.2 * D for q in loose):
            v = rng.normal(0.0, 2.0, 2)
            loose.append(dict(x=float(p[0]), y=float(p[1]), vx=float(v[0]), vy=float(v[1])))
    return explicit_scene(walls + loose, **{
        "domain.width": width, "time.dt": 2e-7, "time.duration": 0.01, "output.every": 5e-6,
        "output.contacts": True, "output.collisions": True, "output.collision_gap": 0.0})


def _starts_from_contacts(result, n):
    """Contact starts per grain and frame from the pairs of consecutive frames."""
    times = np.sort(result.frames["t"].unique())
    frame = {t: k for k, t in enumerate(times)}
    c = result.contacts
    k = c["t"].map(frame).to_numpy()
    key = c["i"].to_numpy() * n + c["j"].to_numpy()
    held = set(zip(k, key))
    new = np.array([(kk, kkey) for kk, kkey in held if kk > 0 and (kk - 1, kkey) not in held])
    counts = np.zeros((len(times), n), np.int64)
    if len(new):
        np.add.at(counts, (new[:, 0], new[:, 1] // n), 1)
        np.add.at(counts, (new[:, 0], new[:, 1] % n), 1)
    return counts


def test_every_contact_start_is_counted_once_per_grain(run_scene):
    scene = _box(np.random.default_rng(5))
    serial = run_scene(scene)
    f = serial.frames.sort_values(["t", "id"])
    counted = f["collisions"].to_numpy().reshape(-1, scene.n_particles)
    expected = _starts_from_contacts(serial, scene.n_particles)
    print(f"\n[collision box] {counted.sum() // 2} contact starts counted, "
          f"{expected.sum() // 2} from the contact output")
    assert counted[0].sum() == 0 and expected.sum() >= 40
    assert np.array_equal(counted, expected)
    # the threaded build gathers the starts per grain: the same counts (a short run; two
    # threads on 32 grains only pay for their barriers)
    short = scene.replace(**{"time.duration": 2e-3})
    one, two = run_scene(short).frames, run_scene(short, threads=2).frames
    assert one["collisions"].sum() > 0
    assert np.array_equal(one["collisions"].to_numpy(), two["collisions"].to_numpy())


def test_a_ringing_bed_is_not_colliding(run_scene):
    """Under a flow, the packed bed below the moving layer rings: its nearly unloaded
    contacts open and close many times a millisecond by gaps far below any impact's."""
    scene = shipped("paper_tau1.50").replace(**{
        "time.packing": 0.1, "time.duration": 0.05, "output.every": 5e-3,
        "output.collisions": True})
    counted = {}
    for gap in (0.0, scene.output.collision_gap):
        f = run_scene(scene.replace(**{"output.collision_gap": gap})).frames
        deep = f[(f["t"] > 0) & ~f["fixed"] & (f["y"] < -7 * D)]
        counted[gap] = deep["collisions"].sum() / deep["id"].nunique() / 0.05
    print(f"\n[ringing bed] contact starts per deep grain and second: {counted}")
    assert counted[0.0] > 1000.0  # the bed rings ...
    assert counted[scene.output.collision_gap] < 0.01 * counted[0.0]  # ... without impacts
