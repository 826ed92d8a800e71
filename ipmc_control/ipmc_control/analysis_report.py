"""The Markdown report of `analyze` (pure): a summary table of the experiments, then per
experiment its set-point changes and segments, per IFT session its iterations, per sweep its
schedule. Values that do not apply are '-', a run that never settled says 'never'.
"""
import math
from typing import List

from .analysis import ExperimentAnalysis
from .signals import gain_units


def _f(value, spec: str, scale: float = 1.0) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return '-'
    return format(value * scale, spec)


def _settling(value) -> str:
    return 'never' if value is None or not math.isfinite(value) else f'{value:.1f}'


def summary_table(analyses: List[ExperimentAnalysis], pictures: dict) -> List[str]:
    lines = ['| experiment | samples | J [m^2] | worst overshoot [%] | slowest settling [s] | '
             'RMS u [V] | sum abs(du) [V] | jumps > 1 V [%] | oscillation [um] | energy [J] | '
             'plot |',
             '|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|']
    for a in analyses:
        overshoot = max((s.overshoot_percent for s in a.steps), default=None)
        settling = [s.settling_s for s in a.steps]
        slowest = ('never' if any(not math.isfinite(s) for s in settling)
                   else _f(max(settling), '.1f') if settling else '-')
        lines.append(f'| {a.id} | {a.samples} | {_f(a.cost_j, ".3e")} | '
                     f'{_f(overshoot, ".1f")} | {slowest} | {_f(a.voltage_rms_v, ".3f")} | '
                     f'{_f(a.voltage_variation_v, ".1f")} | '
                     f'{_f(a.voltage_jump_fraction, ".1f", 100.0)} | '
                     f'{_f(a.oscillation_rms_m, ".1f", 1e6)} | {_f(a.energy_j, ".4g")} | '
                     f'![]({pictures.get(a.id, "")}) |')
    return lines


def experiment_section(a: ExperimentAnalysis) -> List[str]:
    lines = [f'### {a.id}', '',
             f'{a.samples} samples over {a.duration_s:.1f} s; J = {_f(a.cost_j, ".4e")} m^2; '
             f'RMS voltage {_f(a.voltage_rms_v, ".3f")} V, peak {_f(a.voltage_peak_v, ".2f")} '
             f'V; electrical energy {_f(a.energy_j, ".4g")} J (in: '
             f'{_f(a.energy_in_j, ".4g")} J), mean power {_f(a.mean_power_w, ".4g")} W.'
             + ('' if a.voltage_jump_fraction is None else
                f' Chatter: the voltage jumps by more than 1 V on '
                f'{_f(a.voltage_jump_fraction, ".1f", 100.0)}% of the samples; the '
                f'displacement oscillates by {_f(a.oscillation_rms_m, ".1f", 1e6)} um rms '
                'about its 5-sample moving mean.'), '']
    if a.steps:
        lines += ['| t [s] | from [mm] | to [mm] | overshoot [%] | settling [s] | '
                  'steady-state error [um] |', '|---:|---:|---:|---:|---:|---:|']
        lines += [f'| {s.time_s:.1f} | {s.from_m * 1e3:.3f} | {s.to_m * 1e3:.3f} | '
                  f'{s.overshoot_percent:.1f} | {_settling(s.settling_s)} | '
                  f'{_f(s.steady_state_error_m, ".1f", 1e6)} |' for s in a.steps]
        lines.append('')
    if a.segments:
        lines += ['| segment [s] | mean reference [mm] | RMS error [um] |', '|---|---:|---:|']
        lines += [f'| {s.start_s:.1f} - {s.end_s:.1f} | {s.reference_m * 1e3:.3f} | '
                  f'{_f(s.rms_error_m, ".1f", 1e6)} |' for s in a.segments]
        lines.append('')
    return lines


