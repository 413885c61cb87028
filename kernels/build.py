"""How the kernels whose compile costs more than their runs are compiled.

Warp's default CPU flags raise LLVM's inlining thresholds: the lookups run up to 2x faster and each
kernel takes 2-3x as long to compile. That pays for the lookups, whose run time is what a report
measures, and for the ground truth, which traces hundreds of millions of rays. It does not pay for
the texel traces of GL's filters (2D and cube), of the cube anisotropic filters and of the
stochastic ones: in a cold ``texsim compare`` those 22 modules took 67 s of a core to compile and
0.67 s to run (the anisotropic 2D trace, 0.86 s a run, and the EWA and SAT traces keep Warp's
flags). With LLVM's own thresholds they compile in about a third of the time and run about 0.35 s
longer in all. The flags change how a kernel is optimised, not what it computes: no fast math, the
same target features and floating-point contraction (tests/test_kernel_flags.py).
"""

from typing import Any

import warp as wp


def quick_cpu_flags(flags: str | None) -> str:
    """``flags`` (Warp's ``cpu_compiler_flags``; None: Warp's host default) without the inlining thresholds."""
    if flags is None:
        return "-march=native"
    return " ".join(flag for flag in flags.split() if "-inline-" not in flag)


def quick_build_options() -> dict[str, Any]:
    """Module options of a kernel that compiles with LLVM's own inlining thresholds (Warp's current flags otherwise)."""
    return {"cpu_compiler_flags": quick_cpu_flags(wp.config.cpu_compiler_flags)}
