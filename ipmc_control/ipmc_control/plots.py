"""Plots of closed-loop experiments (pure: LoopRecords in, PNG out, matplotlib's Agg backend).
Where the records come from (an action result, a bag, the in-process loop) is the caller's
business."""
import pathlib

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .loop_record import LoopRecord  # noqa: E402
from .signals import SIGNALS, gain_units  # noqa: E402


def save_figure(fig, png_path) -> pathlib.Path:
    """Lay the figure out, write it as a PNG (120 dpi), close it; its path."""
    fig.tight_layout()
    png_path = pathlib.Path(png_path)
    fig.savefig(png_path, dpi=120)
    plt.close(fig)
    return png_path


def plot_experiment(record: LoopRecord, png_path, title: str = '',
                    signal: str = 'displacement') -> pathlib.Path:
    """Reference, measurement and voltage against time, J in the title. `signal`: what the
    loop controlled (node_settings.SIGNALS: the laser's displacement, or a joint's angle)."""
    if not len(record):
        raise ValueError('the experiment has no samples to plot')
    what, unit = SIGNALS[signal].what, SIGNALS[signal].unit
    t = record.time_s
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(8, 5.5))
    ax1.plot(t, 1e3 * record.reference_m, 'k--', label='reference')
    ax1.plot(t, 1e3 * record.measurement_m, label='laser' if signal == 'displacement' else what)
    ax1.set_ylabel(f'{what} [m{unit}]')
    ax1.legend(loc='best')
    name = title or pathlib.Path(record.bag_path).name
    ax1.set_title(f'{name}: J = {record.cost_j:.3e} {unit}$^2$')
    ax2.plot(t, record.output_v)
    ax2.set_ylabel('voltage [V]')
    ax2.set_xlabel('time [s]')
    for ax in (ax1, ax2):
        ax.grid(True, alpha=0.3)
    return save_figure(fig, png_path)


def plot_tuning(normal_runs, costs, gains, png_path,
                signal: str = 'displacement') -> pathlib.Path:
    """An IFT session as in Fig. 2.21: the normal experiment of every iteration (initial to
    final, LoopRecords), J per iteration, and the gains. `gains`: dict kp/ki/kd -> list per
    iteration; `signal` as for plot_experiment."""
    what, unit = SIGNALS[signal].what, SIGNALS[signal].unit
    fig = plt.figure(figsize=(10, 6.5))
    top = fig.add_subplot(2, 1, 1)
    for i, run in enumerate(normal_runs):
        if i == 0:
            top.plot(run.time_s, 1e3 * run.reference_m, 'k--', lw=1, label='reference')
        last = i == len(normal_runs) - 1
        top.plot(run.time_s, 1e3 * run.measurement_m, lw=1.6 if last or i == 0 else 0.8,
                 alpha=1.0 if last or i == 0 else 0.5,
                 label='initial' if i == 0 else ('final' if last else None))
    top.set_xlabel('time [s]')
    top.set_ylabel(f'{what} [m{unit}]')
    top.legend(loc='best')
    left, right = fig.add_subplot(2, 2, 3), fig.add_subplot(2, 2, 4)
    left.semilogy(range(len(costs)), costs, 'o-', label='criterion IFT minimised')
    tracking = [run.cost_j for run in normal_runs]
    if len(tracking) == len(costs) and not np.allclose(tracking, costs, rtol=1e-9, atol=0):
        # An effort weight: the criterion is not eq. 2.15's J, which is drawn beside it.
        left.semilogy(range(len(tracking)), tracking, 's--', label='J of eq. 2.15')
        left.legend(loc='best')
    left.set_xlabel('iteration')
    left.set_ylabel(f'J [{unit}$^2$]')
    for name, gain_unit in gain_units(unit).items():
        right.plot(range(len(gains[name])), gains[name], 'o-', label=f'{name} [{gain_unit}]')
    right.set_xlabel('iteration')
    right.legend(loc='best')
    for ax in (top, left, right):
        ax.grid(True, alpha=0.3)
    return save_figure(fig, png_path)


def plot_schedule(targets_m, gains, fit, png_path, chapter=None,
                  unit: str = 'm') -> pathlib.Path:
    """Tuned gains against the target [unit: m, or rad on a joint] with the fitted
    K = a ln(r) + b (as Fig. 2.23); `chapter`: {target: (Kp, Ki, Kd, ...)} drawn as open
    markers."""
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.8))
    r = np.geomspace(min(targets_m), max(targets_m), 200)
    for i, (ax, (name, gain_unit)) in enumerate(zip(axes, gain_units(unit).items())):
        ax.semilogx(1e3 * np.asarray(targets_m), [getattr(g, name) for g in gains], 'o',
                    label='IFT (this rig)')
        ax.semilogx(1e3 * r, [getattr(fit.schedule.gains(x), name) for x in r], '-',
                    label=f'fit, R$^2$ = {fit.r_squared[name]:.2f}')
        if chapter:
            ax.semilogx([1e3 * t for t in chapter], [v[i] for v in chapter.values()], 's',
                        mfc='none', label='chapter, Table 2.3')
        ax.axvline(1e3 * fit.schedule.cutoff_m, color='k', lw=0.8, ls=':')
        ax.set_xlabel(f'target [m{unit}]')
        ax.set_ylabel(f'{name} [{gain_unit}]')
        ax.grid(True, which='both', alpha=0.3)
    axes[0].legend(loc='best', fontsize=8)
    return save_figure(fig, png_path)


