"""A stepper program run in-process on a simulated motor (pure, no ROS): the dry run the
sequencer makes before anything moves, and what the design study runs at each point.

The chapter sized its motor in simulation before building it (section 2.3.2); the same
model, with the user's motor settings, tells whether a program will turn the shaft, and
if not, why: a step the strip could not push through, a pin that reached a strip still
returning (a clash), two strips of one layer touching (a collision).
"""
from dataclasses import dataclass
import math
from typing import List, Optional, Sequence, Tuple

import numpy as np

from ipmc_common.errors import ConfigError

from .stepper_sequence import StepOutcome, StepperProgram, program_from_settings, step_outcomes

# Step times the refusal tries when a program fails, to name the ones that work [s].
STEP_TIMES_TRIED_S = (3.0, 4.0, 6.0, 8.0, 10.0, 12.0, 16.0)


class StepperProgramError(ConfigError):
    """A program the motor's model says will not turn the shaft: what fails and why."""


@dataclass(frozen=True)
class StepperRun:
    program: StepperProgram
    times_s: Tuple[float, ...]              # every sample, from the program's start
    angles_rad: Tuple[float, ...]           # the shaft, from the run's start
    outcomes: Tuple[StepOutcome, ...]
    clashes: int                            # samples in which a pin pushed into a strip
    collisions: int                         # samples in which two strips touched

    @property
    def turned(self) -> bool:
        """Every step made, with no clash and no collision."""
        return (len(self.outcomes) == len(self.program.pushes) and not self.clashes
                and not self.collisions and all(o.made for o in self.outcomes))

    @property
    def first_missed(self) -> Optional[StepOutcome]:
        return next((o for o in self.outcomes if not o.made), None)


def run_program(program: StepperProgram, motor) -> StepperRun:
    """Run the program from rest on a simulated StepperMotor (devices/stepper_motor.py),
    all samples at once (StepperMotor.simulate: the numbers of a sample-by-sample run)."""
    if motor.actuator_count != program.actuator_count:
        raise ConfigError(f"the program drives {program.actuator_count} strips, the motor has "
                          f"{motor.actuator_count}: set 'actuator_count' alike")
    period = motor.sample_period_s
    count = round(program.duration_s / period)
    voltages = np.array([program.voltages_at(k * period) for k in range(count)])
    angles = [float(a) for a in motor.simulate(voltages)]
    times = [k * period for k in range(count + 1)]
    return StepperRun(program, tuple(times), tuple(angles),
                      tuple(step_outcomes(program, times, angles)), motor.shaft.clashes,
                      motor.shaft.collisions)


def why_not(run: StepperRun, motor) -> str:
    """What went wrong in a run that did not turn, in words."""
    program, missed = run.program, run.first_missed
    parts = []
    if missed is not None:
        parts.append(f'step {missed.step + 1} (strip {missed.strip}) turned the shaft '
                     f'{math.degrees(missed.turned_rad):.1f} of 45 deg')
    if run.clashes:
        back = motor.return_time_s(program.voltage_v, program.step_time_s,
                                   4 * program.step_time_s)
        parts.append(f'a pin reached a strip still in its path in {run.clashes} sample(s): '
                     f'after a {program.step_time_s:g} s push a strip needs {back:.1f} s '
                     f'under -{program.voltage_v:g} V to get back behind the pins, and the '
                     'next push brought its next pin sooner')
    if run.collisions:
        parts.append(f'two strips of one layer touched in {run.collisions} sample(s): the '
                     'pairs are too close for strips bent this far')
    if missed is not None and not run.clashes and not run.collisions:
        parts.append(f'the strip could not carry its pin through its path in '
                     f'{program.step_time_s:g} s at {program.voltage_v:g} V against the '
                     "shaft's friction")
        if program.actuator_count == 2 and program.pause_s == 0.0 and missed.step >= 2:
            parts.append('it pushed straight after its own return, still bent back: '
                         "'pause_s' lets it come home first (the chapter's two-strip motor "
                         'pauses)')
    return '; '.join(parts)


def checked_program(settings: dict, motor, try_step_times: Sequence[float] =
                    STEP_TIMES_TRIED_S) -> Tuple[StepperProgram, StepperRun]:
    """The program of the sequencer's settings and its dry run on the motor's model, or a
    StepperProgramError saying what fails, why, and which of try_step_times work (each
    tried on as many steps as take every strip through two pushes).

    The chapter names the strips' return time as the step time's lower limit. In this
    model a strip returns faster than it pushes (-V unbends it in 0.6 to 0.8 of its push
    time), so a short step fails first because the push cannot carry its pin through
    against the friction; the return limits long steps instead, which bend a strip so far
    that its next pin comes before it is back (a clash, whose message gives the return
    time)."""
    program = program_from_settings(settings)
    run = run_program(program, motor)
    if not run.turned:
        raise StepperProgramError(
            f"the motor's model does not turn with 'step_time_s' {program.step_time_s:g} s, "
            f"'voltage_v' {program.voltage_v:g} V, 'pause_s' {program.pause_s:g} s: "
            + why_not(run, motor) + _working(settings, motor, try_step_times))
    return program, run


def _working(settings: dict, motor, step_times: Sequence[float]) -> str:
    works = working_step_times(settings, motor, step_times)
    tried = ', '.join(f'{t:g}' for t in step_times)
    if not works:
        return f' (none of step_time_s {tried} s turns it at this voltage and pause)'
    return (f"; 'step_time_s' that turn it, of {tried} s: "
            + ', '.join(f'{t:g}' for t in works) + ' s')


def working_step_times(settings: dict, motor, step_times: Sequence[float]) -> List[float]:
    """Which of step_times [s] turn the motor with the other settings as they are, each on
    enough steps to take every strip through two pushes."""
    steps = 2 * int(settings.get('actuator_count', 2))
    works = []
    for step_time in step_times:
        trial = {**settings, 'step_time_s': float(step_time), 'steps': steps,
                 'target_angle_rad': 0.0}
        if run_program(program_from_settings(trial), motor).turned:
            works.append(float(step_time))
    return works
