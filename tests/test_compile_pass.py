"""The kernel groups compiled ahead of the figures (`f4bif.runs.compile_pass`), and the lock that keeps
numba's on-disk cache whole when several processes write it (`f4bif.figures.__main__.lock_numba_cache`)."""

from __future__ import annotations

import json
import multiprocessing
import os
import subprocess
import sys

import pytest

import f4bif.figures.__main__ as drv
from f4bif.runs import compile_pass

numba = pytest.importorskip("numba")

# In a fresh interpreter: the periodic group, then a few orbits of the F-4's wing-rock family (mesh
# adaptation, chord and Newton iterations, multipliers); prints the collocation kernels' signatures added by
# the aircraft's run (none when the group compiled every kernel the aircraft's cycles use).
_AIRCRAFT_AFTER_GROUP = r"""
import json
import numpy as np
from numba.core.dispatcher import Dispatcher
from f4bif.continuation.equilibria import continue_equilibrium
from f4bif.continuation.options import ContinuationOptions
from f4bif.model import Aircraft
from f4bif.periodic import PeriodicOptions, continue_periodic
from f4bif.periodic import kernels
from f4bif.results import PointType
from f4bif.runs.compile_pass import compile_group
from f4bif.units import DEG

def sigs():
    return {k: {str(s) for s in v.overloads} for k, v in vars(kernels).items() if isinstance(v, Dispatcher)}

compile_group("periodic")
before = sigs()
ac = Aircraft.from_config(order=8)
sysm = ac.as_system(free="delta_stab", controls={"delta_stab": -5 * DEG, "thrust": 60e3})
par0 = np.array(sysm.meta["par0"], float)
x0 = ac.trim(par0, x_guess=ac.default_state(alpha=15 * DEG, u=par0))
eq = continue_equilibrium(sysm, x0, par0, "delta_stab",
                          ContinuationOptions(ds=0.05, ds_max=1.0, max_steps=60, p_min=-10 * DEG, p_max=0.0),
                          directions=(-1,))
hb = [s for s in eq.special_points if s.type == PointType.HB]
fam = continue_periodic(sysm, hb[0], "delta_stab", PeriodicOptions(ntst=20, ncol=4, ds=0.01, ds_max=0.2,
                        max_steps=6, adapt_mesh=2, p_min=-21 * DEG, p_max=0.0), par=par0)
after = sigs()
print(json.dumps({"orbits": fam.n_points, "before": sum(map(len, before.values())),
                  "added": {k: sorted(v - before.get(k, set())) for k, v in after.items() if v - before.get(k, set())}}))
"""


def test_periodic_group_compiles_every_collocation_kernel_the_aircraft_uses():
    env = dict(os.environ, OMP_NUM_THREADS="1", MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, "-c", _AIRCRAFT_AFTER_GROUP], capture_output=True, text=True, env=env,
                          timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out["orbits"] >= 5 and out["before"] >= 10, out
    assert out["added"] == {}, f"kernels the periodic group left to the aircraft's run: {out['added']}"


def test_unknown_group_is_a_key_error():
    with pytest.raises(KeyError):
        compile_pass.compile_group("no-such-group")


def _writer(cache: str, base: str, keys: list, go) -> None:
    from numba.core.caching import IndexDataCacheFile

    f = IndexDataCacheFile(cache_path=cache, filename_base=base, source_stamp=("stamp", 1))
    go.wait()
    for k in keys:
        f.save(k, f"data of {k}")


@pytest.mark.skipif(not hasattr(os, "fork"), reason="the parallel figure driver forks its workers")
def test_locked_cache_keeps_every_entry_of_processes_writing_at_once(tmp_path):
    """Four processes add 40 entries each to one function's index at the same time: with the lock every
    entry is there and reads back its own data (without it entries are lost or read another's data)."""
    from numba.core.caching import IndexDataCacheFile

    assert drv.lock_numba_cache() and drv.lock_numba_cache()        # installed once, idempotent
    cache, base = str(tmp_path / "cache"), "fn-1.py311"
    os.makedirs(cache)
    ctx = multiprocessing.get_context("fork")
    go = ctx.Event()
    keys = [[(w, i) for i in range(40)] for w in range(4)]
    procs = [ctx.Process(target=_writer, args=(cache, base, ks, go)) for ks in keys]
    for p in procs:
        p.start()
    go.set()
    for p in procs:
        p.join(60)
        assert p.exitcode == 0
    f = IndexDataCacheFile(cache_path=cache, filename_base=base, source_stamp=("stamp", 1))
    wrong = [k for ks in keys for k in ks if f.load(k) != f"data of {k}"]
    assert not wrong, f"{len(wrong)} of 160 entries lost or wrong"
    assert os.path.exists(os.path.join(cache, drv.LOCK_NAME))


_SIMULATE_GROUP = r"""
import json
from f4bif.model import fast
from f4bif.runs.compile_pass import compile_group
compile_group("simulate")
print(json.dumps({k: len(getattr(fast, k).overloads) for k in ("closed_loop_rhs", "dopri5_batch")}))
"""


def test_simulate_group_compiles_the_closed_loop_and_the_batch_kernel():
    # without the ahead-of-time module (which holds these kernels too)
    env = dict(os.environ, OMP_NUM_THREADS="1", MPLBACKEND="Agg", F4BIF_AOT="0")
    proc = subprocess.run([sys.executable, "-c", _SIMULATE_GROUP], capture_output=True, text=True, env=env,
                          timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert json.loads(proc.stdout.strip().splitlines()[-1]) == {"closed_loop_rhs": 1, "dopri5_batch": 1}
