"""Plots of the stepper motor (pure: arrays in, PNG out, matplotlib's Agg backend): a run
as in the chapter's Figs. 2.14 and 2.18, and the design study's margins and rates."""
import math
import pathlib
from typing import Sequence

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .plots import save_figure  # noqa: E402


def plot_stepper_run(time_s, voltages_v, displacements_m, angles_rad, png_path,
                     title: str = '') -> pathlib.Path:
    """Every strip's voltage and laser displacement (one panel each, as Fig. 2.14 (a), (b))
    and the shaft angle (Fig. 2.14 (c), Fig. 2.18) against time. voltages_v and
    displacements_m: samples x strips."""
    voltages_v, displacements_m = np.asarray(voltages_v), np.asarray(displacements_m)
    count = voltages_v.shape[1]
    fig, axes = plt.subplots(count + 1, 1, sharex=True, figsize=(8, 1.8 * count + 2.4))
    for j in range(count):
        ax = axes[j]
        ax.plot(time_s, 1e3 * displacements_m[:, j], label='laser displacement')
        ax.set_ylabel(f'IPMC {j + 1}\n[mm]')
        twin = ax.twinx()
        twin.step(time_s, voltages_v[:, j], 'C1', where='post', alpha=0.6, label='voltage')
        twin.set_ylabel('[V]')
        if j == 0:
            ax.legend(loc='upper left', fontsize=8)
            twin.legend(loc='upper right', fontsize=8)
    axes[-1].plot(time_s, np.degrees(angles_rad), 'k')
    turns = max(1, math.ceil(np.degrees(np.nanmax(angles_rad)) / 45.0))
    axes[-1].set_yticks(45.0 * np.arange(turns + 1))
    axes[-1].set_ylabel('shaft [deg]')
    axes[-1].set_xlabel('time [s]')
    for ax in axes:
        ax.grid(True, alpha=0.3)
    if title:
        axes[0].set_title(title)
    return save_figure(fig, png_path)


def plot_stepper_design(results: Sequence, png_path) -> pathlib.Path:
    """Per step time: the torque margin and the step rate of the turning points against the
    strip length (the design study's rows, studies/stepper_design.py)."""
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
    keys = sorted({(r.voltage_v, r.friction_static_n, r.step_time_s) for r in results})
    for volts, friction, step in keys:
        rows = sorted((r for r in results if (r.voltage_v, r.friction_static_n,
                                               r.step_time_s) == (volts, friction, step)),
                      key=lambda r: r.length_total_m)
        lengths = [1e3 * r.length_total_m for r in rows]
        label = f'{step:g} s' + (f', {volts:g} V' if len({k[0] for k in keys}) > 1 else '')
        line, = ax1.plot(lengths, [r.torque_margin for r in rows], 'o-', label=label)
        ax2.plot(lengths, [r.step_rate_hz if r.turns else np.nan for r in rows], 'o-',
                 color=line.get_color())
    ax1.axhline(1.0, color='k', lw=0.8, ls='--')
    ax1.set_yscale('log')
    ax1.set_ylabel('torque margin over\nstatic friction')
    ax1.legend(title='step time', fontsize=8)
    ax2.set_ylabel('step rate where it turns\n[steps/s]')
    ax2.set_xlabel('strip length, total [mm]')
    for ax in (ax1, ax2):
        ax.grid(True, alpha=0.3)
    return save_figure(fig, png_path)
