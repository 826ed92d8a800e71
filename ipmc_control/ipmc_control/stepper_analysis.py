"""Figures of a recorded stepper motor run (pure): every step made or missed, how fast the
shaft turned, what each strip drew. The run's program is rebuilt from its metadata
(run_stepper writes it), and the steps are judged as the sequencer judges them live
(stepper_sequence.step_outcomes)."""
import math
from typing import Dict

from ipmc_recordings.recording import DeviceRecording
import numpy as np

from .stepper_sequence import program_of_run, step_outcomes


def stepper_figures(id_: str, recording: DeviceRecording) -> Dict:
    """The run's steps (made, turned [deg]), the made steps' count, the mean shaft speed
    over the run [deg/s], and per strip the peak current [A] and electrical energy [J]."""
    figures = {'id': id_, 'strips': recording.actuator_count,
               'duration_s': float(recording.time_s[-1] - recording.time_s[0])}
    if recording.program:
        program = program_of_run(recording.program)
        outcomes = step_outcomes(program, list(recording.time_s - recording.time_s[0]),
                                 list(recording.angle_rad))
        figures.update(
            steps_planned=len(program.pushes), steps_made=sum(o.made for o in outcomes),
            steps=[{'step': o.step + 1, 'strip': o.strip, 'made': o.made,
                    'turned_deg': math.degrees(o.turned_rad)} for o in outcomes],
            step_time_s=program.step_time_s, pause_s=program.pause_s,
            voltage_v=program.voltage_v)
    angle = recording.angle_rad[np.isfinite(recording.angle_rad)]
    turned = math.degrees(float(angle[-1] - angle[0])) if angle.size else math.nan
    figures['turned_deg'] = turned
    figures['mean_speed_deg_s'] = turned / figures['duration_s'] if figures['duration_s'] else \
        math.nan
    dt = np.diff(recording.time_s)
    volts, amps = recording.input_voltage_v[:-1], recording.current_a[:-1]
    power = np.where(np.isfinite(volts * amps), volts * amps, 0.0)
    figures['peak_current_a'] = [float(np.nanmax(np.abs(recording.current_a[:, j])))
                                 for j in range(recording.actuator_count)]
    figures['energy_j'] = [float(np.sum(power[:, j] * dt)) for j in range(recording.actuator_count)]
    return figures
