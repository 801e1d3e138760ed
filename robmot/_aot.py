"""Build robmot/_fast/'s two entry points ahead of time into robmot/_fast_aot.*.so.

    python -m robmot._aot            (`make setup` runs it; about a minute)

Why: numba's cached JIT costs about 0.5 s of start-up in every process (numba's import and
its registries) before the first frame, more than tracking a 5,000-frame sequence takes.
The ahead-of-time module (numba.pycc) is the same machine code behind a plain extension
module: it imports in about a millisecond and needs no numba at run time.

It is compiled for this machine's CPU (like numba's JIT cache, it is a local build product,
not a portable wheel) and carries the hash of its sources (robmot/_fast/*.py, this file and
the stage rules they compile: robmot/_sources.py `_SOURCES`), so robmot/_kernels.py takes it
only while they are unchanged and falls back to the JIT otherwise. Its entry points do not
check argument dtypes or layouts: robmot/_kernels.py and robmot/sequence.py pass
C-contiguous arrays of exactly the signatures below.
"""
from __future__ import annotations

import os
import shutil
import sys
import sysconfig
import tempfile
import time
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

from numba.pycc import CC

from robmot import _fast
from robmot._sources import source_key

if TYPE_CHECKING:
    from robmot._typing import BoolArray, FloatArray, IntArray

NAME = "_fast_aot"
_KEY = source_key()

_STATE = ("i8[::1], f8[:,:,::1], f8[:,:,:,::1], f8[::1], f8[:,::1], f8[::1], f8[::1], b1[::1], "
          "i8[::1], f8[::1]")
_DETS = "f8[:,::1], f8[:,::1], f8[::1], f8[::1]"
_TRACKS = "f8[:,::1], i8[:,::1], b1[:,::1]"      # packed: robmot.types.PACKED_COLUMNS
STEP_SIG = f"i8({_STATE}, i8[::1], {_DETS}, f8[:,::1], f8[::1], i8[::1], {_TRACKS})"
SEQUENCE_SIG = (f"Tuple((i8[:,::1], f8[:,::1], b1[:,::1], i8))({_DETS}, f8[:,::1], i8[::1], "
                "f8[::1], i8[::1])")

cc = CC(NAME)
cc.target_cpu = "host"
cc.verbose = False


@cc.export("step_kernel", STEP_SIG)
def step_kernel(ids: IntArray, X: FloatArray, P: FloatArray, z: FloatArray, lwh: FloatArray,
                yaw: FloatArray, f: FloatArray, conf: BoolArray, last: IntArray,
                score: FloatArray, meta: IntArray, dxyz: FloatArray, dlwh: FloatArray,
                dyaw: FloatArray, dscore: FloatArray, dnoise: FloatArray, prm: FloatArray,
                flags: IntArray, outF: FloatArray, outI: IntArray, outB: BoolArray) -> int:
    return _fast.step_kernel(ids, X, P, z, lwh, yaw, f, conf, last, score, meta,
                             dxyz, dlwh, dyaw, dscore, dnoise, prm, flags, outF, outI, outB)


@cc.export("sequence_kernel", SEQUENCE_SIG)
def sequence_kernel(dxyz: FloatArray, dlwh: FloatArray, dyaw: FloatArray, dscore: FloatArray,
                    dnoise: FloatArray, bounds: IntArray, prm: FloatArray,
                    flags: IntArray) -> tuple[IntArray, FloatArray, BoolArray, int]:
    return _fast.sequence_kernel(dxyz, dlwh, dyaw, dscore, dnoise, bounds, prm, flags)


@cc.export("source_key", "i8()")
def _source_key() -> int:
    return _KEY


def target() -> Path:
    # sysconfig's values are Any to typeshed (EXT_SUFFIX is a str): the ignore
    return Path(_fast.__file__).resolve().parent.parent / (  # type: ignore[no-any-return]
        NAME + sysconfig.get_config_var("EXT_SUFFIX"))


def build(quiet: bool = False) -> Path:
    """Compile into a temporary folder next to the package, then move into place atomically."""
    out = target()
    tmp = Path(tempfile.mkdtemp(prefix=".aot-", dir=out.parent))
    try:
        cc.output_dir = str(tmp)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")        # numba.pycc's pending-deprecation notice
            cc.compile()
        built = tmp / out.name
        if not built.is_file():
            raise RuntimeError(f"numba.pycc did not write {built.name}")
        os.replace(built, out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return out


def main(argv: list[str] | None = None) -> int:
    t0 = time.perf_counter()
    try:
        out = build()
    except Exception as exc:  # noqa: BLE001 - the JIT still works; say why this did not
        print(f"robmot: ahead-of-time kernels not built ({type(exc).__name__}: {exc}); "
              "the tracker uses numba's JIT instead", file=sys.stderr)
        return 1
    print(f"robmot: ahead-of-time kernels built in {time.perf_counter() - t0:.1f} s: "
          f"{out.name} (source key {_KEY:x})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
