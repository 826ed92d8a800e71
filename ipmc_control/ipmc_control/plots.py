"""Plots of recorded experiments (pure: reads the bag, draws with matplotlib's Agg backend)."""
import pathlib

import matplotlib
matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .bags import read_experiment  # noqa: E402


def _save(fig, png_path) -> pathlib.Path:
    fig.tight_layout()
    png_path = pathlib.Path(png_path)
    fig.savefig(png_path, dpi=120)
    plt.close(fig)
    return png_path


def plot_experiment(bag_path, png_path) -> pathlib.Path:
    """Reference, measurement and voltage against time, J in the title."""
    data = read_experiment(bag_path)
    ctrl = data.topics.get('/controller_state')
    if not ctrl:
        raise ValueError(f"'{bag_path}' holds no controller states")
    t = ctrl['stamp_s'] - ctrl['stamp_s'][0]
    cost = float(np.sum(ctrl['error'] ** 2) / (2 * ctrl['error'].size))
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(8, 5.5))
    ax1.plot(t, 1e3 * ctrl['reference'], 'k--', label='reference')
    ax1.plot(t, 1e3 * ctrl['measurement'], label='laser')
    ax1.set_ylabel('displacement [mm]')
    ax1.legend(loc='best')
    ax1.set_title(f'{pathlib.Path(bag_path).name}: J = {cost:.3e} m$^2$')
    ax2.plot(t, ctrl['output'])
    ax2.set_ylabel('voltage [V]')
    ax2.set_xlabel('time [s]')
    for ax in (ax1, ax2):
        ax.grid(True, alpha=0.3)
    return _save(fig, png_path)


def plot_tuning(normal_bags, costs, gains, png_path) -> pathlib.Path:
    """An IFT session as in Fig. 2.21: the normal experiment of every iteration (initial to
    final), J per iteration, and the gains. `gains`: dict kp/ki/kd -> list per iteration."""
    fig = plt.figure(figsize=(10, 6.5))
    top = fig.add_subplot(2, 1, 1)
    for i, bag in enumerate(normal_bags):
        ctrl = read_experiment(bag).topics['/controller_state']
        t = ctrl['stamp_s'] - ctrl['stamp_s'][0]
        if i == 0:
            top.plot(t, 1e3 * ctrl['reference'], 'k--', lw=1, label='reference')
        last = i == len(normal_bags) - 1
        top.plot(t, 1e3 * ctrl['measurement'], lw=1.6 if last or i == 0 else 0.8,
                 alpha=1.0 if last or i == 0 else 0.5,
                 label='initial' if i == 0 else ('final' if last else None))
    top.set_xlabel('time [s]')
    top.set_ylabel('displacement [mm]')
    top.legend(loc='best')
    left, right = fig.add_subplot(2, 2, 3), fig.add_subplot(2, 2, 4)
    left.semilogy(range(len(costs)), costs, 'o-')
    left.set_xlabel('iteration')
    left.set_ylabel('J [m$^2$]')
    for name, unit in (('kp', 'V/m'), ('ki', 'V/(m s)'), ('kd', 'V s/m')):
        right.plot(range(len(gains[name])), gains[name], 'o-', label=f'{name} [{unit}]')
    right.set_xlabel('iteration')
    right.legend(loc='best')
    for ax in (top, left, right):
        ax.grid(True, alpha=0.3)
    return _save(fig, png_path)


def plot_schedule(targets_m, gains, fit, png_path, chapter=None) -> pathlib.Path:
    """Tuned gains against the target with the fitted K = a ln(r) + b (as Fig. 2.23);
    `chapter`: {target: (Kp, Ki, Kd, ...)} drawn as open markers."""
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.8))
    r = np.geomspace(min(targets_m), max(targets_m), 200)
    for i, (ax, (name, unit)) in enumerate(zip(axes, (('kp', 'V/m'), ('ki', 'V/(m s)'),
                                                      ('kd', 'V s/m')))):
        ax.semilogx(1e3 * np.asarray(targets_m), [getattr(g, name) for g in gains], 'o',
                    label='IFT (this rig)')
        ax.semilogx(1e3 * r, [getattr(fit.schedule.gains(x), name) for x in r], '-',
                    label=f'fit, R$^2$ = {fit.r_squared[name]:.2f}')
        if chapter:
            ax.semilogx([1e3 * t for t in chapter], [v[i] for v in chapter.values()], 's',
                        mfc='none', label='chapter, Table 2.3')
        ax.axvline(1e3 * fit.schedule.cutoff_m, color='k', lw=0.8, ls=':')
        ax.set_xlabel('target [mm]')
        ax.set_ylabel(f'{name} [{unit}]')
        ax.grid(True, which='both', alpha=0.3)
    axes[0].legend(loc='best', fontsize=8)
    return _save(fig, png_path)


def plot_comparison(title, bags, png_path) -> pathlib.Path:
    """Several runs of one reference (`bags`: label -> bag), overlaid, J in the legend."""
    fig, ax = plt.subplots(figsize=(9, 3.8))
    for i, (label, bag) in enumerate(bags.items()):
        ctrl = read_experiment(bag).topics['/controller_state']
        t = ctrl['stamp_s'] - ctrl['stamp_s'][0]
        if i == 0:
            ax.plot(t, 1e3 * ctrl['reference'], 'k--', lw=1, label='reference')
        cost = float(np.mean(ctrl['error'] ** 2) / 2)
        ax.plot(t, 1e3 * ctrl['measurement'], lw=1, label=f'{label}: J = {cost:.3g} m$^2$')
    ax.set_xlabel('time [s]')
    ax.set_ylabel('displacement [mm]')
    ax.set_title(title)
    ax.legend(loc='best', fontsize=8)
    ax.grid(True, alpha=0.3)
    return _save(fig, png_path)
