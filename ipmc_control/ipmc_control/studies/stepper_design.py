"""The stepper motor's design study (pure, offline): which strip turns the motor, with what
margin, how fast (chapter section 2.3.2, where the strip was sized in simulation).

Each point of the grid (strip length, pulse voltage, step time, friction) runs the motor's
program for one turn (8 steps) on the motor's model, from rest, and is judged as the
sequencer judges a run (stepper_run.py): it turns when every step is made with no clash and
no collision. Beside that verdict, per point:
- torque margin: the torque one strip puts on its first pin after a push from rest
  (quasi-static, StepperMotor.push_torque_nm) over the static friction torque; above 1
  the shaft breaks away, and the step needs more (the pin must be carried through);
- step rate: 1 / (step time + pause) [steps/s] (the two-strip motor pauses as long as a
  step, the chapter's; four strips do not).
Per strip length the largest reliable step rate is the highest of a turning point's, and
the design is the shortest strip that turns at the chapter's voltage and friction; it is
compared with the chapter's choice (35 mm long, 5 mm clamped, 10 mm wide).

The points are independent: `evaluate` is what a worker runs (local processes, or a Dask
cluster: the same function, the same numbers).
"""
from dataclasses import asdict, dataclass
import functools
import itertools
import math
from typing import Callable, Dict, Iterable, List, Optional, Sequence

from ipmc_sim.devices.stepper_motor import GRAM_FORCE_N, stepper_motor_from_settings
from ipmc_sim.model.errors import ConvergenceError

from ..chapter import STEPPER_MOTOR
from ..errors import ConfigError
from ..stepper_run import run_program
from ..stepper_sequence import program_from_settings

# The chapter's dynamic friction is this share of its static one (0.21 / 0.27 gf); a study
# that varies the friction keeps the share.
DYNAMIC_SHARE = STEPPER_MOTOR['friction_dynamic_gf'] / STEPPER_MOTOR['friction_static_gf']


# A motor's settings that the grid's points set (the laser is put at the tip: unused).
AXES = ('length_total_m', 'friction_static_n', 'friction_dynamic_n', 'laser_position_m')


@dataclass(frozen=True)
class DesignPoint:
    length_total_m: float
    voltage_v: float
    step_time_s: float
    friction_static_n: float


@dataclass(frozen=True)
class DesignResult:
    length_total_m: float
    voltage_v: float
    step_time_s: float
    friction_static_n: float
    turns: bool
    steps_made: int
    angle_deg: float            # the shaft after the run [deg]
    clashes: int
    collisions: int
    torque_margin: float        # push torque on the first pin / static friction torque
    step_rate_hz: float         # steps per second of this program [1/s]
    note: str = ''              # why a point could not be run, if it could not


def grid(lengths_m: Iterable[float], voltages_v: Iterable[float],
         step_times_s: Iterable[float], frictions_n: Iterable[float]) -> List[DesignPoint]:
    """Every combination, length outermost."""
    return [DesignPoint(*values) for values in
            itertools.product(lengths_m, voltages_v, step_times_s, frictions_n)]


def checked_base(base: dict) -> dict:
    """The study's fixed settings (the motor's plant_sim-like keys; 'actuator_count'),
    checked once by building the motor, so that a bad key stops the study before any point
    runs; the keys of the study's axes (AXES) are set aside."""
    base = dict(base)
    count = int(base.get('actuator_count', 2))
    if count not in (2, 4):
        raise ConfigError(f"'actuator_count' must be 2 or 4, got {count}")
    stepper_motor_from_settings({**base, 'actuator_count': count})
    # The study's axes take the place of these (the motor's own, checked above).
    for key in AXES:
        base.pop(key, None)
    return {**base, 'actuator_count': count}


def _motor_settings(base: dict, point, laser_m: float) -> dict:
    """The motor of a point (a DesignPoint or its DesignResult): base with its strip length
    and friction (the dynamic at the chapter's share), the laser laser_m from the clamp."""
    return {**base, 'length_total_m': point.length_total_m, 'laser_position_m': laser_m,
            'friction_static_n': point.friction_static_n,
            'friction_dynamic_n': point.friction_static_n * DYNAMIC_SHARE}


def _program(base: dict, point, steps: int):
    """The program of a point: its voltage and step time, a pause as long as a step with two
    strips (the chapter's) and none with four."""
    count = base['actuator_count']
    return program_from_settings({
        'actuator_count': count, 'voltage_v': point.voltage_v,
        'step_time_s': point.step_time_s, 'steps': steps,
        'pause_s': point.step_time_s if count == 2 else 0.0,
        'pair_angle_rad': base.get('pair_angle_rad', math.radians(135.0))})


