"""The one module of taichi_film that imports Taichi.

Everything else reaches Taichi through :data:`ti` here, so that a later switch of
Taichi build (a fork, a newer release) is a change of one line.  Importing this
module has no side effects: Taichi is initialised only by :func:`init`, which the
entry points (scenes, the test fixture, benchmarks) call.
"""
from __future__ import annotations

import os
from dataclasses import dataclass

import taichi as ti

__all__ = ["ti", "init", "config", "real_type", "BackendConfig", "ARCHS", "PRECISIONS"]

#: Names accepted for ``arch``; "gpu" lets Taichi pick any available GPU backend.
ARCHS = {
    "cpu": ti.cpu,
    "cuda": ti.cuda,
    "vulkan": ti.vulkan,
    "metal": ti.metal,
    "opengl": ti.opengl,
    "gpu": ti.gpu,
}
#: Names accepted for ``precision``.
PRECISIONS = {"f32": ti.f32, "f64": ti.f64}


@dataclass(frozen=True)
class BackendConfig:
    """What :func:`init` set up: the Taichi arch, the default precision, the CPU threads."""

    arch: str
    precision: str
    threads: int | None
    debug: bool = False


_config: BackendConfig | None = None
#: Incremented on every real (re-)initialisation; simulations built under an older
#: generation refuse to touch their fields, which Taichi has freed.
generation = 0


def available_cores() -> int:
    """Cores this process may run on (respects CPU affinity, unlike Taichi's default)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def check_arch(arch: str) -> None:
    if arch not in ARCHS:
        raise ValueError(f"arch={arch!r} is not a known backend; allowed: {', '.join(ARCHS)}")


def check_precision(precision: str) -> None:
    if precision not in PRECISIONS:
        raise ValueError(f"precision={precision!r} is not supported; allowed: 'f32', 'f64'")


def init(arch: str = "cpu", precision: str = "f64", threads: int | None = None,
         debug: bool = False) -> BackendConfig:
    """Initialise Taichi for taichi_film: the only place ``ti.init`` is called.

    Parameters
    ----------
    arch : "cpu" (default), "cuda", "vulkan", "metal", "opengl" or "gpu".
        A backend that is not available is an error (``RuntimeError``), never a
        silent fallback to the CPU.
    precision : "f64" (default) or "f32"
        Default precision of new simulations (and Taichi's ``default_fp``).
        Positions are stored as displacements from the substrate anchors, so f32
        keeps strains of 1e-4 to about 0.1 %.
    threads : int, optional
        CPU threads; defaults to the cores this process may use (CPU affinity).
    debug : bool
        Taichi's bounds-checking debug mode (about 4x slower).

    Calling ``init`` again with the same settings does nothing.  With other
    settings Taichi is reset, and simulations built before can no longer be used.
    """
    global _config, generation
    check_arch(arch)
    check_precision(precision)
    if threads is not None and (not isinstance(threads, int) or isinstance(threads, bool) or threads < 1):
        raise ValueError(f"threads={threads!r} is not allowed; use a positive integer or None")
    cfg = BackendConfig(arch, precision, threads, bool(debug))
    if cfg == _config:
        return cfg
    kwargs = dict(
        arch=ARCHS[arch],
        default_fp=PRECISIONS[precision],
        enable_fallback=False,
        debug=bool(debug),
        log_level=ti.WARN,
        # Taichi's control-flow-graph optimisations (store-to-load forwarding, dead stores):
        # quadratic on the unrolled lane kernels (measured: the f32 L = 4 bond pass compiled
        # in 58 s with them, 7.8 s without) and LLVM does the same work after them
        cfg_optimization=False,
        # Taichi's pass that cuts every CPU range-for into one chunk per thread (of at
        # least 512 iterations): with it, a loop's second chunk waits for a thread that a
        # virtual machine wakes late, and the first thread does both (measured at 300^2,
        # 2 threads: per-node step 13.3 -> 18.9 M node-steps/s without it)
        make_cpu_multithreading_loop=False,
    )
    if arch == "cpu":
        kwargs["cpu_max_num_threads"] = threads or available_cores()
    _config = None
    generation += 1
    try:
        ti.init(**kwargs)
    except RuntimeError as exc:
        raise RuntimeError(
            f"arch={arch!r}: this Taichi backend is not available on this machine ({exc}); "
            f"use arch='cpu' or install the driver it needs"
        ) from exc
    _config = cfg
    return cfg


def config() -> BackendConfig | None:
    """The current backend configuration, or None before :func:`init`."""
    return _config


def ensure_initialized() -> BackendConfig:
    """Initialise with the defaults if nobody has called :func:`init` yet."""
    return _config if _config is not None else init()


def real_type(precision: str):
    """The Taichi float type of a precision name."""
    check_precision(precision)
    return PRECISIONS[precision]


def kernel_cache() -> tuple[bool, str]:
    """(whether Taichi's offline kernel cache holds no kernel yet, its folder): the
    folder of TI_OFFLINE_CACHE_FILE_PATH, else Taichi's default ~/.cache/taichi/ticache.
    Empty, the first run compiles every kernel it launches (about a minute on two cores)."""
    import os
    from pathlib import Path

    folder = Path(os.environ.get("TI_OFFLINE_CACHE_FILE_PATH") or Path.home() / ".cache" / "taichi" / "ticache")
    try:
        empty = not any(folder.glob("*.tic"))
    except OSError:
        empty = True
    return empty, str(folder)
