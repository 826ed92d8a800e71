"""model_figures: reproduce the chapter's model figures (2.8-2.12) as PNGs with a summary.

    ros2 run ipmc_sim model_figures --parameters config/materials/nafion_pt_table_2_2.yaml --out DIR
"""
import argparse
import sys

import numpy as np

from ipmc_common.errors import IpmcError
from ipmc_common.output import writes_reported

from .. import report, studies
from ..model.parameters import load_parameters
from ..model.plant import Plant

G = report.GRAM_FORCE_N
VOLTAGES = (1.0, 2.0, 3.0)
FREQUENCIES = (0.2, 0.1, 0.025)


def _plt():
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    return plt


def fig_steps(out, plant, title_prefix, name):
    """Figs. 2.8/2.9 (and 2.12 for other lengths): current, blocked force, displacement."""
    plt = _plt()
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
    for v in VOLTAGES:
        r = studies.step_response(plant, v, rate_hz=10.0)
        axes[0].plot(r.time_s, 1e3 * r.current_a, label=f'{v:g} V')
        axes[1].plot(r.time_s, r.blocked_force_n / G, label=f'{v:g} V')
        axes[2].plot(r.time_s, 1e3 * r.tip_displacement_m, label=f'{v:g} V')
    for ax, label in zip(axes, ('current [mA]', 'blocked force [gf]', 'tip displacement [mm]')):
        ax.set_xlabel('time [s]')
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        ax.legend()
    axes[0].set_yscale('log')
    fig.suptitle(title_prefix)
    fig.tight_layout()
    fig.savefig(out.file(name), dpi=110, format='png')
    plt.close(fig)


def fig_hysteresis(out, plant):
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for f in FREQUENCIES:
        v, i, y = studies.hysteresis(plant, f)
        axes[0].plot(v, 1e3 * i, label=f'{f:g} Hz')
        axes[1].plot(v, 1e3 * y, label=f'{f:g} Hz')
    axes[0].set_ylabel('current [mA]')
    axes[1].set_ylabel('tip displacement [mm]')
    for ax in axes:
        ax.set_xlabel('input voltage [V]')
        ax.grid(True, alpha=0.3)
        ax.legend()
    fig.suptitle('Fig. 2.10 equivalent: +/-3 V sinusoids over 60 s')
    fig.tight_layout()
    fig.savefig(out.file('fig_2_10_hysteresis.png'), dpi=110, format='png')
    plt.close(fig)


def fig_force_displacement(out, plant):
    plt = _plt()
    d = np.linspace(-3e-3, 3e-3, 13)
    fig, ax = plt.subplots(figsize=(6, 4.5))
    rows = {}
    for v in (-3.0, -2.0, -1.0, 0.0, 1.0, 2.0, 3.0):
        f = studies.peak_force_at_displacements(plant, v, d)
        rows[v] = f
        ax.plot(1e3 * d, f / G, 'o-' if v == 0 else '.-',
                label='passive 0 V' if v == 0 else f'{v:+g} V peak')
    ax.set_xlabel('imposed tip displacement [mm]')
    ax.set_ylabel('force on the stop [gf]')
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title('Fig. 2.11 equivalent: peak blocked force at imposed displacements')
    fig.tight_layout()
    fig.savefig(out.file('fig_2_11_force_displacement.png'), dpi=110, format='png')
    plt.close(fig)
    return d, rows


def magnitude_rows(plant):
    return [studies.step_magnitudes(plant, v) for v in VOLTAGES]


def table_markdown(title, rows):
    lines = [f'### {title}', '',
             '| V [V] | peak I [mA] | I at 60 s [mA] | steady I [mA] | peak y [mm] (at t [s]) '
             '| y at 60 s [mm] | peak blocked F [gf] | F at 60 s [gf] |',
             '|---|---|---|---|---|---|---|---|']
    for m in rows:
        lines.append(f'| {m.voltage_v:g} | {1e3 * m.peak_current_a:.1f} | '
                     f'{1e3 * m.final_current_a:.2f} | {1e3 * m.steady_current_a:.3f} | '
                     f'{1e3 * m.peak_displacement_m:.3f} ({m.peak_time_s:.1f}) | '
                     f'{1e3 * m.final_displacement_m:.3f} | {m.peak_blocked_force_n / G:.2f} | '
                     f'{m.final_blocked_force_n / G:.2f} |')
    return lines + ['']


def _main(argv) -> int:
    parser = argparse.ArgumentParser(prog='model_figures', description=__doc__.splitlines()[0])
    parser.add_argument('--parameters', required=True, help='material parameter YAML')
    parser.add_argument('--out', required=True, help='output folder')
    args = parser.parse_args(argv)
    try:
        params = load_parameters(args.parameters)
    except IpmcError as err:
        print(f'model_figures: {err}', file=sys.stderr)
        return 2
    try:
        out = report.OutputFolder(args.out)
    except IpmcError as err:
        print(f'model_figures: {err}', file=sys.stderr)
        return 2
    try:
        base = Plant(params.identification_geometry, params)
        fig_steps(out, base, 'Figs. 2.8/2.9 equivalent: 24 mm sample, 1-3 V steps',
                  'fig_2_8_2_9_steps.png')
        fig_hysteresis(out, base)
        fig_force_displacement(out, base)
        md = ['# Model figures (chapter section 2.2.4)', '']
        data = {}
        samples = [('24 mm (identification sample)', base)]
        for length in (0.030, 0.035):
            plant = studies.scaled_plant(params, length)
            fig_steps(out, plant, f'Fig. 2.12 equivalent: {1e3 * length:g} mm sample, 5 mm '
                      'clamped', f'fig_2_12_{1e3 * length:g}mm.png')
            samples.append((f'{1e3 * length:g} mm, 5 mm clamped', plant))
        for title, plant in samples:
            rows = magnitude_rows(plant)
            md += table_markdown(title, rows)
            data[title] = [m.__dict__ for m in rows]
        md += ['Hysteresis loop areas (one period, the last in 60 s):', '',
               '| f [Hz] | current loop [mA V] | displacement loop [mm V] |', '|---|---|---|']
        for f in FREQUENCIES:
            v, i, y = studies.hysteresis(base, f)
            period = int(round(200.0 / f))
            sl = slice(v.size - period, v.size)
            md.append(f'| {f:g} | {1e3 * studies.loop_area(v[sl], i[sl]):.2f} | '
                      f'{1e3 * studies.loop_area(v[sl], y[sl]):.3f} |')
        out.write_text('summary.md', '\n'.join(md) + '\n')
        out.write_json('summary.json', data)
        out.commit()
    except IpmcError as err:
        out.discard()
        print(f'model_figures: {err}', file=sys.stderr)
        return 2
    except BaseException:
        out.discard()
        raise
    print(f'model_figures: wrote figures and summary.md to {out.path}')
    print('\n'.join(md))
    return 0


def main(argv=None) -> int:
    with writes_reported('model_figures'):
        return _main(argv)


if __name__ == '__main__':
    sys.exit(main())
