"""Ahead-of-time compiled kernels of the aircraft model.

`python -m f4bif.model.aot` compiles the kernels an equilibrium branch and a simulation of the built-in aircraft
call (`compiled_model.KERNEL_NAMES`: f and its complex-step Jacobian over a batch of states, the whole corrector
step and a run of them, the damped Newton; the closed loop of a simulation and the batch integrator over it)
from the same source as numba's just-in-time kernels of `f4bif.model.fast`
into one extension module, `f4bif/model/_aot/_k_<fingerprint>.*.so` (`make venv` does it). A process that loads
it imports no numba: numba's own start-up (its import, its code generator and the cached kernels) is most of the
wall time of a short `f4bif continue`.

The module is compiled for the instructions of the processor that builds it (a batch of flights runs 5-7 % faster
than with the generic x86-64 instructions). The fingerprint is a hash of the kernels' source files (`SOURCES`), of
the numba and numpy versions that built it, of the interpreter and of the processor; a module is only ever loaded
under the fingerprint of the source in front of it, so a changed kernel is never run from a stale build, nor a
build on another processor (the just-in-time kernels are used until it is rebuilt).
F4BIF_AOT=0 in the environment turns the module off. The build uses `numba.pycc`, which numba has marked for
removal in a future release; without it the just-in-time kernels remain, with the same results.
"""

from __future__ import annotations

import hashlib
import importlib
import os
import platform
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
# the files whose text enters the compiled kernels (numba freezes the globals they define)
SOURCES = ("fast.py", "layout.py", "tableaus.py", "tables.py", "../facts.py")
PACKAGE = "f4bif.model._aot"
OUT_DIR = HERE / "_aot"
_STATE: dict = {}


def _versions() -> str:
    """numba's version file (found, not imported: importing numba is what the module saves) and numpy's
    version. Read directly: `importlib.metadata` alone takes longer to import than the rest of the fingerprint."""
    import importlib.util  # deferred: only for the fingerprint

    import numpy  # deferred: loaded anyway by whoever asks for the kernels

    try:
        spec = importlib.util.find_spec("numba")
    except (ImportError, ValueError):
        spec = None
    numba_version = "none"
    if spec is not None and spec.origin:
        path = Path(spec.origin).with_name("_version.py")
        numba_version = path.read_text(errors="replace") if path.exists() else spec.origin
    return numba_version + "\n" + numpy.__version__


def _cpu() -> str:
    """The processor's model and instruction-set flags (the module is compiled for this processor's
    instructions): /proc/cpuinfo's first 'model name' and 'flags' lines where there is one."""
    try:
        text = Path("/proc/cpuinfo").read_text(errors="replace")
    except OSError:
        return platform.processor()
    keep = {}
    for line in text.splitlines():
        key, _, value = line.partition(":")
        key = key.strip()
        if key in ("model name", "flags", "Features", "CPU part") and key not in keep:
            keep[key] = value.strip()
    return repr(sorted(keep.items())) if keep else platform.processor()


def fingerprint() -> str:
    """16 hex digits: the kernels' source files, the numba and numpy versions, the interpreter and the
    processor."""
    h = hashlib.sha256()
    for name in SOURCES:
        h.update(name.encode())
        h.update((HERE / name).read_bytes())
    for part in (_versions(), sys.version, platform.machine(), _cpu()):
        h.update(part.encode())
    return h.hexdigest()[:16]


def module_name() -> str:
    return f"_k_{fingerprint()}"


def disabled() -> bool:
    return os.environ.get("F4BIF_AOT", "1").strip().lower() in ("0", "no", "off", "false")


def load():
    """The ahead-of-time module of the current source, or None (not built, built from other source, or
    F4BIF_AOT=0)."""
    if "module" not in _STATE:
        mod = None
        if not disabled():
            try:
                mod = importlib.import_module(f"{PACKAGE}.{module_name()}")
            except ImportError:
                mod = None
        _STATE["module"] = mod
    return _STATE["module"]


