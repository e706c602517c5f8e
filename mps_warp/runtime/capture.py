"""How a step's launches run: the rollback copies, one CUDA graph for the whole step, the read-back, and the step
taken again when a check after it asks for that.

Launch policy: the step's launches - the prologue (the last-good copies, the host's per-step values,
runtime/upload.py) and every stage - are captured in one graph the second time they run with the same key (a first
run is plain: it loads the kernels and sizes the sorts' scratch memory) and replayed from then on; the key holds what
a graph bakes in besides arrays allocated once (the step dt, the frame's gravity, arrays reallocated when the
neighbour list grows). On CUDA that is a CUDA graph (where Warp supports conditional nodes); on the CPU, where Warp
records and replays graphs too (warp-lang 1.20 and later), a CPU graph, which spares each launch Python's work (with
an older Warp the CPU runs the launches plainly). The results are the plain launches' bit for bit. Nothing inside a
step waits for the host: the diagnostics are read back once after it (runtime/readback.py).

A retaken step: after the read-back, each `retaker` may ask for the step to be taken again (the neighbour list
outgrew its capacity, or was outrun inside the step). The state is put back from the last-good copies, the retaker
prepares (grows or invalidates its list) and the step runs again; if the retaker's check still fails, it raises."""

from __future__ import annotations

import copy
import sys

import warp as wp

from .readback import Readback
from .state import StateOwner


def graphs_supported(device) -> bool:
    """Whether Warp captures and replays a step on this device: CUDA with conditional graph nodes, or the CPU with a
    Warp that records CPU graphs (1.20 and later)."""
    device = wp.get_device(device)
    if device.is_cuda:
        return wp.is_conditional_graph_supported()
    return tuple(int(p) for p in wp.config.version.split(".")[:2]) >= (1, 20)


class LastGood:
    """The state before a step: device copies of every rollback field of the owners (made by the step's first
    launch, inside its graph) and the owners' host values (saved on the host before the step)."""

    def __init__(self, owners: dict[str, StateOwner]):
        self.owners = owners
        self._copies: list[tuple[wp.array, wp.array]] | None = None
        self._host: dict | None = None
        self.stepping = False  # a step is under way: its state before is saved
        self.copied = False  # the step's launches began (the device copies come first)

    def save_host(self) -> None:
        """Before the step's host work: the owners' host values (and the copies' memory, at the first step)."""
        if self._copies is None:
            self._copies = [(f.array, wp.empty_like(f.array)) for owner in self.owners.values()
                            for f in owner.fields().values() if f.rollback]
        self._host = {name: copy.deepcopy(owner.host_state()) for name, owner in self.owners.items()}
        self.copied = False
        self.stepping = True

    def copy_device(self, dt=None) -> None:
        """The step's first launch (capturable): the device copies of every rollback field."""
        for array, saved in self._copies:
            wp.copy(saved, array)

    def restore(self) -> bool:
        """After a failed step: put back the state from before it. False if no step was under way (the state is
        good as it is)."""
        if not self.stepping:
            return False
        if self.copied:
            for array, saved in self._copies:
                wp.copy(array, saved)
        for name, owner in self.owners.items():
            owner.load_host_state(copy.deepcopy(self._host[name]))
        self.stepping = False
        return True

    def done(self) -> None:
        self.stepping = False


class StepGraph:
    """The step's launches as one CUDA graph, or plainly (see the module's launch policy)."""

    def __init__(self, device, launches: list, key, enabled: bool = True, stream=None):
        """launches: [(name, fn(dt))] in order; key(dt): what the graph bakes in (a tuple); stream: where it runs
        (None: the device's current stream)."""
        self.device = wp.get_device(device)
        self.stream = stream
        self.launches = launches
        self.key = key
        self.enabled = enabled and graphs_supported(self.device)
        self.graph = None
        self.graph_key = None
        self._seen = None  # the key of the last plain run
        self.warnings: list[str] = []

    def invalidate(self) -> None:
        """Capture anew at the next runs (something the graph baked in changed outside its key)."""
        self.graph = None
        self._seen = None

    def run(self, dt: float) -> None:
        if not self.enabled or not self._replay(dt):
            for _, fn in self.launches:
                fn(dt)

    def _replay(self, dt: float) -> bool:
        """Replay the graph; capture it when the launches run with the same key twice in a row. False: run them
        plainly."""
        key = self.key(dt)
        if self.graph is None or self.graph_key != key:
            if self._seen != key:
                self._seen = key
                return False
            try:
                with wp.ScopedCapture(device=self.device, stream=self.stream) as capture:
                    for _, fn in self.launches:
                        fn(dt)
            except Exception as error:  # noqa: BLE001 - any capture failure falls back to plain launches
                self.enabled = False
                message = (f"the step could not be captured in a CUDA graph ({error}); it runs as plain launches "
                           "(slower, the same results)")
                self.warnings.append(message)
                print(f"mps-warp: warning: {message}", file=sys.stderr)
                return False
            self.graph, self.graph_key = capture.graph, key
        wp.capture_launch(self.graph, stream=self.stream)
        return True


class StepRunner:
    """Takes one step: the last good state saved, the host's per-step work (`prepare`), the launches (StepGraph), the
    read-back, and the step taken again when a retaker asks."""

    def __init__(self, device, owners: dict[str, StateOwner], prepare, prologue: list, stages: list, readback: Readback,
                 key, capture: bool = True, retakers: tuple = (), stream=None):
        """prepare(dt): the host's part of the step, before its launches; prologue and stages: [(name, fn(dt))];
        retakers: objects with `retake(values)` (None, or a callable to run before the step is taken again) and
        `check_retaken(values, step, time)` (raises if the retaken step still failed)."""
        self.last_good = LastGood(owners)
        self.prepare = prepare
        self.stages = stages
        self.graph = StepGraph(device, [("save", self.last_good.copy_device)] + list(prologue) + list(stages), key,
                               capture, stream)
        self.readback = readback
        self.retakers = retakers
        self.retaken_steps = 0

    @property
    def capture(self) -> bool:
        return self.graph.enabled

    @capture.setter
    def capture(self, enabled: bool) -> None:
        self.graph.enabled = enabled and graphs_supported(self.graph.device)
        self.graph.invalidate()

    def take(self, dt: float, step: int, time: float) -> dict:
        """Run step number `step` from time `time`; its read-back values."""
        self.launch(dt)
        return self.collect(dt, step, time)

    def launch(self, dt: float) -> None:
        """The first half of `take`: the step's host work and launches, its read-back queued; no wait."""
        self.last_good.save_host()
        self._start(dt)

    def collect(self, dt: float, step: int, time: float) -> dict:
        """The second half: wait for the read-back; take the step again (and wait) if a retaker asks."""
        values = self.readback.wait()
        for retaker in self.retakers:
            before_retake = retaker.retake(values)
            if before_retake is None:
                continue
            self.last_good.restore()
            self.last_good.save_host()
            before_retake()
            self.retaken_steps += 1
            self._start(dt)
            values = self.readback.wait()
            retaker.check_retaken(values, step, time)
        return values

    def _start(self, dt: float) -> None:
        self.prepare(dt)
        self.last_good.copied = True  # the copies are the first launch: every later change comes after them
        self.graph.run(dt)
        self.readback.enqueue()
