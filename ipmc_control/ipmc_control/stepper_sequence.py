"""The stepper motor's open-loop voltage program (pure, no ROS): which strip pushes each
45 degree step, when, and what every strip holds at any time; and the check of a run's
shaft angles for missed steps.

Each step is one strip's pulse: +V for `step_time_s` (it bends into the pin ahead of it
and pushes it through its path), then -V for as long (its return: the tip goes back out
behind the pins' path), then 0 V until its next step. The next step starts `step_time_s
+ pause_s` after one starts: the chapter's two-strip motor pauses (Fig. 2.14) so that the
returning strip is clear before the shaft turns again; four strips in two pairs do not
(Fig. 2.18). Which strip pushes step k follows from where the strips sit
(devices/stepper_motor.py): a strip can push when a pin of its layer is in its path,
which is every other step; of those, the one that pushed longest ago.
"""
from dataclasses import dataclass
import math
from typing import List, Sequence, Tuple

from ipmc_common.errors import ConfigError
from ipmc_common.settings import Setting, check_settings
from ipmc_sim.devices.stepper_layout import STEP_RAD, strips_of

# A step is made when the shaft has turned 45 degrees less at most this by the next step's
# start: a pin carried through its path leaves it at the far end and the shaft coasts on
# half a degree or so; one that stops short is still in the path, and the next strip's pin
# is then out of reach of its own (a 37 degree step stalls the motor at the next one).
MISSED_STEP_TOLERANCE_RAD = math.radians(3.0)

SEQUENCE_SETTINGS = {
    'actuator_count': Setting(2, 'strips of the motor: 2 or 4 (the plant or the driver '
                              'must have as many) [1]', 2, 4),
    'pair_angle_rad': Setting(math.radians(135.0), 'four strips: the angle from the first '
                              "pair to the second, as the motor's (the chapter: 135 "
                              'degrees) [rad]', 0.0, 2 * math.pi),
    'voltage_v': Setting(3.0, 'pulse amplitude: +V to push, -V to return (the chapter: '
                         '3 V) [V]', 0.01, 10.0),
    'step_time_s': Setting(8.0, "each strip's push pulse, and its return pulse after it "
                           '[s]', 0.1, 600.0),
    'pause_s': Setting(0.0, 'wait after each push before the next step begins, for the '
                       'returning strip (the chapter: two strips pause) [s]', 0.0, 600.0),
    'steps': Setting(8, 'number of 45 degree steps (8: one turn) [1]', 1, 10000),
    'target_angle_rad': Setting(0.0, 'turn to this angle instead of a number of steps: a '
                                'positive multiple of 45 degrees; 0: use steps [rad]',
                                0.0, 1e4),
    'settle_s': Setting(2.0, 'time after the last return before the run ends [s]',
                        0.0, 600.0),
}


@dataclass(frozen=True)
class Push:
    """One step: strip `strip` pushes from start_s [s] to start_s + step_time_s."""

    step: int
    strip: int
    start_s: float


