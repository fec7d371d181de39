"""One run of an external engine (YADE, LIGGGHTS), the same for both: the scene's plan
(plan), its inputs rendered (render), the engine run as a subprocess (process) and its
dumps read into a run directory (dumps); docs/engines.md.

The engine modules (yade.py, liggghts.py) only say how to render their input, how to
start the engine and how it names its columns.
"""

from __future__ import annotations

import math

from .._version import __version__
from ..errors import BedloadError, BlowUpError, EngineError
from ..results import ResultWriter, open_result
from ..scene import Scene
from ..stability import require_stable
from .dumps import CONTACTS_DUMP, FRAMES_DUMP, ORIGIN_FILE, Reader, collect
from .plan import plan
from .process import default_timeout, execute, isolated


def run_engine(module, scene: Scene, out, force=False, overwrite=False, parallel: int = 1,
               timeout: float | None = None, **options):
    """Render `scene` for the engine `module` into `out`, run it there on `parallel`
    threads or ranks, read its output into the Result format; returns the Result.
    `options`: the engine's own (LIGGGHTS: route), passed to its command and arguments
    and recorded in meta.json."""
    forced = require_stable(scene, force)
    if parallel < 1:
        raise EngineError(f"{module.TITLE} needs at least 1 thread or rank, got {parallel}")
    if timeout is not None and not (isinstance(timeout, (int, float)) and math.isfinite(timeout)
                                    and timeout > 0):
        raise BedloadError(f"timeout = {timeout!r}: must be a finite number of seconds > 0")
    p = plan(scene)
    argv, env = module.command(parallel, **options)  # a missing engine fails before the dir
    argv, network = isolated(argv)
    limit = default_timeout(p) if timeout is None else float(timeout)
    meta = dict(engine=module.NAME, engine_version=None, dt=scene.time.dt,
                n_particles=len(p.bodies), steps=p.schedule.n_total, y_origin=p.y_origin,
                forced=forced, parallel=parallel, timeout_s=limit,
                command=argv, network=network, log=module.LOG, bedload_version=__version__,
                **options)
    writer = ResultWriter(out, scene, meta, overwrite=overwrite)
    work = writer.dir
    try:
        for stale in (FRAMES_DUMP, CONTACTS_DUMP, ORIGIN_FILE):
            (work / stale).unlink(missing_ok=True)
        inputs = module.render_inputs(p, work)
        writer.write_meta(inputs=[f.name for f in inputs])
        wall = execute(argv + module.arguments(inputs, **options), work, work / module.LOG,
                       limit, env, module.TITLE, module.PACKAGE)
        writer.write_meta(engine_version=module.version(work / module.LOG), wall_time_s=wall)
        updates = collect(p, Reader(p, module.inertia(p)), work, writer, module.RENAME)
    except BlowUpError as exc:
        writer.close("blown-up", error=str(exc))
        raise
    except EngineError as exc:
        writer.close("failed", error=str(exc))
        raise
    except BaseException:
        writer.close("interrupted")
        raise
    writer.close("finished", **updates,
                 ns_per_particle_step=1e9 * wall / max(1, p.schedule.n_total * len(p.bodies)))
    return open_result(work)
