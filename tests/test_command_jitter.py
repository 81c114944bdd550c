"""Jitter and lost commands between the controller and the servo (``plant.command_delay``).

Each period's command gets a drawn extra delay or is lost (:mod:`wbc.sim.actuation`). Checked:
the plant's steps are those of a plant without the link stepped with the commands that the
newest-arrived rule gives (written again here, step by step); a lost command holds the last one
received; the drawn delays follow the declared law (chi-square, a stated false-alarm rate); a
jitter that is always zero takes the fixed delay's steps bit for bit; the draws are seeded.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from scipy import stats

from wbc.core.errors import ScenarioError
from wbc.model.robot import load_robot
from wbc.runs.scenario import load_scenario
from wbc.sim.actuation import CommandLink, CommandTiming, JitterSpec
from wbc.sim.plant import Plant

DT = 1e-3  # [s] the plant step of the bundled scenarios
FALSE_ALARM = 1e-6
"""Probability that a statistical check below fails for a correct law and a random seed (the
seeds are fixed, so each check is deterministic; this says how strict it is)."""


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


def _uniform(low, high):
    return JitterSpec(distribution="uniform", low=low, high=high)


def _normal(mean, std, longest):
    return JitterSpec(distribution="normal", mean=mean, std=std, max=longest)


def _commands(panda, actuation, n, seed=7):
    """Random commands: accelerations [rad/s^2], or torques near the gravity's [N m]."""
    rng = np.random.default_rng(seed)
    if actuation == "acceleration":
        return 0.2 * rng.standard_normal((n, panda.nv))
    gravity = pin.computeGeneralizedGravity(panda.model, panda.model.createData(), panda.q_home)
    return gravity + 0.5 * rng.standard_normal((n, panda.nv))


@pytest.mark.parametrize("actuation", ["acceleration", "torque"])
@pytest.mark.parametrize("delay", [0, 7])
@pytest.mark.parametrize(
    "timing",
    [CommandTiming(DT), CommandTiming(DT, _uniform(0.0, 0.0)), CommandTiming(DT, _normal(0, 0, 0))],
    ids=["no-jitter", "uniform-0", "normal-0"],
)
def test_a_jitter_that_is_always_zero_takes_the_fixed_delays_steps_bit_for_bit(
    panda, actuation, delay, timing
):
    n_per_period, periods = 20, 40
    fixed = Plant(panda, DT, actuation, command_delay_steps=delay)
    linked = Plant(panda, DT, actuation, command_delay_steps=delay, command_timing=timing)
    for plant in (fixed, linked):
        plant.reset(panda.q_home, seed=3)
    for c in _commands(panda, actuation, periods):
        a = fixed.run(np.ascontiguousarray(c), n_per_period)
        b = linked.run(np.ascontiguousarray(c), n_per_period)
        assert a == b
        assert np.array_equal(fixed.state.q, linked.state.q)
        assert np.array_equal(fixed.state.v, linked.state.v)
        assert np.array_equal(fixed.applied_command, linked.applied_command)
    assert linked.command_link.extra_steps == [0] * periods


def _newest_arrived(extra, n_per_period, n_steps, commands, hold):
    """Step by step, the command entered: the newest period's whose command has arrived.

    Period ``k`` begins at step ``k n``; its command arrives ``extra[k]`` steps later, or never
    (-1). Written apart from :class:`~wbc.sim.actuation.CommandLink`.
    """
    arrival = np.array([k * n_per_period + e if e >= 0 else -1 for k, e in enumerate(extra)])
    entered = []
    for s in range(n_steps):
        arrived = np.flatnonzero((arrival >= 0) & (arrival <= s))
        entered.append(commands[arrived.max()] if arrived.size else hold)
    return entered


