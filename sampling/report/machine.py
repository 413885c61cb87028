"""The machine a comparison ran on, for the report: CPU, cores, threads, versions, device.

Timings mean little without the machine that made them, so the report states it next to them.
"""

from __future__ import annotations

import os
import platform

from sampling._launch import cpu_threads


def _cpuinfo() -> list[tuple[str, str]]:
    """The (key, value) lines of ``/proc/cpuinfo``, stripped; empty where there is none."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as f:
            return [(key.strip(), value.strip()) for key, _, value in (line.partition(":") for line in f)]
    except OSError:
        return []


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo`` on Linux, else what ``platform`` knows)."""
    for key, value in _cpuinfo():
        if key in ("model name", "Hardware", "cpu model") and value:
            return value
    return platform.processor() or platform.machine() or "unknown"


def physical_cores() -> int | None:
    """Distinct (package, core) pairs in ``/proc/cpuinfo``; None where it does not say."""
    pairs, package = set(), None
    for key, value in _cpuinfo():
        if key == "physical id":
            package = value
        elif key == "core id":
            pairs.add((package, value))
    return len(pairs) or None


def device_name(device: str) -> str:
    """Warp's name of ``device`` (e.g. the CPU's or the GPU's model), or ``device`` itself."""
    try:
        import warp as wp

        d = wp.get_device(device)
        name = getattr(d, "name", "") or ""
        return f"{d.alias} ({name})" if name and name != d.alias else str(d.alias)
    except Exception:  # noqa: BLE001 - a report must not fail over a device's name
        return device


def machine_info(device: str, versions: dict[str, str] | None = None) -> dict:
    """What the report says about the machine.

    Args:
        device: the Warp device the comparison ran on.
        versions: texsim/Warp/NumPy/Python versions already gathered (the comparison's own).
    """
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        usable = os.cpu_count()
    return {
        "cpu": cpu_model(),
        "logical_cpus": os.cpu_count(),
        "physical_cores": physical_cores(),
        "usable_cpus": usable,
        "texsim_threads": cpu_threads(),
        "os": f"{platform.system()} {platform.release()}",
        "device": device,
        "device_name": device_name(device),
        "versions": dict(versions or {}),
    }
