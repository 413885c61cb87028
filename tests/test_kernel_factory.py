"""kernel_factory: a kernel factory's result is built once per arguments, whichever threads ask."""

import threading
import time
import types

from sampling.kernels.types import kernel_factory


def test_two_threads_asking_for_the_same_kernel_build_it_once():
    builds = []

    def build(tag: str):
        builds.append(tag)
        time.sleep(0.05)  # a build releases the GIL (Warp's hashing and loading): the other thread runs
        return object()

    factory = kernel_factory(build)
    results, start = [], threading.Barrier(3)

    def ask(tag: str):
        start.wait()
        results.append((tag, factory(tag)))

    threads = [threading.Thread(target=ask, args=(t,)) for t in ("a", "a", "b")]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert sorted(builds) == ["a", "b"]
    got = {}
    for tag, obj in results:
        assert got.setdefault(tag, obj) is obj
    assert factory("a") is got["a"] and factory.cache_info().currsize == 2
    assert factory.__wrapped__ is build


def test_a_factory_may_call_another_from_within_its_build():
    @kernel_factory
    def inner(n: int):
        return n * 2

    @kernel_factory
    def outer(n: int):
        return inner(n) + 1

    done = []
    worker = threading.Thread(target=lambda: done.append(outer(3)))
    worker.start()
    worker.join(timeout=10)
    assert done == [7]


class FakeModule:
    """What ``ensure_loaded`` reads of a Warp module: hashable, with its options."""

    def __init__(self, name: str = "", flags: str | None = None):
        self.name = name
        self.options = {"cpu_compiler_flags": flags}


def test_threads_launching_new_modules_load_each_once_on_the_compile_threads(monkeypatch):
    """Warp builds its precompiled header per thread and lets two threads build one module: ``ensure_loaded``
    loads every module once, on the compile threads."""
    import warp as wp

    from sampling import _launch

    loads = []

    def slow_load(module, device=None):
        loads.append((module, str(device), threading.current_thread().name))
        time.sleep(0.05)  # a build releases the GIL: the other threads ask meanwhile

    monkeypatch.setattr(wp, "load_module", slow_load)
    monkeypatch.setattr(_launch, "_LOADED", set())

    class Kernel:
        def __init__(self):
            self.module = FakeModule()

    one, other = Kernel(), Kernel()
    start = threading.Barrier(4)

    def launch(kernel):
        start.wait()
        _launch.ensure_loaded(kernel, "cpu")

    threads = [threading.Thread(target=launch, args=(k,)) for k in (one, one, one, other)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert sorted(id(m) for m, _, _ in loads) == sorted([id(one.module), id(other.module)])
    assert all(name.startswith("texsim-compile-") for _, _, name in loads)
    _launch.ensure_loaded(one, "cpu")
    assert len(loads) == 2


def test_modules_with_flags_of_their_own_load_on_one_thread_of_their_own(monkeypatch):
    """Warp builds a precompiled header per thread *and* set of flags: the modules whose flags are not
    Warp's global ones (the untimed kernels) all load on one thread, the others on the per-core threads."""
    import warp as wp

    from sampling import _launch
    from sampling.kernels.build import quick_build_options

    loads = []

    def slow_load(module, device=None):
        loads.append((module.name, threading.current_thread().name))
        time.sleep(0.02)

    monkeypatch.setattr(wp, "load_module", slow_load)
    monkeypatch.setattr(_launch, "_LOADED", set())
    monkeypatch.setattr(wp.config, "cpu_compiler_flags", wp.config.cpu_compiler_flags + " -mllvm=-inline-threshold=1")
    own = quick_build_options()["cpu_compiler_flags"]
    assert "-inline-" not in own and own != wp.config.cpu_compiler_flags
    kernels = [types.SimpleNamespace(module=FakeModule(f"{kind}{k}", flags))
               for k in range(4) for kind, flags in (("global", None), ("own", own))]  # fmt: skip
    threads = [threading.Thread(target=_launch.ensure_loaded, args=(k, "cpu")) for k in kernels]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert sorted(name for name, _ in loads) == sorted(k.module.name for k in kernels)
    own_threads = {thread for name, thread in loads if name.startswith("own")}
    global_threads = {thread for name, thread in loads if name.startswith("global")}
    assert len(own_threads) == 1 and not own_threads & global_threads


def test_a_load_started_without_waiting_is_the_one_a_later_launch_waits_for(monkeypatch):
    import warp as wp

    from sampling import _launch

    started, release, loads = threading.Event(), threading.Event(), []

    def slow_load(module, device=None):
        loads.append(module)
        started.set()
        assert release.wait(5.0)

    monkeypatch.setattr(wp, "load_module", slow_load)
    monkeypatch.setattr(_launch, "_LOADED", set())
    kernel = types.SimpleNamespace(module=FakeModule("truth"))
    _launch.ensure_loaded(kernel, "cpu", wait=False)  # returns while the build runs
    assert started.wait(5.0)
    waiter = threading.Thread(target=_launch.ensure_loaded, args=(kernel, "cpu"))
    waiter.start()
    waiter.join(0.2)
    assert waiter.is_alive()  # the launch waits for the build already under way
    release.set()
    waiter.join(5.0)
    assert not waiter.is_alive() and loads == [kernel.module]


def test_a_failed_load_raises_in_the_launching_thread(monkeypatch):
    import warp as wp

    from sampling import _launch

    def broken(module, device=None):
        raise RuntimeError("clang: error")

    monkeypatch.setattr(wp, "load_module", broken)
    monkeypatch.setattr(_launch, "_LOADED", set())

    class Kernel:
        module = FakeModule()

    try:
        _launch.ensure_loaded(Kernel(), "cpu")
    except RuntimeError as error:
        assert "clang" in str(error)
    else:
        raise AssertionError("the build's error was not raised")
    assert not _launch._LOADED and not _launch._PENDING