@pytest.mark.parametrize("actuation", ["acceleration", "torque"])
def test_the_plant_applies_the_newest_command_that_has_arrived(panda, actuation):
    """Up to 5 periods of extra delay (so commands overtake each other) and 20 % lost."""
    n_per_period, periods, delay = 10, 120, 3
    timing = CommandTiming(DT, _uniform(0.0, 0.05), drop_probability=0.2)
    linked = Plant(panda, DT, actuation, command_delay_steps=delay, command_timing=timing)
    linked.reset(panda.q_home, seed=11)
    commands = _commands(panda, actuation, periods)
    ends = []
    for c in commands:
        linked.run(np.ascontiguousarray(c), n_per_period)
        ends.append((linked.state.q.copy(), linked.state.v.copy(), linked.applied_command.copy()))
    extra = linked.command_link.extra_steps
    lost = [e < 0 for e in extra]
    overtaken = [  # period k's command arrives after period k + 1's
        k
        for k in range(periods - 1)
        if extra[k + 1] >= 0 and extra[k + 1] + n_per_period < extra[k]
    ]
    assert 10 < sum(lost) < 40 and len(overtaken) > 10  # the draws reach every case

    hold = np.zeros(panda.nv) if actuation == "acceleration" else None
    reference = Plant(panda, DT, actuation, command_delay_steps=delay)
    reference.reset(panda.q_home)
    if hold is None:  # the torque that holds the arm at rest at q_home [N m]
        hold = pin.rnea(
            panda.model, panda.model.createData(), panda.q_home, np.zeros(panda.nv), np.zeros(7)
        )
    entered = _newest_arrived(extra, n_per_period, periods * n_per_period, commands, hold)
    for k in range(periods):
        for s in range(k * n_per_period, (k + 1) * n_per_period):
            reference.step(entered[s])
        q, v, applied = ends[k]
        assert np.array_equal(reference.state.q, q), f"period {k}"
        assert np.array_equal(reference.state.v, v), f"period {k}"
        assert np.array_equal(reference.applied_command, applied), f"period {k}"


def test_a_lost_command_holds_the_last_one_received(panda):
    """No jitter, no fixed delay, 30 % lost: each period applies the last command that came."""
    periods, p = 2000, 0.3
    plant = Plant(panda, DT, command_timing=CommandTiming(DT, drop_probability=p))
    plant.reset(panda.q_home, seed=5)
    commands = _commands(panda, "acceleration", periods)
    last = np.zeros(panda.nv)  # the hold command, before the first arrives
    for k, c in enumerate(commands):
        plant.step(c)
        if plant.command_link.extra_steps[k] >= 0:
            last = c
        assert np.array_equal(plant.applied_command, last), f"period {k}"
    n_lost = sum(e < 0 for e in plant.command_link.extra_steps)
    # the count is binomial(2000, 0.3): within its central 1 - FALSE_ALARM interval
    low, high = stats.binom(periods, p).interval(1 - FALSE_ALARM)
    assert low <= n_lost <= high


def _law(jitter: JitterSpec, dt: float) -> np.ndarray:
    """The probability of each extra delay 0, 1, ... [steps] that the declaration says.

    A draw is rounded to the nearest step, then held within ``[0, longest]``: step ``m`` takes
    the law's mass between ``(m - 1/2) dt`` and ``(m + 1/2) dt``, the first step the mass below,
    the last the mass above.
    """
    if jitter.distribution == "uniform":
        law, longest = stats.uniform(jitter.low, jitter.high - jitter.low), jitter.high
    else:
        law, longest = stats.norm(jitter.mean, jitter.std), jitter.max
    last = int(np.floor(longest / dt + 1e-9))
    inner = law.cdf((np.arange(last) + 0.5) * dt)
    return np.diff(np.concatenate([[0.0], inner, [1.0]]))


