"""Master timing: rows, held commands, delay, the service topology's check."""

import numpy as np
import pytest

from controller.base import Command
from controller.topology import Topology
from cosim.fmu.plant import FmuPlant
from cosim.master import simulate
from cosim.sensors import Encoder


class Counter:
    """Commands its own sample index, so the recording shows when each was applied."""

    rate_hz = 1000.0

    def __init__(self, both=False, pattern=0):
        self.both, self.pattern = both, pattern
        self.seen = []

    def reset(self):
        pass

    def step(self, j, meas):
        self.seen.append((j, meas.t, meas.x_true is not None))
        v = 1e-3 * j
        return Command(u=np.array([v, v if self.both else 0.0]), pattern=self.pattern, info={"j": j})


@pytest.fixture
def plant(fmu_path):
    p = FmuPlant(fmu_path)
    p.instantiate()
    yield p
    p.terminate()


def test_rows_times_and_held_commands(plant):
    c = Counter()
    rec = simulate(plant, c, Encoder(1e-3), n_ticks=50, dt=2e-4, ratio=5)
    assert rec.rows == 51 and rec.error is None
    assert np.array_equal(rec.t, np.arange(51) * 2e-4)  # t = i dt, never accumulated
    assert [s[0] for s in c.seen] == list(range(11))
    assert all(t == j * 5 * 2e-4 for j, t, _ in c.seen)
    assert np.array_equal(rec.u[:, 0], 1e-3 * (np.arange(51) // 5))  # held between controller ticks


def test_command_delay_shifts_by_one_sample(plant):
    rec = simulate(plant, Counter(), Encoder(1e-3), n_ticks=50, dt=2e-4, ratio=5, command_delay=True)
    expected = 1e-3 * np.maximum(np.arange(51) // 5 - 1, 0)
    assert np.array_equal(rec.u[:, 0], expected)


def test_full_state_only_when_asked(plant):
    c = Counter()
    simulate(plant, c, Encoder(1e-3), n_ticks=10, dt=2e-4, ratio=5, full_state=True)
    assert all(full for _, _, full in c.seen)


@pytest.mark.parametrize("pattern", [0, None], ids=["declared", "undeclared"])
def test_a_stub_that_serves_two_motors_of_one_amplifier_is_counted_or_stopped(fmu_path, pattern):
    """A stub on [[1, 2]] that drives both motors: with its pattern declared (motor 1 served, motor 2 not at 0 V)
    and without (the amplifier drives two motors). Counted at every sample, or the run ends at the first."""
    shared = Topology.from_sharing(True)
    for fatal in (False, True):
        p = FmuPlant(fmu_path)
        p.instantiate()
        rec = simulate(p, Counter(both=True, pattern=pattern), Encoder(1e-3), n_ticks=50, dt=2e-4, ratio=5,
                       topology=shared, fatal_sharing_violation=fatal)  # fmt: skip
        p.terminate()
        if fatal:
            assert rec.error.startswith("sharing violation at t = 0.001 s") and rec.rows == 5
            why = "motor 2 is unserved in pattern 0 but at u2 = 0.001 V" if pattern == 0 else "drives motors [1, 2]"
            assert why in rec.error
        else:
            assert rec.sharing_violations == 10 and rec.error is None  # j = 1..10 (j = 0 commands 0 V)
    # the same commands on one amplifier per motor are what that wiring allows
    p = FmuPlant(fmu_path)
    p.instantiate()
    rec = simulate(p, Counter(both=True), Encoder(1e-3), n_ticks=50, dt=2e-4, ratio=5,
                   topology=Topology.from_sharing(False), fatal_sharing_violation=True)  # fmt: skip
    p.terminate()
    assert rec.error is None and rec.sharing_violations == 0
    assert np.array_equal(rec.pattern[::5], np.zeros(11))


def test_a_pattern_that_serves_the_motor_it_drives_passes(fmu_path):
    """Pattern 1 serves motor 2: driving motor 1 breaks it, driving motor 2 does not."""
    shared = Topology.from_sharing(True)

    class Second(Counter):
        def step(self, j, meas):
            return Command(u=np.array([0.0, 1e-3 * j]), pattern=1)

    p = FmuPlant(fmu_path)
    p.instantiate()
    rec = simulate(p, Second(), Encoder(1e-3), n_ticks=20, dt=2e-4, ratio=5, topology=shared)
    p.terminate()
    assert rec.sharing_violations == 0 and np.all(rec.pattern == 1)
    p = FmuPlant(fmu_path)
    p.instantiate()
    rec = simulate(p, Counter(pattern=1), Encoder(1e-3), n_ticks=20, dt=2e-4, ratio=5, topology=shared)
    p.terminate()
    assert rec.sharing_violations == 4  # j = 1..4 drive motor 1 under pattern 1


class Slow(Counter):
    """Takes longer than its 1 ms period on every other sample."""

    def step(self, j, meas):
        if j % 2 == 1:
            import time

            time.sleep(2e-3)
        return super().step(j, meas)


def test_hold_on_overrun_keeps_the_previous_command(plant):
    rec = simulate(plant, Slow(), Encoder(1e-3), n_ticks=50, dt=2e-4, ratio=5, hold_on_overrun=True)
    assert rec.overrun_holds == 5  # j = 1, 3, 5, 7, 9
    u = rec.u[::5, 0]
    assert np.array_equal(u[1::2], u[0:-1:2])  # odd samples repeat the even sample before them


def test_the_encoder_interface_hands_over_every_latched_sample(plant):
    """At tick j: the quantised motor angles of plant ticks (j-1) r + 1 .. j r, the last equal to y."""

    class Latch(Counter):
        def step(self, j, meas):
            self.seen.append((j, meas.t, meas.y.copy(), meas.samples_t.copy(), meas.samples_y.copy()))
            return Command(u=np.array([0.5, 0.0]), pattern=0)  # moves motor 1 so its codes change

    enc = Encoder(1e-4, zero_offset_rad=3e-5)
    c = Latch()
    rec = simulate(plant, c, enc, n_ticks=200, dt=2e-4, ratio=5)
    j0, t0, y0, st0, sy0 = c.seen[0]
    assert st0.tolist() == [0.0] and np.array_equal(sy0[-1], y0)
    changed = 0
    for j, t, y, st, sy in c.seen[1:]:
        ticks = np.arange((j - 1) * 5 + 1, j * 5 + 1)
        assert np.allclose(st, ticks * 2e-4, rtol=0, atol=1e-15) and st[-1] == t
        assert np.array_equal(sy, enc(rec.x[ticks, 2:4])) and np.array_equal(sy[-1], y)
        changed += int((np.diff(sy[:, 0]) != 0).any())
    assert changed > 5  # the samples between controller ticks carry information y alone does not