def session_section(name: str, session, picture: str) -> List[str]:
    u, g = session.unit, gain_units(session.unit)
    lines = [f'### IFT session {name}', '',
             f'J fell by {session.improvement_percent:.1f}% (Fig. 2.21 style: {picture}).', '',
             f'| iteration | Kp [{g["kp"]}] | Ki [{g["ki"]}] | Kd [{g["kd"]}] | J [{u}^2] | '
             f'J from its bag [{u}^2] |', '|---:|---:|---:|---:|---:|---:|']
    for row, run in zip(session.rows, session.normal_runs):
        lines.append(f'| {row["iteration"]} | {row["kp"]:.2f} | {row["ki"]:.2f} | '
                     f'{row["kd"]:.2f} | {row["cost_j"]:.4e} | {run.cost_j:.4e} |')
    return lines + ['', f'![]({picture})', '']


def sweep_section(name: str, sweep, picture: str) -> List[str]:
    s, fit = sweep.fit.schedule, sweep.fit
    u, g = sweep.unit, gain_units(sweep.unit)
    lines = [f'### Sweep {name}', '',
             f'| target [m{u}] | Kp [{g["kp"]}] | Ki [{g["ki"]}] | Kd [{g["kd"]}] | '
             f'J initial [{u}^2] | J final [{u}^2] |', '|---:|---:|---:|---:|---:|---:|']
    for row in sweep.rows:
        lines.append(f'| {row["target_m"] * 1e3:g} | {row["kp"]:.2f} | {row["ki"]:.2f} | '
                     f'{row["kd"]:.2f} | {row["cost_j_initial"]:.3e} | '
                     f'{row["cost_j_final"]:.3e} |')
    lines += ['', f'Schedule K = a ln(r) + b above {s.cutoff_m * 1e3:g} m{u}: '
              + '; '.join(f'{name} a = {getattr(s, name)[0]:.2f}, b = {getattr(s, name)[1]:.2f} '
                          f'(R^2 {fit.r_squared[name]:.2f})' for name in ('kp', 'ki', 'kd')),
              '', f'![]({picture})', '']
    return lines


def stepper_section(figures: dict, picture: str) -> List[str]:
    """One stepper motor run: its steps, its speed, what each strip drew."""
    lines = [f"### {figures['id']} (stepper motor, {figures['strips']} strips)", '']
    if 'steps_planned' in figures:
        missed = [s for s in figures['steps'] if not s['made']]
        lines.append(f"{figures['steps_made']} of {figures['steps_planned']} steps made "
                     f"({figures['voltage_v']:g} V, {figures['step_time_s']:g} s steps, "
                     f"{figures['pause_s']:g} s pauses)"
                     + (': missed ' + ', '.join(f"step {s['step']} (strip {s['strip']}, "
                                                f"{s['turned_deg']:.1f} deg)" for s in missed)
                        if missed else '') + '.')
    lines.append(f"The shaft turned {figures['turned_deg']:.1f} deg in "
                 f"{figures['duration_s']:.1f} s ({figures['mean_speed_deg_s']:.2f} deg/s). "
                 'Per strip, peak current '
                 + ', '.join(f'{1e3 * a:.1f}' for a in figures['peak_current_a'])
                 + ' mA; electrical energy ' + ', '.join(f'{e:.2f}' for e in figures['energy_j'])
                 + ' J.')
    return lines + ['', f'![]({picture})', '']


def report_markdown(analyses, pictures, sessions, sweeps, overlay: str,
                    unreadable, stepper_runs=()) -> str:
    lines = ['# Analysis', '',
             'J is eq. 2.15 over the controller\'s samples; overshoot and settling (into '
             '+-5% of the step, at least 10 um) per set-point change; steady-state error is '
             'the mean r - y over the last 10% of the time to the next change; energy is '
             'sum V I dt from the samples.', '']
    if analyses:
        lines += ['## Experiments', ''] + summary_table(analyses, pictures) + ['']
        if overlay:
            lines += [f'Overlay: ![]({overlay})', '']
        for a in analyses:
            lines += experiment_section(a)
    if stepper_runs:
        lines += ['## Stepper motor runs', '']
        for figures, picture in stepper_runs:
            lines += stepper_section(figures, picture)
    if sessions or sweeps:
        lines += ['## Tuning', '']
        for name, (session, picture) in sessions.items():
            lines += session_section(name, session, picture)
        for name, (sweep, picture) in sweeps.items():
            lines += sweep_section(name, sweep, picture)
    if unreadable:
        lines += ['## Not read', ''] + [f'- {p}' for p in unreadable] + ['']
    return '\n'.join(lines) + '\n'
