"""Shared fixtures: the Warp device list and output poisoning."""

import os
import sys

import pytest

sys.path.insert(0, os.path.dirname(__file__))  # tests/glref.py and friends import as plain modules

from sampling._buffers import POISON  # noqa: E402
from sampling._warp import CPU_FLAGS_VARIABLE, init_warp  # noqa: E402


def _quick_compile_flags() -> str:
    """Warp's CPU compiler flags without its raised LLVM inlining thresholds (``quick_cpu_flags``).

    Compiling kernel variants is most of a cold run (~900 modules); these flags compile them 2-3x
    faster, and the kernels run up to 2x slower on the suite's small inputs. Same source, same target
    features (floating-point contraction included): tests/test_kernel_flags.py checks that Warp's own
    flags give bit-identical results. The variable reaches the CLI processes and sweep workers the
    tests start, so they share the suite's compiled kernels. ``TEXSIM_WARP_CPU_FLAGS= pytest`` (empty)
    runs the suite with Warp's own flags.
    """
    import warp as wp

    from sampling.kernels.build import quick_cpu_flags

    return quick_cpu_flags(wp.config.cpu_compiler_flags)


os.environ.setdefault(CPU_FLAGS_VARIABLE, _quick_compile_flags())
init_warp()


def _devices() -> list[str]:
    import warp as wp

    devices = ["cpu"]
    if wp.is_cuda_available():
        devices.append("cuda:0")
    return devices


DEVICES = _devices()


@pytest.fixture(params=DEVICES)
def device(request) -> str:
    """Every Warp device the machine has: cpu, plus cuda:0 when present."""
    return request.param


@pytest.fixture(autouse=True)
def poison_outputs():
    """Fill every kernel output with NaN before launch, so unwritten elements show up."""
    POISON.enabled = True
    yield
    POISON.enabled = False


@pytest.fixture(autouse=True, scope="session")
def truth_cache_dir(tmp_path_factory):
    """Keep the suite's scene truths out of the user's cache folder."""
    os.environ["TEXSIM_CACHE_DIR"] = str(tmp_path_factory.mktemp("texsim-cache"))


def pytest_terminal_summary(terminalreporter):
    """Say once that the device fixture's cuda:0 variants did not run (a CPU-only machine passes without them)."""
    if "cuda:0" not in DEVICES:
        terminalreporter.write_line("cuda:0 variants did not run: no CUDA device here, `device` tests ran on cpu only")
