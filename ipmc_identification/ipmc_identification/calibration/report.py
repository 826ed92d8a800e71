"""The files a calibration leaves: DIR/parameters.yaml (the material file the model loads),
DIR/calibration.json (every number), DIR/report.md with a PNG per recording."""
from dataclasses import asdict
import math
import pathlib
from typing import Dict

import numpy as np
import yaml

from ipmc_sim.model.parameters import parameters_to_mapping

from .fit import Calibration
from .parametrization import LINEAR, SCALARS
from .predictions import RecordingModel, nrmse

FORMAT = 'ipmc-calibration-1'
UNITS = {'current_a': (1e3, 'mA'), 'force_n': (1e3, 'mN'), 'displacement_m': (1e3, 'mm')}


def json_number(x):
    """A float for JSON, None for NaN and inf (JSON has neither)."""
    return None if x is None or not math.isfinite(float(x)) else float(x)


def _covariance(cal: Calibration) -> np.ndarray:
    """Covariance of all coordinates (zero rows for those not fitted)."""
    n = cal.theta.size
    cov = np.zeros((n, n))
    idx = np.flatnonzero(cal.fitted)
    std = cal.std_error[idx]
    cov[np.ix_(idx, idx)] = cal.correlation * np.outer(std, std)
    return cov


def parameter_table(cal: Calibration) -> Dict[str, dict]:
    """Per material file key: fitted value(s), standard error(s) (delta method from the
    coordinates), initial value(s), and whether the recordings identify it."""
    par, cov, out = cal.parametrization, _covariance(cal), {}
    for i, (key, field) in enumerate(SCALARS.items()):
        value = getattr(cal.params, field)
        out[key] = {'value': value,
                    'std_error': json_number(value * cal.std_error[i]) if cal.fitted[i] else None,
                    'initial': getattr(cal.initial, field),
                    'identifiable': bool(cal.fitted[i])}
    v_ref = par.reference_v
    for j, (key, field) in enumerate(LINEAR.items()):
        u, s = 3 + 2 * j, 4 + 2 * j
        line, p_ref = getattr(cal.params, field), math.exp(cal.theta[u])
        # slope = p_ref sigma, intercept = p_ref (1 - sigma V_ref); u = log p_ref.
        grads = {'slope': np.array([line.slope, p_ref]),
                 'intercept': np.array([line.intercept, -p_ref * v_ref])}
        block = cov[np.ix_([u, s], [u, s])]
        entry = {'slope': line.slope, 'intercept': line.intercept}
        for name, g in grads.items():
            entry[f'{name}_std_error'] = (json_number(math.sqrt(max(g @ block @ g, 0.0)))
                                          if cal.fitted[u] and cal.fitted[s] else None)
        first = getattr(cal.initial, field)
        entry['initial'] = {'slope': first.slope, 'intercept': first.intercept}
        entry['identifiable'] = bool(cal.fitted[u] and cal.fitted[s])
        out[key] = entry
    return out


def calibration_document(cal: Calibration, models, holdout, initial_path) -> dict:
    par = cal.parametrization
    fitted_names = [n for n, f in zip(cal.names, cal.fitted) if f]

    def recordings(group, nrmse):
        return {m.name: {'path': m.recording.info.source_file,
                         'condition': m.recording.info.condition,
                         'samples': len(m.recording),
                         'channels': {c: {'nrmse': json_number(nrmse[m.name][c]),
                                          'nrmse_initial': json_number(_initial_nrmse(cal, m, c))}
                                      for c in m.channels}}
                for m in group}
    return {
        'format': FORMAT,
        'initial': str(initial_path),
        'parameters_file': 'parameters.yaml',
        'reference_voltage_v': par.reference_v,
        'identified_voltage_max_v': par.base.identified_voltage_max_v,
        'recorded_geometries': {m.name: asdict(m.recording.info.geometry)
                                for m in list(models) + list(holdout)},
        'identification_geometry': asdict(par.base.identification_geometry),
        'parameters': parameter_table(cal),
        'coordinates': [{'name': n, 'value': float(cal.theta[i]),
                         'std_error': json_number(cal.std_error[i]), 'fitted': bool(cal.fitted[i]),
                         'unidentifiable': cal.unidentifiable.get(n)}
                        for i, n in enumerate(cal.names)],
        'correlation': {'names': fitted_names,
                        'matrix': [[round(float(x), 6) for x in row]
                                   for row in cal.correlation]},
        'unidentifiable': cal.unidentifiable,
        'recordings': {'fit': recordings(models, cal.fit_nrmse),
                       'holdout': recordings(holdout, cal.holdout_nrmse)},
        'stages': [{'name': s.name, 'parameters': s.parameters, 'channels': s.channels,
                    'cost': s.cost, 'evaluations': s.evaluations, 'wall_s': round(s.wall_s, 3)}
                   for s in cal.stages],
        'wall_s': round(cal.wall_s, 3),
    }


def _initial_nrmse(cal, model, channel):
    return nrmse(model.measured[channel], cal.initial_predictions[model.name][channel])


