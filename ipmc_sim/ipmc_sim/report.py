"""Turn simulation results into files: a CSV of every signal, PNG plots, summary.json.

Files are written under temporary names and renamed only when all are complete, so a failed
run never leaves a half-written output folder behind.
"""
import csv
import json
import os
import pathlib

import numpy as np

from ipmc_common.output import output_folder

GRAM_FORCE_N = 9.80665e-3


def columns(result) -> dict:
    """Every per-sample signal of a SimulationResult, by CSV column name (SI units)."""
    table = {
        'time_s': result.time_s,
        'command_v': result.command_v,
        'voltage_v': result.voltage_v,
        'current_a': result.current_a,
        'current_clamped_a': result.current_clamped_a,
        'current_beam_a': result.current_beam_a,
        'beam_voltage_v': result.beam_voltage_v,
        'power_w': result.power_w,
        'stress_pa': result.stress_pa,
        'moment_nm': result.moment_nm,
        'tip_displacement_m': result.tip_displacement_m,
        'tip_angle_rad': result.tip_angle_rad,
        'tip_x_m': result.tip_x_m,
    }
    if result.sensor_m is not None:
        table['sensor_displacement_m'] = result.sensor_m
    if result.blocked_force_n is not None:
        table['blocked_force_n'] = result.blocked_force_n
    table['clipped'] = result.clipped.astype(int)
    table['extrapolated'] = result.extrapolated.astype(int)
    return table


def _peak(signal: np.ndarray) -> float:
    """The value of largest magnitude, sign kept."""
    return float(signal[np.argmax(np.abs(signal))])


def summary(result) -> dict:
    out = {
        'samples': int(result.time_s.size),
        'duration_s': float(result.time_s[-1] + (result.time_s[1] - result.time_s[0]
                                                  if result.time_s.size > 1 else 0.0)),
        'peak_current_a': _peak(result.current_a),
        'final_current_a': float(result.current_a[-1]),
        'peak_tip_displacement_m': _peak(result.tip_displacement_m),
        'final_tip_displacement_m': float(result.tip_displacement_m[-1]),
        'peak_tip_angle_rad': _peak(result.tip_angle_rad),
        'energy_j': result.energy_j,
        'peak_power_w': _peak(result.power_w),
        'any_clipped': bool(result.clipped.any()),
        'any_extrapolated': bool(result.extrapolated.any()),
    }
    if result.blocked_force_n is not None:
        out['peak_blocked_force_n'] = _peak(result.blocked_force_n)
        out['final_blocked_force_n'] = float(result.blocked_force_n[-1])
        out['peak_blocked_force_gf'] = out['peak_blocked_force_n'] / GRAM_FORCE_N
    if result.sensor_m is not None:
        finite = result.sensor_m[np.isfinite(result.sensor_m)]
        out['peak_sensor_displacement_m'] = _peak(finite) if finite.size else None
        out['sensor_samples_without_reading'] = int(result.sensor_m.size - finite.size)
    return out


def plot_result(path, result, title: str):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    t = result.time_s
    panels = [('voltage [V]', [(result.voltage_v, 'applied')]),
              ('current [mA]', [(1e3 * result.current_a, 'total'),
                                (1e3 * result.current_clamped_a, 'clamped I_C'),
                                (1e3 * result.current_beam_a, 'beam I_B')]),
              ('tip displacement [mm]', [(1e3 * result.tip_displacement_m, 'free tip')]
               + ([(1e3 * result.sensor_m, 'laser')] if result.sensor_m is not None else []))]
    if result.blocked_force_n is not None:
        panels.append(('blocked force [gf]',
                       [(result.blocked_force_n / GRAM_FORCE_N, 'tip held at 0')]))
    fig, axes = plt.subplots(len(panels), 1, sharex=True, figsize=(8, 2.2 * len(panels)))
    for ax, (label, lines) in zip(axes, panels):
        for y, name in lines:
            ax.plot(t, y, label=name)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        if len(lines) > 1:
            ax.legend(fontsize=8)
    axes[-1].set_xlabel('time [s]')
    axes[0].set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110, format='png')
    plt.close(fig)


class OutputFolder:
    """Collects files as <name>.partial and renames them all at `commit()`."""

    def __init__(self, path):
        self.path = output_folder(path)        # ConfigError when it cannot take the files
        self.pending = []

    def file(self, name: str) -> pathlib.Path:
        partial = self.path / (name + '.partial')
        self.pending.append((partial, self.path / name))
        return partial

    def write_csv(self, name: str, table: dict):
        with self.file(name).open('w', newline='') as f:
            writer = csv.writer(f)
            writer.writerow(table)
            writer.writerows(zip(*(np.asarray(c).tolist() for c in table.values())))

    def write_json(self, name: str, data):
        self.file(name).write_text(json.dumps(data, indent=2) + '\n')

    def write_text(self, name: str, text: str):
        self.file(name).write_text(text)

    def commit(self):
        for partial, final in self.pending:
            os.replace(partial, final)
        self.pending = []

    def discard(self):
        for partial, _ in self.pending:
            partial.unlink(missing_ok=True)
        self.pending = []
