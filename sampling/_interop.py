"""Arrays from other libraries at the lookup boundary: read in place, results handed back in kind.

``sample()``, ``sample_cube()``, ``prepare()`` and the texel traces take NumPy arrays, Warp arrays
and any array that exports DLPack (torch, JAX, CuPy; the standard array-API exchange). On the CPU
they are read where they are: a Warp array through ``wp.array.numpy()`` and a DLPack array through
``numpy.from_dlpack``, both views of the caller's memory, so a float32, C-contiguous input is never
copied (another dtype or layout is converted, as a NumPy input is). The results come back as the
coordinates' kind: NumPy in gives NumPy out, a Warp array gives Warp arrays on its device, a torch
tensor gives tensors on its device (``torch.from_dlpack`` of the result, a view on the CPU).

The boundary checks (shapes, finiteness) run on the host arrays, so an array on a CUDA device is
brought to the host for them (one copy in, one copy of the results back), which is the one place
where an array does not stay where it is.
"""

from __future__ import annotations

import dataclasses
import importlib
import sys
from dataclasses import dataclass
from typing import Any

import numpy as np

_DLPACK_CPU = 1  # DLDeviceType kDLCPU


@dataclass(frozen=True)
class ArrayKind:
    """Where an argument came from, so that results go back as the same kind of array.

    Attributes:
        library: ``"numpy"``, ``"warp"``, ``"torch"``, or the module of another DLPack producer
            whose ``from_dlpack`` builds its arrays (``"jax.numpy"``, ``"cupy"``); a producer
            without one gets NumPy arrays back.
        device: the producer's device (a Warp device name, a torch device), None for NumPy.
    """

    library: str = "numpy"
    device: Any = None

    def wrap(self, host: np.ndarray) -> Any:
        """``host`` as this kind of array (NumPy unchanged; on the CPU a view, no copy)."""
        if self.library == "numpy" or host is None:
            return host
        if self.library == "warp":
            import warp as wp

            on_cpu = wp.get_device(self.device).is_cpu
            return wp.array(np.ascontiguousarray(host), device=self.device, copy=not on_cpu)
        if self.library == "torch":
            import torch

            tensor = torch.from_dlpack(np.ascontiguousarray(host))
            return tensor if self.device is None or tensor.device == self.device else tensor.to(self.device)
        module = importlib.import_module(self.library)
        if self.library == "cupy":  # a device library: its arrays are made from host memory by copying
            return module.asarray(host)
        return module.from_dlpack(np.ascontiguousarray(host))

    def wrap_result(self, result: Any) -> Any:
        """A lookup's return value (colours, or colours and a stats record) as this kind of array."""
        if self.library == "numpy":
            return result
        if isinstance(result, tuple):
            return tuple(self.wrap_result(part) for part in result)
        if dataclasses.is_dataclass(result):
            return dataclasses.replace(result, **{f.name: self.wrap(getattr(result, f.name))
                                                  for f in dataclasses.fields(result)})  # fmt: skip
        return self.wrap(result)


NUMPY = ArrayKind()
# Where a producer's arrays are defined in one module and made by another's from_dlpack.
_ARRAY_MODULES = {"jaxlib": "jax.numpy", "jax": "jax.numpy"}


def array_kind(value: object) -> ArrayKind:
    """The kind of array ``value`` is (NumPy for anything that is not a Warp or DLPack array)."""
    if value is None or isinstance(value, np.ndarray) or np.isscalar(value):
        return NUMPY
    if _is_warp_array(value):
        return ArrayKind("warp", str(value.device))
    if _exports_dlpack(value):
        root = type(value).__module__.split(".")[0]
        if root == "torch":
            return ArrayKind("torch", value.device)
        root = _ARRAY_MODULES.get(root, root)
        try:
            module = importlib.import_module(root)
        except ImportError:
            return NUMPY
        return ArrayKind(root) if hasattr(module, "from_dlpack") else NUMPY
    return NUMPY


def host_view(value: object, name: str) -> object:
    """``value`` as something ``numpy.asarray`` reads in place (Warp and DLPack arrays on the CPU).

    Raises:
        TypeError: naming ``name``, for a DLPack array that cannot be exported (e.g. a torch
            tensor that requires grad).
    """
    if value is None or isinstance(value, np.ndarray):
        return value
    if _is_warp_array(value):
        return value.numpy()  # a view on the CPU; a CUDA array comes to the host for the checks
    if _exports_dlpack(value):
        try:
            if value.__dlpack_device__()[0] == _DLPACK_CPU:
                return np.from_dlpack(value)
            import warp as wp

            return wp.from_dlpack(value).numpy()  # on a device: to the host, as a Warp array does
        except (BufferError, RuntimeError, TypeError, ValueError) as exc:
            reason = " ".join(str(exc).split()) or type(exc).__name__
            raise TypeError(f"{name}: a {type(value).__name__} that cannot be read through DLPack ({reason})") from None
    return value


def _exports_dlpack(value: object) -> bool:
    return hasattr(value, "__dlpack__") and hasattr(value, "__dlpack_device__")


def _is_warp_array(value: object) -> bool:
    # A caller holding a Warp array has imported Warp: asking sys.modules keeps `import sampling` Warp-free.
    warp = sys.modules.get("warp")
    return warp is not None and isinstance(value, warp.array)