@pytest.mark.parametrize(
    "jitter",
    [_uniform(0.0013, 0.0087), _normal(0.004, 0.002, 0.0072)],
    ids=["uniform", "normal-cut-at-0-and-max"],
)
def test_the_extra_delays_follow_the_declared_law(jitter):
    n_periods, n_per_period = 20_000, 20
    link = CommandLink(CommandTiming(DT, jitter))
    link.reset(np.zeros(1), seed=2)
    for k in range(n_periods):
        link.send(np.zeros(1), k * n_per_period)
        link.segments(k * n_per_period, n_per_period)
    p = _law(jitter, DT)
    observed = np.bincount(link.extra_steps, minlength=p.size)
    assert observed.size == p.size  # never beyond the longest, never negative
    law = p > 0
    assert not np.any(observed[~law])  # nor below the shortest
    expected = p[law] * n_periods
    assert np.all(expected >= 5)  # the chi-square's approximation holds in every bin
    assert stats.chisquare(observed[law], expected).pvalue > FALSE_ALARM


def test_the_draws_are_seeded_and_the_losses_leave_the_delays_alone():
    def draws(seed, p):
        link = CommandLink(CommandTiming(DT, _uniform(0.0, 0.01), drop_probability=p))
        link.reset(np.zeros(1), seed)
        for k in range(500):
            link.send(np.zeros(1), 20 * k)
            link.segments(20 * k, 20)
        return np.array(link.extra_steps)

    a = draws(4, 0.1)
    assert np.array_equal(a, draws(4, 0.1))
    assert not np.array_equal(a, draws(5, 0.1))
    kept = a >= 0
    assert np.array_equal(a[kept], draws(4, 0.0)[kept])
    assert 0 < np.count_nonzero(~kept) < 500


def test_a_scenario_declares_the_jitter_in_seconds_and_the_plant_takes_steps():
    spec = load_scenario(
        "free_space_circle",
        [
            "plant.command_delay={periods: 1, jitter: "
            "{distribution: normal, mean: 0.002, std: 0.001, max: 0.0045}, drop_probability: 0.01}"
        ],
    ).spec
    delay = spec.plant.command_delay
    timing = delay.timing(20, spec.plant.dt)
    assert delay.plant_steps(20) == 20
    assert timing.longest_steps == 4 and timing.drop_probability == 0.01
    assert [timing.to_steps(s) for s in (-0.003, 0.0004, 0.0016, 0.0044, 0.02)] == [0, 0, 2, 4, 4]
    assert load_scenario("free_space_circle", []).spec.plant.command_delay.timing(20, DT) is None


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ("{distribution: uniform, low: 0.002, high: 0.001}", r"high \(0.001 s\) is below low"),
        ("{distribution: normal, mean: 0.001, std: 0.001}", r"the normal distribution needs max"),
        (
            "{distribution: uniform, low: 0, high: 0.002, std: 0.001}",
            r"std is not a parameter of the uniform distribution \(it takes low, high \[s\]\)",
        ),
        ("{distribution: normal, mean: 0.003, std: 0.001, max: 0.002}", r"max .* is below mean"),
        ("{distribution: uniform, low: -0.001, high: 0.001}", r"jitter.low: .*greater than"),
    ],
)
def test_a_bad_jitter_is_one_line_naming_the_place(value, message):
    with pytest.raises(ScenarioError, match=r"plant\.command_delay\.jitter.*" + message) as exc:
        load_scenario("free_space_circle", [f"plant.command_delay.jitter={value}"])
    assert "\n" not in str(exc.value)


def test_a_scenario_with_jitter_and_losses_gives_the_same_bits_for_the_same_seed():
    """Declared in a scenario, the link is the simulator's: seeded by the scenario's seed."""
    from wbc.runs.runner import run

    sets = [
        "duration=2",
        "plant.command_delay.jitter={distribution: uniform, low: 0, high: 0.02}",
        "plant.command_delay.drop_probability=0.05",
    ]

    def series(seed: int, extra=sets) -> np.ndarray:
        scenario = load_scenario("solanes2018_obstacle_midpoint", [*extra, f"seed={seed}"])
        record = run(scenario, progress=False)
        return np.column_stack([record.columns[k] for k in ("force_n", "q1", "cmd1")])

    a = series(0)
    assert np.array_equal(a, series(0), equal_nan=True)
    assert not np.array_equal(a, series(1), equal_nan=True)  # another seed, other delays
    assert not np.array_equal(a, series(0, ["duration=2"]), equal_nan=True)  # the link acts