def plot_recording(cal: Calibration, model: RecordingModel, path: pathlib.Path, role: str):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    channels = model.channels
    fig, axes = plt.subplots(len(channels), 1, figsize=(9, 2.6 * len(channels)), sharex=True,
                             squeeze=False)
    t = model.recording.time_s - model.recording.time_s[0]
    nrmse = (cal.fit_nrmse if role == 'fit' else cal.holdout_nrmse)[model.name]
    for ax, c in zip(axes[:, 0], channels):
        scale, unit = UNITS[c]
        ax.plot(t, scale * model.measured[c], color='0.55', lw=1.0, label='measured')
        ax.plot(t, scale * cal.initial_predictions[model.name][c], '--', color='tab:orange',
                lw=1.0, label=f'initial (NRMSE {_initial_nrmse(cal, model, c):.3g})')
        ax.plot(t, scale * cal.predictions[model.name][c], color='tab:blue', lw=1.2,
                label=f"{'fitted' if role == 'fit' else 'predicted'} (NRMSE {nrmse[c]:.3g})")
        ax.set_ylabel(f'{c.split("_")[0]} [{unit}]')
        ax.legend(loc='best', fontsize=8)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel('time [s]')
    fig.suptitle(f'{model.name} ({model.recording.info.condition}, '
                 f"{'fitted' if role == 'fit' else 'held out'})")
    fig.tight_layout()
    fig.savefig(path, dpi=110, format='png')
    plt.close(fig)


def _fmt(x) -> str:
    return '-' if x is None else f'{x:.4g}'


def report_markdown(cal: Calibration, document: dict, pictures: Dict[str, str]) -> str:
    lines = ['# Calibration', '',
             f"Initial parameters: `{document['initial']}`. Fitted: `parameters.yaml`, "
             f"valid for |V| up to {document['identified_voltage_max_v']:.3g} V (the "
             'recordings\' range); a material file: the model scales it to any strip. Its '
             'identification sample stays the initial file\'s (`a_A_per_V3` is I_ss = a V^3 '
             f'on that sample, eq. 2.2). Wall time {cal.wall_s:.1f} s.'
             + ''.join(f" Held: {e['name']} {e['parameters']} (the recordings' input passes "
                       'through it; parameters.yaml carries it).'
                       for e in document.get('held_augmentations', [])), '',
             '## Fit per recording and channel (NRMSE: 0 perfect, 1 no better than the mean)',
             '', '| recording | role | condition | channel | NRMSE initial | NRMSE |',
             '|---|---|---|---|---|---|']
    for role in ('fit', 'holdout'):
        for name, r in document['recordings'][role].items():
            for c, v in r['channels'].items():
                lines.append(f"| {name} | {role} | {r['condition']} | {c} | "
                             f"{_fmt(v['nrmse_initial'])} | {_fmt(v['nrmse'])} |")
    lines += ['', '## Parameters (standard errors from the Jacobian; they assume the model '
              'right and the noise white)', '',
              '| entry | fitted | std error | initial | identified |', '|---|---|---|---|---|']
    for key, e in document['parameters'].items():
        if 'value' in e:
            lines.append(f"| {key} | {e['value']:.5g} | {_fmt(e['std_error'])} | "
                         f"{e['initial']:.5g} | {'yes' if e['identifiable'] else 'no'} |")
        else:
            lines.append(f"| {key} | {e['slope']:.5g} \\|V\\| + {e['intercept']:.5g} | "
                         f"{_fmt(e['slope_std_error'])}, {_fmt(e['intercept_std_error'])} | "
                         f"{e['initial']['slope']:.5g}, {e['initial']['intercept']:.5g} | "
                         f"{'yes' if e['identifiable'] else 'no'} |")
    lines += ['', '## What these recordings cannot identify', '']
    if cal.unidentifiable:
        lines += [f'- `{n}`: {why}; kept at its initial value' for n, why in
                  cal.unidentifiable.items()]
    else:
        lines.append('Nothing: every coordinate is fixed by the data to within its standard '
                     'error.')
    lines += ['', '## Stages', '', '| stage | parameters | channels | evaluations | wall [s] |',
              '|---|---|---|---|---|']
    for s in document['stages']:
        lines.append(f"| {s['name']} | {len(s['parameters'])} | {', '.join(s['channels'])} | "
                     f"{s['evaluations']} | {s['wall_s']:.2f} |")
    lines += ['', '## Measured against the model', '']
    lines += [f'![{name}]({picture})' for name, picture in pictures.items()]
    return '\n'.join(lines) + '\n'


def write_calibration(cal: Calibration, models, holdout, out, initial_path,
                      held=()) -> dict:
    """Every file of a calibration into `out` (an ipmc_sim.report.OutputFolder: the files
    appear together at its commit, or not at all). `held`: the initial file's augmentations
    the fit held (AugmentationEntry), written into parameters.yaml with it."""
    document = calibration_document(cal, models, holdout, initial_path)
    document['held_augmentations'] = [{'name': e.name, 'parameters': dict(e.values)}
                                      for e in held]
    pictures = {}
    for role, group in (('fit', models), ('holdout', holdout)):
        for m in group:
            plot_recording(cal, m, out.file(f'{m.name}.png'), role)
            pictures[m.name] = f'{m.name}.png'
    mapping = parameters_to_mapping(
        cal.params, f'calibrated on {", ".join(m.name for m in models)} from {initial_path}')
    if held:
        mapping['augmentations'] = document['held_augmentations']
    out.write_text('parameters.yaml',
                   '# Material parameters calibrated from recordings (ros2_ws/run.sh '
                   'ipmc_identification calibrate).\n# Entries the recordings could not '
                   'identify keep their initial values: see calibration.json.\n'
                   + yaml.safe_dump(mapping, sort_keys=False))
    out.write_json('calibration.json', document)
    out.write_text('report.md', report_markdown(cal, document, pictures))
    return document