@dataclass(frozen=True)
class StepperProgram:
    voltage_v: float
    step_time_s: float
    pause_s: float
    settle_s: float
    actuator_count: int
    pushes: Tuple[Push, ...]
    pair_angle_rad: float = math.radians(135.0)

    @property
    def duration_s(self) -> float:
        """From the first push to the end of the last return and the settling [s]."""
        return self.pushes[-1].start_s + 2 * self.step_time_s + self.settle_s

    @property
    def target_angle_rad(self) -> float:
        return len(self.pushes) * STEP_RAD

    def voltages_at(self, time_s: float) -> Tuple[float, ...]:
        """What every strip holds at time_s [s] (from the program's start)."""
        volts = [0.0] * self.actuator_count
        period = self.step_time_s + self.pause_s
        # The pushes whose pulses can cover time_s: this step's and the one before.
        k = int(time_s // period) if period > 0 else 0
        for push in self.pushes[max(0, k - 2):k + 1]:
            into = time_s - push.start_s
            if 0.0 <= into < self.step_time_s:
                volts[push.strip] = self.voltage_v
            elif self.step_time_s <= into < 2 * self.step_time_s:
                volts[push.strip] = -self.voltage_v
        return tuple(volts)

    def step_ends_s(self) -> List[float]:
        """When each step must be complete [s]: the next one's start (the last: the end of
        its return)."""
        ends = [p.start_s for p in self.pushes[1:]]
        return ends + [self.pushes[-1].start_s + 2 * self.step_time_s]


def push_order(step_count: int, actuator_count: int, pair_angle_rad: float) -> List[int]:
    """The strip pushing each step: one whose layer has a pin in its path at that step
    (strip j at angle alpha on layer l can push step k when 45 k + 45 l - alpha is a
    multiple of 90 degrees), the one that pushed longest ago (first: the lowest number)."""
    strips = strips_of(actuator_count, pair_angle_rad)
    last = [-1] * len(strips)
    order = []
    for k in range(step_count):
        ready = []
        for j, strip in enumerate(strips):
            phase = (k + strip.layer) * STEP_RAD - strip.angle_rad
            turns = phase / (2 * STEP_RAD)
            if abs(turns - round(turns)) < 1e-6:
                ready.append(j)
        if not ready:
            raise ConfigError(f"'pair_angle_rad' {math.degrees(pair_angle_rad):.4g} deg: no "
                              f'strip has a pin in its path at step {k}; use a multiple of '
                              '45 degrees')
        j = min(ready, key=lambda i: (last[i], i))
        last[j] = k
        order.append(j)
    return order


def program_of_run(program: dict) -> StepperProgram:
    """The program a recorded run's metadata describes (run_stepper writes it), rebuilt."""
    keys = ('actuator_count', 'voltage_v', 'step_time_s', 'pause_s', 'steps',
            'pair_angle_rad', 'settle_s')
    return program_from_settings({k: program[k] for k in keys if k in program})


def program_from_settings(settings: dict) -> StepperProgram:
    """The program of SEQUENCE_SETTINGS' keys, each checked; the step count from
    target_angle_rad when it is set (a multiple of 45 degrees, or refused)."""
    s = check_settings(SEQUENCE_SETTINGS, settings, 'stepper_sequencer')
    if s['actuator_count'] not in (2, 4):
        raise ConfigError(f"'actuator_count' must be 2 or 4, got {s['actuator_count']}")
    steps = s['steps']
    if s['target_angle_rad'] > 0.0:
        exact = s['target_angle_rad'] / STEP_RAD
        if abs(exact - round(exact)) > 1e-6 or round(exact) < 1:
            raise ConfigError(
                f"'target_angle_rad' must be a positive multiple of 45 deg (pi/4 rad): the "
                f'motor turns in whole steps, got {math.degrees(s["target_angle_rad"]):.4g} '
                f'deg (nearest: {max(1, round(exact)) * 45} deg)')
        steps = int(round(exact))
    order = push_order(steps, s['actuator_count'], s['pair_angle_rad'])
    period = s['step_time_s'] + s['pause_s']
    pushes = tuple(Push(k, j, k * period) for k, j in enumerate(order))
    return StepperProgram(s['voltage_v'], s['step_time_s'], s['pause_s'], s['settle_s'],
                          s['actuator_count'], pushes, s['pair_angle_rad'])


@dataclass(frozen=True)
class StepOutcome:
    step: int
    strip: int
    turned_rad: float          # how far the shaft turned over the step [rad]
    angle_rad: float           # the shaft at the step's end [rad], from the run's start
    made: bool                 # turned within MISSED_STEP_TOLERANCE_RAD of 45 degrees


def step_outcomes(program: StepperProgram, times_s: Sequence[float],
                  angles_rad: Sequence[float]) -> List[StepOutcome]:
    """Each step of a run (sample times [s] from the program's start, shaft angles [rad]
    from the run's start) judged by how far the shaft turned from the step's start to its
    end: made, or missed. Steps whose end the run did not reach are left out."""
    def angle_at(time_s):
        """The last angle sampled at or before time_s."""
        at = angles_rad[0]
        for t, a in zip(times_s, angles_rad):
            if t > time_s + 1e-9:
                break
            at = a
        return at

    outcomes = []
    for push, end in zip(program.pushes, program.step_ends_s()):
        if not times_s or times_s[-1] < end - 1e-9:
            break
        start, finish = angle_at(push.start_s), angle_at(end)
        turned = finish - start
        outcomes.append(StepOutcome(push.step, push.strip, float(turned), float(finish),
                                    bool(turned >= STEP_RAD - MISSED_STEP_TOLERANCE_RAD)))
    return outcomes