@functools.lru_cache(maxsize=16)
def _motor(settings_items: tuple):
    """A worker's motor for these settings, kept: building one reads its material file."""
    return stepper_motor_from_settings(dict(settings_items))


def evaluate(point: DesignPoint, base: dict, steps: int = 8) -> DesignResult:
    """One point: the motor of `base` with the point's strip length and friction, its
    program of `steps` steps at the point's voltage and step time."""
    clamped = float(base.get('length_clamped_m', STEPPER_MOTOR['length_clamped_m']))
    if point.length_total_m <= clamped:
        raise ConfigError(f'strip length {point.length_total_m * 1e3:g} mm: must exceed the '
                          f'clamped {clamped * 1e3:g} mm')
    # The laser at the tip: this run reads none.
    settings = _motor_settings(base, point, laser_m=point.length_total_m - clamped)
    try:
        motor = _motor(tuple(sorted(settings.items())))
    except ConfigError as err:           # a strip too short for the pins: it cannot turn
        return DesignResult(point.length_total_m, point.voltage_v, point.step_time_s,
                            point.friction_static_n, False, 0, 0.0, 0, 0, math.nan,
                            math.nan, str(err))
    program = _program(base, point, steps)
    pause = program.pause_s
    try:
        run = run_program(program, motor)
        margin = (motor.push_torque_nm(point.voltage_v, point.step_time_s)
                  / motor.shaft.static_nm)
    except ConvergenceError as err:
        return DesignResult(point.length_total_m, point.voltage_v, point.step_time_s,
                            point.friction_static_n, False, 0, 0.0, 0, 0, math.nan,
                            1.0 / (point.step_time_s + pause), f'the beam model: {err}')
    return DesignResult(point.length_total_m, point.voltage_v, point.step_time_s,
                        point.friction_static_n, run.turned,
                        sum(o.made for o in run.outcomes), math.degrees(run.angles_rad[-1]),
                        run.clashes, run.collisions, margin,
                        1.0 / (point.step_time_s + pause))


def run_grid(points: Sequence[DesignPoint], base: dict, mapper: Callable,
             on_result: Optional[Callable] = None) -> List[DesignResult]:
    """Every point's result, in the points' order. mapper(function, points) yields the
    results in order (a local pool's imap, or a Dask client's); on_result(k, result) is
    called as each arrives (progress)."""
    results = []
    for k, result in enumerate(mapper(functools.partial(evaluate, base=base), points), 1):
        results.append(result)
        if on_result is not None:
            on_result(k, result)
    return results


def summary(results: Sequence[DesignResult], voltage_v: float = STEPPER_MOTOR['pulse_voltage_v'],
            friction_n: float = STEPPER_MOTOR['friction_static_gf'] * GRAM_FORCE_N) -> Dict:
    """Per strip length at voltage_v and friction_n (the chapter's, when on the grid; else
    the nearest): whether some step time turns it, the largest reliable step rate and the
    best margin; the shortest strip that turns, beside the chapter's."""
    volts = min({r.voltage_v for r in results}, key=lambda v: abs(v - voltage_v))
    friction = min({r.friction_static_n for r in results}, key=lambda f: abs(f - friction_n))
    lengths = {}
    for r in results:
        if r.voltage_v != volts or r.friction_static_n != friction:
            continue
        row = lengths.setdefault(r.length_total_m, {'turns': False, 'largest_step_rate_hz':
                                                    0.0, 'best_margin': math.nan,
                                                    'step_times_s': [], 'notes': []})
        if math.isfinite(r.torque_margin):
            row['best_margin'] = max(r.torque_margin, row['best_margin'] if
                                     math.isfinite(row['best_margin']) else -math.inf)
        if r.note and r.note not in row['notes']:
            row['notes'].append(r.note)
        if r.turns:
            row['turns'] = True
            row['step_times_s'].append(r.step_time_s)
            row['largest_step_rate_hz'] = max(row['largest_step_rate_hz'], r.step_rate_hz)
    working = sorted(length for length, row in lengths.items() if row['turns'])
    return {'voltage_v': volts, 'friction_static_n': friction,
            'lengths': {f'{length:.6g}': row for length, row in sorted(lengths.items())},
            'shortest_turning_length_m': working[0] if working else None,
            'chapter_length_m': STEPPER_MOTOR['length_total_m'],
            'chapter_length_turns': lengths.get(STEPPER_MOTOR['length_total_m'],
                                                {}).get('turns')}