def signatures() -> dict:
    """{exported name: (kernel name in `fast`, numba signature)}: the types `compiled_model.CompiledModel`
    passes (tests/test_aot.py checks them against what the just-in-time kernels were called with)."""
    from numba import types  # deferred: numba, at build time only

    from . import fast  # deferred: numba, at build time only

    def arr(dtype, ndim, readonly=False):
        return types.Array(dtype, ndim, "C", readonly=readonly)

    f8, i8, b1 = types.float64, types.int64, types.boolean
    v_f8, v_i8, m_f8, t_f8 = arr(f8, 1), arr(i8, 1), arr(f8, 2), arr(f8, 3)
    f_real, f_complex = fast.F_BATCH_SIGNATURES
    step = types.Tuple((i8, i8, f8))(
        v_f8, v_f8, m_f8, f8, f8, i8, b1, f8, f8, f8, v_f8, i8, f8, v_i8, v_f8, v_i8, v_f8, v_f8, m_f8)
    run = i8(v_f8, v_f8, m_f8, f8, f8, f8, i8, i8, f8, i8, b1, f8, f8, f8, v_f8, i8, f8, v_i8, v_f8, v_i8,
             arr(f8, 1, True), arr(f8, 1, True), i8, f8, f8, v_f8, v_f8, i8, m_f8, m_f8, t_f8, v_i8)
    newton = i8(v_f8, v_f8, f8, i8, v_f8, v_f8, b1, v_i8, v_f8, v_i8, v_f8)
    # the simulation kernels: what they only read is read-only (writeable arrays are passed as well)
    r_f8, r_i8, r_b1, v_b1 = arr(f8, 1, True), arr(i8, 1, True), arr(b1, 1, True), arr(b1, 1)
    closed = i8(f8, r_f8, r_b1, r_i8, r_f8, r_i8, r_f8, v_f8, v_f8, v_f8, v_f8, v_f8)
    batch = i8(m_f8, arr(b1, 2), r_b1, v_f8, r_f8, f8, f8, f8, f8, i8, r_f8, r_f8, r_i8, r_f8, r_i8, r_f8,
               r_f8, t_f8, v_i8, v_i8, arr(i8, 2), i8, i8)
    return {"f_batch_f8": ("f_batch", f_real), "f_batch_c16": ("f_batch", f_complex),
            "jac_batch": ("jac_batch", fast.JAC_BATCH_SIGNATURE), "corrector_step": ("corrector_step", step),
            "corrector_run": ("corrector_run", run), "damped_newton": ("damped_newton", newton),
            "closed_loop_rhs": ("closed_loop_rhs", closed), "dopri5_batch": ("dopri5_batch", batch),
            "dop853_batch": ("dop853_batch", batch)}


def build(out_dir: Path = OUT_DIR, verbose: bool = False) -> Path:
    """Compile the module of the current source into `out_dir` (removing other builds there); its path."""
    from numba.pycc import CC  # deferred: numba, at build time only

    from . import fast  # deferred: numba, at build time only

    out_dir.mkdir(parents=True, exist_ok=True)
    init = out_dir / "__init__.py"
    if not init.exists():
        init.write_text('"""Ahead-of-time compiled kernels (built by `python -m f4bif.model.aot`)."""\n')
    name = module_name()
    cc = CC(name)
    cc.output_dir = str(out_dir)
    cc.verbose = verbose
    cc.target_cpu = "host"     # this machine's instructions (the fingerprint holds its CPU): 5-7 % faster batches
    for export, (kernel, sig) in signatures().items():
        cc.export(export, sig)(getattr(fast, kernel).py_func)
    cc.compile()
    built = [p for p in out_dir.iterdir() if p.name.startswith(name + ".") and p.suffix in (".so", ".pyd")]
    if not built:
        raise RuntimeError(f"numba.pycc wrote no module {name} into {out_dir}")
    for p in out_dir.iterdir():
        if p.name.startswith("_k_") and not p.name.startswith(name + "."):
            p.unlink()
    _STATE.clear()
    return built[0]


def main(argv=None) -> int:
    import argparse  # deferred: command line only

    ap = argparse.ArgumentParser(prog="python -m f4bif.model.aot", description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", action="store_true", help="only say whether the module of the current source is built")
    ap.add_argument("--if-missing", action="store_true", help="build only when the current module is not there")
    args = ap.parse_args(argv)
    if args.check or args.if_missing:
        ok = load() is not None
        print(f"{module_name()}: {'built' if ok else 'not built'}{' (F4BIF_AOT=0)' if disabled() else ''}")
        if args.check or ok:
            return 0 if ok else 1
    try:
        import numba.pycc  # noqa: F401  # deferred: numba, at build time only
    except ImportError as exc:
        print(f"ahead-of-time kernels not built ({exc}): the just-in-time kernels are used")
        return 0
    path = build()
    print(f"built {path.relative_to(HERE.parent.parent) if path.is_relative_to(HERE.parent.parent) else path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