def plot_comparison(title, runs, png_path) -> pathlib.Path:
    """Several runs of one reference (`runs`: label -> LoopRecord), overlaid, J in the
    legend."""
    fig, ax = plt.subplots(figsize=(9, 3.8))
    for i, (label, run) in enumerate(runs.items()):
        if i == 0:
            ax.plot(run.time_s, 1e3 * run.reference_m, 'k--', lw=1, label='reference')
        ax.plot(run.time_s, 1e3 * run.measurement_m, lw=1,
                label=f'{label}: J = {run.cost_j:.3g} m$^2$')
    ax.set_xlabel('time [s]')
    ax.set_ylabel('displacement [mm]')
    ax.set_title(title)
    ax.legend(loc='best', fontsize=8)
    ax.grid(True, alpha=0.3)
    return save_figure(fig, png_path)


def plot_recording(recording, loop, png_path, title: str = '') -> pathlib.Path:
    """One experiment (a Recording and, closed loop, its LoopRecord): reference and
    displacement, the error r - y (closed loop), and voltage with current against time."""
    t = recording.time_s - recording.time_s[0] if len(recording) else recording.time_s
    panels = 3 if loop is not None else 2
    fig, axes = plt.subplots(panels, 1, sharex=True, figsize=(8, 2.3 * panels + 1))
    top = axes[0]
    if loop is not None:
        top.plot(loop.time_s, 1e3 * loop.reference_m, 'k--', lw=1, label='reference')
        top.plot(loop.time_s, 1e3 * loop.measurement_m, lw=1, label='laser')
        axes[1].plot(loop.time_s, 1e6 * loop.error_m, lw=1, color='C3')
        axes[1].set_ylabel('error r - y [um]')
        top.set_title(f'{title}: J = {loop.cost_j:.3e} m$^2$')
    else:
        top.plot(t, 1e3 * recording.displacement_m, lw=1, label='laser')
        if recording.measured('force_n'):
            right = top.twinx()
            right.plot(t, 1e3 * recording.force_n, lw=1, color='C2', label='force')
            right.set_ylabel('force [mN]', color='C2')
        top.set_title(f'{title} (open loop)')
    top.set_ylabel('displacement [mm]')
    top.legend(loc='best', fontsize=8)
    bottom = axes[-1]
    bottom.step(t, recording.input_voltage_v, where='post', lw=1, label='voltage')
    bottom.set_ylabel('voltage [V]')
    if recording.measured('current_a'):
        right = bottom.twinx()
        right.plot(t, 1e3 * recording.current_a, lw=1, color='C1')
        right.set_ylabel('current [mA]', color='C1')
    bottom.set_xlabel('time [s]')
    for ax in axes:
        ax.grid(True, alpha=0.3)
    return save_figure(fig, png_path)


def plot_overlay(runs, png_path, title: str = '') -> pathlib.Path:
    """Several experiments' displacement (`runs`: label -> Recording) on one time axis, each
    from its first sample, with the reference where one was recorded."""
    fig, ax = plt.subplots(figsize=(9, 3.8))
    for label, recording in runs.items():
        t = recording.time_s - recording.time_s[0]
        line, = ax.plot(t, 1e3 * recording.displacement_m, lw=1, label=label)
        if recording.measured('reference_m'):
            ax.plot(t, 1e3 * recording.reference_m, '--', lw=0.8, color=line.get_color())
    ax.set_xlabel('time [s]')
    ax.set_ylabel('displacement [mm] (dashed: reference)')
    ax.set_title(title)
    ax.legend(loc='best', fontsize=7)
    ax.grid(True, alpha=0.3)
    return save_figure(fig, png_path)


def plot_chapter_case(results, png_path) -> pathlib.Path:
    """J simulated / J chapter per chapter experiment, one marker per variant, log scale,
    with the 30% band: where each variant departs from the chapter's rig."""
    names = list(results)
    rows = results[names[0]]['rows']
    fig, ax = plt.subplots(figsize=(13, 5))
    x = np.arange(len(rows))
    ax.axhspan(1 / 1.3, 1.3, color='g', alpha=0.12, label='within 30%')
    ax.axhline(1.0, color='g', lw=0.8)
    for k, name in enumerate(names):
        ratios = [r['ratio'] for r in results[name]['rows']]
        fit = results[name].get('fit') or {}
        label = name + (' (fitted on all 24)' if fit.get('fit_on') == 'all' else '')
        # tab20's dark shades for the first ten, then its light ones with another marker:
        # the default cycle of ten repeats, and the eleventh variant took the first's colour.
        color = plt.cm.tab20((2 * k + k // 10) % 20)
        ax.semilogy(x + 0.08 * (k - len(names) / 2), ratios, 'os'[(k // 10) % 2], ms=4,
                    color=color, label=label)
    ax.axvline(sum(r['table'] == 'table_2_3' for r in rows) - 0.5, color='k', lw=0.6)
    ax.set_xticks(x)
    ax.set_xticklabels([r['name'].replace('table_2_3 ', '') for r in rows], rotation=70,
                       ha='right', fontsize=7)
    ax.set_ylabel('J simulated / J chapter')
    ax.set_title('The chapter\'s closed-loop J against the simulated rig (left: Table 2.3, '
                 'fitted on; right: section 2.4.6, held out)', fontsize=9)
    ax.grid(True, which='both', axis='y', alpha=0.3)
    # Outside the axes: inside, it hid the Table 2.3 points of the first targets.
    ax.legend(fontsize=7, loc='upper left', bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
    return save_figure(fig, png_path)
