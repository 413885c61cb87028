"""Warp's CPU builds shared across threads and processes (sampling/_warp_builds.py), on a fake compiler.

The fake ``build_cpu`` has Warp's parameters, writes an object file and, where the header folder has
none yet, a precompiled header, and records what each call saw, so the tests can tell a header built
once from one built per thread and a module compiled once from one compiled twice.
"""

import contextlib
import os
import threading
import time

import pytest

from sampling._warp_builds import READY, SHARED_FOLDER, shared_build


class FakeCompiler:
    def __init__(self, seconds: float = 0.2):
        self.seconds = seconds
        self.calls = []
        self.lock = threading.Lock()

    def __call__(self, obj_path, cpp_path, mode="release", verify_fp=False, fast_math=False, fuse_fp=True,
                 extra_flags="", optimization_level=2, verbose=False, use_precompiled_headers=False, pch_dir=None,
                 block_dim=256, enable_tiles_in_stack_memory=True, extra_include_dirs=()):  # fmt: skip
        header_there = bool(pch_dir) and any(n.endswith(".pch") for n in os.listdir(pch_dir))
        with self.lock:
            self.calls.append({"obj": obj_path, "pch_dir": pch_dir, "header_there": header_there})
        time.sleep(self.seconds)  # long enough for the other threads to arrive meanwhile
        if use_precompiled_headers and not header_there:
            with open(os.path.join(pch_dir, f"builtin_o{optimization_level}.pch"), "w") as fh:
                fh.write("header")
        with open(obj_path, "w") as fh:
            fh.write(f"object of {os.path.basename(os.path.dirname(obj_path))} {threading.get_ident()}")


def _obj(cache, module: str, thread: int) -> str:
    folder = os.path.join(cache, f"{module}_p{os.getpid()}_t{thread}")
    os.makedirs(folder, exist_ok=True)
    return os.path.join(folder, f"{module}.o")


def _run_together(build, jobs):
    threads = [threading.Thread(target=build, args=args, kwargs=kwargs) for args, kwargs in jobs]
    for t in threads:
        t.start()
    for t in threads:
        t.join()


@pytest.fixture
def headers(tmp_path):
    path = tmp_path / "builtin.h"
    path.write_text("// warp's header")
    return str(path)


def test_threads_building_new_modules_share_one_header_built_once(tmp_path, headers):
    cache = str(tmp_path / "cache")
    fake = FakeCompiler()
    build = shared_build(fake, lambda: os.path.join(cache, SHARED_FOLDER), headers)
    jobs = [((_obj(cache, f"wp_mod{k}", k), "src.cpp"), {"use_precompiled_headers": True, "pch_dir": f"/tmp/own{k}"})
            for k in range(4)]  # fmt: skip
    _run_together(build, jobs)
    assert len(fake.calls) == 4
    assert len({c["pch_dir"] for c in fake.calls}) == 1  # one folder, not each thread's own
    assert fake.calls[0]["pch_dir"].startswith(os.path.join(cache, SHARED_FOLDER))
    assert [c["header_there"] for c in fake.calls].count(False) == 1  # the header was built once
    assert os.path.exists(os.path.join(fake.calls[0]["pch_dir"], READY))


def test_other_compiler_options_or_another_header_get_a_header_of_their_own(tmp_path, headers):
    cache = str(tmp_path / "cache")
    fake = FakeCompiler(seconds=0.0)
    build = shared_build(fake, lambda: os.path.join(cache, SHARED_FOLDER), headers)
    build(_obj(cache, "wp_a", 1), "a.cpp", use_precompiled_headers=True, pch_dir="x", optimization_level=2)
    build(_obj(cache, "wp_b", 1), "b.cpp", use_precompiled_headers=True, pch_dir="x", optimization_level=2)
    build(_obj(cache, "wp_c", 1), "c.cpp", use_precompiled_headers=True, pch_dir="x", optimization_level=1)
    os.utime(headers, ns=(1, 1))  # Warp reinstalled: clang would refuse a header built from the old files
    build(_obj(cache, "wp_d", 1), "d.cpp", use_precompiled_headers=True, pch_dir="x", optimization_level=2)
    folders = [c["pch_dir"] for c in fake.calls]
    assert folders[0] == folders[1] and len({folders[0], folders[2], folders[3]}) == 3
    assert [c["header_there"] for c in fake.calls] == [False, True, False, False]


def test_a_module_two_builds_want_at_once_is_compiled_once(tmp_path, headers):
    cache = str(tmp_path / "cache")
    fake = FakeCompiler()
    shared = shared_build(fake, lambda: os.path.join(cache, SHARED_FOLDER), headers)
    objects = {}

    def build(obj_path, cpp_path):  # as Warp does: build, read the object, rename the build into the cache
        shared(obj_path, cpp_path)
        with open(obj_path) as fh:
            objects[obj_path] = fh.read()
        time.sleep(0.05)  # Warp writes the module's metadata before the rename
        with contextlib.suppress(OSError):
            os.rename(os.path.dirname(obj_path), os.path.join(cache, "wp_same_1234"))

    objs = [_obj(cache, "wp_same_1234", k) for k in (1, 2, 3)]
    _run_together(build, [((obj, "same.cpp"), {}) for obj in objs])
    assert len(fake.calls) == 1
    assert len(set(objects.values())) == 1 and len(objects) == 3


def test_warp_builds_through_it_and_the_module_count_leaves_its_folder_out():
    import warp._src.build as build

    from sampling._warp import cached_modules, init_warp

    init_warp()
    assert getattr(build.build_cpu, "shares_builds", False)
    import warp as wp

    os.makedirs(os.path.join(wp.config.kernel_cache_dir, SHARED_FOLDER), exist_ok=True)
    count = cached_modules()
    names = [e.name for e in os.scandir(wp.config.kernel_cache_dir) if e.is_dir()]
    assert count == len(names) - 1