def design_markdown(results: Sequence[DesignResult], base: dict) -> str:
    """The study's report: the summary beside the chapter's choice, then every point."""
    s = summary(results)
    count = base['actuator_count']
    lines = [f'# Stepper motor design study ({count} strips, '
             f'{"a pause as long as a step" if count == 2 else "no pause"})', '']
    shortest = s['shortest_turning_length_m']
    chapter = STEPPER_MOTOR
    lines.append(f"At {s['voltage_v']:g} V and {s['friction_static_n'] / GRAM_FORCE_N:g} gf "
                 'static friction: the shortest strip that turns the motor is '
                 + (f'**{shortest * 1e3:g} mm**' if shortest else '**none of the grid**')
                 + f" (the chapter chose {chapter['length_total_m'] * 1e3:g} mm long, "
                 f"{chapter['length_clamped_m'] * 1e3:g} mm clamped, "
                 f"{chapter['width_m'] * 1e3:g} mm wide"
                 + ('' if s['chapter_length_turns'] is None else
                    f"; it {'turns' if s['chapter_length_turns'] else 'does not turn'} here")
                 + ').')
    lines += ['', '| length [mm] | turns | step times that turn [s] | largest step rate '
              '[steps/s] | best torque margin | note |', '|---|---|---|---|---|---|']
    for length, row in s['lengths'].items():
        times = ', '.join(f'{t:g}' for t in row['step_times_s']) or '-'
        margin = f"{row['best_margin']:.2f}" if math.isfinite(row['best_margin']) else '-'
        lines.append(f"| {float(length) * 1e3:g} | {'yes' if row['turns'] else 'no'} | "
                     f"{times} | {row['largest_step_rate_hz']:.3f} | {margin} | "
                     f"{'; '.join(row['notes'])} |")
    lines += ['', '## Every point', '',
              '| length [mm] | V [V] | step [s] | friction [gf] | turns | steps made | '
              'angle [deg] | clashes | collisions | margin | note',
              '|---|---|---|---|---|---|---|---|---|---|---|']
    for r in results:
        lines.append(f'| {r.length_total_m * 1e3:g} | {r.voltage_v:g} | {r.step_time_s:g} | '
                     f'{r.friction_static_n / GRAM_FORCE_N:g} | {"yes" if r.turns else "no"} '
                     f'| {r.steps_made} | {r.angle_deg:.1f} | {r.clashes} | {r.collisions} '
                     f'| {r.torque_margin:.2f} |' + (f' {r.note}' if r.note else ''))
    return '\n'.join(lines) + '\n'


def results_json(results: Sequence[DesignResult], base: dict) -> Dict:
    return {'base': base, 'summary': summary(results),
            'points': [asdict(r) for r in results]}


def chosen_design(results: Sequence[DesignResult]) -> Optional[DesignResult]:
    """The design the study picks: the shortest strip that turns at the summary's voltage
    and friction, at its shortest step time that turns."""
    s = summary(results)
    length = s['shortest_turning_length_m']
    if length is None:
        return None
    return min((r for r in results if r.turns and r.length_total_m == length
                and r.voltage_v == s['voltage_v']
                and r.friction_static_n == s['friction_static_n']),
               key=lambda r: r.step_time_s)


def design_run(result: DesignResult, base: dict, steps: int = 8) -> Dict:
    """One design's run sample by sample on the motor with its lasers (2/3 of the free
    length from the clamp), for the plots: time [s], voltages [V] and laser displacements
    [m] (samples x strips), shaft angle [rad]."""
    clamped = float(base.get('length_clamped_m', STEPPER_MOTOR['length_clamped_m']))
    free = result.length_total_m - clamped
    motor = stepper_motor_from_settings(_motor_settings(base, result, laser_m=2.0 * free / 3.0))
    program = _program(base, result, steps)
    motor.reset()
    period = motor.sample_period_s
    times, volts, lasers, angles = [], [], [], []
    for k in range(round(program.duration_s / period)):
        v = program.voltages_at(k * period)
        sample = motor.advance(v)
        times.append((k + 1) * period)
        volts.append(v)
        lasers.append([a.displacement_m for a in sample.actuators])
        angles.append(sample.angle_rad)
    return {'time_s': times, 'voltages_v': volts, 'displacements_m': lasers,
            'angles_rad': angles}
