"""The files a diagnosis leaves: DIR/diagnosis.json (the contract's schema, README),
DIR/report.md, DIR/model.yaml and DIR/parameters.yaml, and the pictures."""
from typing import Dict

import numpy as np
import yaml

from ipmc_sim.model.parameters import parameters_to_mapping

from ..calibration.report import json_number
from .ambiguity import AMBIGUITY_Z
from .diagnose import Candidate, Diagnosis, why_not_kept
from .residual_tests import window_list

FORMAT = 'ipmc-diagnosis-1'
UNITS = {'current_a': (1e3, 'mA'), 'force_n': (1e3, 'mN'), 'displacement_m': (1e6, 'um')}


def _where(d: Diagnosis, candidate: Candidate) -> dict:
    return {c: {'windows': window_list(d.tests_before[c].windows[:20]),
                'regimes': d.tests_before[c].structured_regimes}
            for c in candidate.augmentation.channels if c in d.tests_before}


def _evidence(d: Diagnosis, candidate: Candidate) -> str:
    parts = []
    for c in candidate.augmentation.channels:
        if c in d.tests_before:
            t = d.tests_before[c]
            parts.append(f'{c}: held-out residual {t.rms:.2f} x noise'
                         + ('' if t.white else ', not white')
                         + ('' if t.uncorrelated_with_input else ', correlated with the input'))
    return '; '.join(parts) + f'; held-out chi-square falls by {candidate.score:.4g} (BIC)'


def _parameters(c: Candidate) -> dict:
    """A candidate's fitted parameters for JSON: value and standard error each."""
    return {name: {'value': float(v), 'std_error': json_number(s)}
            for name, v, s in zip(c.augmentation.parameters, c.values, c.std_error)}


def effect_entry(d: Diagnosis, c: Candidate, chosen: bool) -> dict:
    aug = c.augmentation
    return {'name': aug.name, 'variant': aug.variant, 'description': aug.description,
            'signature': aug.signature,
            'evidence': _evidence(d, c), 'where': _where(d, c),
            'parameters': _parameters(c),
            'score': json_number(c.score), 'chosen': chosen, 'converged': c.converged,
            'heldout_nrmse_before': d.heldout_nrmse_before,
            'heldout_nrmse_after': (d.heldout_nrmse_after if chosen else None)}


def ambiguous_entries(d: Diagnosis) -> list:
    """Verdict `ambiguous`: the effects that explain the held-out data equally well, the
    best first, each with its parameters, its held-out NRMSE per channel and how far below
    the best it scores (`delta_score` [BIC], its `std_error` and `z`; null for the best)."""
    out = []
    for c, comparison in d.ambiguous:
        aug = c.augmentation
        out.append({
            'name': aug.name, 'variant': aug.variant, 'score': json_number(c.score),
            'parameters': _parameters(c),
            'heldout_nrmse_after': d.ambiguous_nrmse_after.get(aug.key, {}),
            'delta_score': None if comparison is None else json_number(comparison.delta),
            'std_error': None if comparison is None else json_number(comparison.std_error),
            'z': None if comparison is None else json_number(comparison.z),
            'blocks': None if comparison is None else comparison.blocks})
    return out


def diagnosis_document(d: Diagnosis, model_file: str) -> dict:
    chosen = d.chosen
    first = [c for c, _ in d.ambiguous]
    effects = ([effect_entry(d, chosen, True)] if chosen else []) + \
        [effect_entry(d, c, False) for c in first] + \
        [effect_entry(d, c, False) for c in d.candidates
         if (chosen is None or c.augmentation.key != chosen.augmentation.key)
         and all(c.augmentation.key != f.augmentation.key for f in first)]
    cal = d.calibration
    return {
        'format': FORMAT,
        'verdict': d.verdict,
        'mismatch_found': d.mismatch_found,
        'effects': effects,
        'channels': {c: {'before': d.tests_before[c].as_dict(),
                         'after': d.tests_after.get(c, d.tests_before[c]).as_dict()}
                     for c in d.tests_before},
        'calibration': {'unidentifiable': cal.unidentifiable,
                        'fit_nrmse': cal.fit_nrmse,
                        'wall_s': round(cal.wall_s, 3)},
        'noise': {f'{name}/{c}': json_number(v) for (name, c), v in d.noise.items()},
        'model_file': model_file,
        'closest': _closest(d),
        'candidates': ambiguous_entries(d),
        'discrepancy': d.discrepancy or None,
        'suggested_recording': (dict(d.suggestion.as_dict(),
                                     experiment_file='suggested_recording.yaml',
                                     plan_file='suggested_recording.md')
                                if d.suggestion is not None else None),
        'ambiguity': {'z': AMBIGUITY_Z, 'rule': 'another effect is as good an explanation '
                      'when it is significant, explains every channel it changes, and its '
                      'BIC score is below the best one\'s by at most z standard errors of '
                      'the difference, estimated from the held-out blocks'},
        'refits': [{'name': r['key'], 'start': r['start'],
                    'held_score': json_number(r['held_score']),
                    'score': json_number(r['score']), 'wall_s': round(r['wall_s'], 3),
                    'evaluations': r['evaluations']}
                   for r in d.refits],
    }


def _closest(d: Diagnosis):
    """The leading candidate that was not kept, and why (None when one was kept, or none
    was fitted)."""
    if d.chosen is not None or d.closest is None:
        return None
    why = why_not_kept(d)
    return {'name': d.closest.augmentation.name, 'variant': d.closest.augmentation.variant,
            'score': json_number(d.closest.score), 'significant': why['significant'],
            'channels': {c: {k: (json_number(v) if isinstance(v, float) else v)
                             for k, v in row.items()} for c, row in why['channels'].items()}}


def plot_channel_tests(d: Diagnosis, channel: str, path):
    """Residual over time (held-out, noise units, located windows shaded), its mean per
    regime bin, and its auto- and cross-correlation with their bounds."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    test = d.tests_before[channel]
    bins = [(f'{name} {b["bin"]}', b['t']) for name, bs in test.regimes.items() for b in bs]
    fig, axes = plt.subplots(2, 2, figsize=(12, max(6.5, 3.5 + 0.2 * len(bins))),
                             gridspec_kw={'width_ratios': (1.3, 1.0)})
    ax = axes[0, 0]
    offset = 0.0
    windows = {}
    for name, start, end in test.windows:
        windows.setdefault(name, []).append((start, end))
    for m in d.models:
        if channel not in m.measured:
            continue
        t = m.recording.time_s - m.recording.time_s[0]
        held = ~d.masks[m.name]
        r = (m.measured[channel] - d.nominal[m.name][channel]) / d.noise[m.name, channel]
        line, = ax.plot(offset + t[held], r[held], '.', ms=1.0, label=m.name)
        for start, end in windows.get(m.name, ()):
            ax.axvspan(offset + start, offset + end, color=line.get_color(), alpha=0.15, lw=0)
        after = d.tests_after.get(channel)
        if d.chosen is not None and after is not None:
            ra = (m.measured[channel] - d.chosen.predictions[m.name][channel]) \
                / d.noise[m.name, channel]
            ax.plot(offset + t[held], ra[held], '.', ms=0.6, color='k')
        offset += t[-1] + 5.0
    ax.set_title(f'{channel}: held-out residual / noise, recordings end to end\n'
                 '(shaded: located windows' + ('; black: after' if d.chosen else '') + ')',
                 fontsize=10)
    ax.set_xlabel('time [s]')
    ax.grid(alpha=0.3)
    ax = axes[0, 1]
    values = [t for _, t in bins]
    ax.barh(range(len(values)), values, color=['tab:red' if abs(v) > 4 else '0.6'
                                                 for v in values])
    ax.set_yticks(range(len(values)), [label for label, _ in bins], fontsize=7)
    ax.invert_yaxis()
    ax.axvline(4, color='k', lw=0.5, ls='--')
    ax.axvline(-4, color='k', lw=0.5, ls='--')
    ax.set_title('mean residual per regime (t statistic; |t| > 4 marked)', fontsize=10)
    for ax, series, name in ((axes[1, 0], test.autocorrelation, 'autocorrelation'),
                             (axes[1, 1], test.cross_correlation,
                              'cross-correlation with the input')):
        lags = np.arange(1, len(series) + 1) if name == 'autocorrelation' \
            else np.arange(len(series))
        ax.stem(lags, series)
        after = d.tests_after.get(channel)
        if after is not None and after is not test:
            other = after.autocorrelation if name == 'autocorrelation' \
                else after.cross_correlation
            ax.plot(lags, other, 'o', color='tab:green', ms=3, label='after')
            ax.legend(fontsize=7)
        ax.axhline(test.bound, color='tab:red', lw=0.8, ls='--')
        ax.axhline(-test.bound, color='tab:red', lw=0.8, ls='--')
        ax.set_xlabel('lag [samples]')
        ax.set_title(f'{name} (99.9% bound)')
    fig.tight_layout()
    fig.savefig(path, dpi=100, format='png')
    plt.close(fig)


def plot_before_after(d: Diagnosis, path):
    """The recording and channel the chosen effect changes most: measured, nominal,
    augmented."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    best, gain = None, -1.0
    for m in d.models:
        for c in d.chosen.augmentation.channels:
            if c in m.measured:
                change = float(np.nanmax(np.abs(d.chosen.predictions[m.name][c]
                                                - d.nominal[m.name][c])))
                scale = d.noise[m.name, c]
                if change / scale > gain:
                    best, gain = (m, c), change / scale
    m, c = best
    scale, unit = UNITS[c]
    t = m.recording.time_s - m.recording.time_s[0]
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    # The measured trace wide and pale beneath: a model that fits it runs inside the band.
    a1.plot(t, scale * m.measured[c], color='0.75', lw=5, label='measured')
    a1.plot(t, scale * d.nominal[m.name][c], '--', color='tab:orange', label='nominal')
    a1.plot(t, scale * d.chosen.predictions[m.name][c], color='tab:blue', lw=1.2,
            label=f'with {d.chosen.augmentation.name}')
    a1.set_ylabel(f'{c} [{unit}]')
    a1.legend(fontsize=8)
    a1.set_title(f'{m.name}: {c}')
    a2.plot(t, scale * (m.measured[c] - d.nominal[m.name][c]), color='tab:orange', lw=0.8,
            label='residual, nominal')
    a2.plot(t, scale * (m.measured[c] - d.chosen.predictions[m.name][c]), color='tab:blue',
            lw=0.8, label='residual, augmented')
    a2.set_ylabel(f'residual [{unit}]')
    a2.set_xlabel('time [s]')
    a2.legend(fontsize=8)
    for ax in (a1, a2):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100, format='png')
    plt.close(fig)


def _fmt(x) -> str:
    return '-' if x is None else f'{x:.3g}'


def report_markdown(d: Diagnosis, document: dict, pictures: Dict[str, str]) -> str:
    lines = ['# Diagnosis', '', f"Verdict: **{d.verdict}** (mismatch found: "
             f"{'yes' if d.mismatch_found else 'no'}).", '']
    if d.ambiguous:
        lines += ['These effects explain the held-out data equally well (within '
                  f'{AMBIGUITY_Z:g} standard errors of the score difference); the '
                  'recordings cannot tell them apart, and none is picked:', '',
                  '| effect | score (BIC) | below the best [BIC] | std error | parameters |',
                  '|---|---|---|---|---|']
        for e in document['candidates']:
            values = ', '.join(f"{k} {v['value']:.4g}" for k, v in e['parameters'].items())
            lines.append(f"| {e['name']}{' / ' + e['variant'] if e['variant'] else ''} | "
                         f"{e['score']:.4g} | {_fmt(e['delta_score'])} | "
                         f"{_fmt(e['std_error'])} | {values} |")
    elif d.chosen is not None:
        e = document['effects'][0]
        lines += [f"{e['description'].capitalize()}. Evidence: {e['evidence']}.", '',
                  f"Signature predicted: {e['signature']}.", '', '| parameter | value | '
                  'std error |', '|---|---|---|']
        lines += [f"| {k} | {v['value']:.5g} | {_fmt(v['std_error'])} |"
                  for k, v in e['parameters'].items()]
    elif d.closest is not None:
        why = why_not_kept(d)
        lines += [f'Closest candidate: {d.closest.augmentation.key} (score '
                  f"{d.closest.score:.4g} BIC), not kept: "
                  + ('its score is not significant (at most '
                     f"{why['score_min']:g})" if not why['significant'] else
                     'a channel it changes is not explained after it (a held-out RMS of at '
                     f"most {why['noise_ratio']:g} x noise, or at most "
                     f"{100 * why['excess_left']:g}% of the excess over the noise left)")
                  + '.', '', '| channel | RMS before | RMS after | tests pass after | '
                  'explained |', '|---|---|---|---|---|']
        lines += [f"| {c} | {r['rms_before']:.3g} | {r['rms_after']:.3g} | "
                  f"{'yes' if r['passes_after'] else 'no'} | "
                  f"{'yes' if r['explained'] else 'no'} |" for c, r in why['channels'].items()]
    if d.discrepancy:
        lines += ['', '## Beyond the library: a term found from the data', '',
                  'No form of the library explains the residual. Per channel, the terms of '
                  'the measured and simulated signals that lower its held-out chi-square by '
                  'more than a coefficient costs (forward selection, at most three):', '',
                  '| channel | what it is | held-out RMS before | after [noise units] |',
                  '|---|---|---|---|']
        lines += [f"| {c} | {e['words'] or 'nothing found'} | {e['heldout_rms_before']:.3g} | "
                  f"{e['heldout_rms_after']:.3g} |" for c, e in d.discrepancy.items()]
    lines += ['', '## Held-out NRMSE per channel', '', '| channel | nominal | after |',
              '|---|---|---|']
    for c, v in d.heldout_nrmse_before.items():
        lines.append(f'| {c} | {v:.4g} | {d.heldout_nrmse_after.get(c, v):.4g} |')
    lines += ['', '## Residual tests (held-out, in noise units)', '',
              '| channel | RMS before | white | uncorrelated with input | structured regimes | '
              'RMS after |', '|---|---|---|---|---|---|']
    for c, t in d.tests_before.items():
        after = d.tests_after.get(c, t)
        lines.append(f"| {c} | {t.rms:.3g} | {'yes' if t.white else 'no'} | "
                     f"{'yes' if t.uncorrelated_with_input else 'no'} | "
                     f"{', '.join(t.structured_regimes[:4]) or '-'} | {after.rms:.3g} |")
    lines += ['', '## Candidates (ranked)', '',
              '| augmentation | fitted with | score (BIC) | parameters |', '|---|---|---|---|']
    for c in d.candidates:
        values = ', '.join(f'{n} {v:.4g}' for n, v in zip(c.augmentation.parameters,
                                                          c.values))
        how = 'Table 2.2 refitted' if c.params is not None else 'Table 2.2 held'
        if not c.converged:
            how += (' (did not converge: it ended worse than no effect, which says nothing '
                    'of the effect)')
        lines.append(f'| {c.augmentation.key} | {how} | {c.score:.4g} | {values} |')
    if d.refits:
        lines += ['', '## Refits with Table 2.2', '',
                  '| augmentation | from | score, Table 2.2 held | score, refitted | '
                  'wall time [s] |', '|---|---|---|---|---|']
        lines += [f"| {r['key']} | {r['start']} | {r['held_score']:.4g} | "
                  f"{r['score']:.4g} | {r['wall_s']:.1f} |" for r in d.refits]
    lines += ['', '## Pictures', ''] + [f'![{k}]({v})' for k, v in pictures.items()]
    return '\n'.join(lines) + '\n'


def augmentation_entry(chosen) -> dict:
    """The chosen augmentation as model.yaml's entry (model/augmented.py reads it)."""
    aug = chosen.augmentation
    entry = {'name': aug.name}
    if aug.variant:
        entry['variant'] = aug.variant
    entry['parameters'] = aug.parameters_of(chosen.values)
    entry['std_error'] = {k: json_number(float(v)) for k, v in zip(aug.parameters,
                                                                     chosen.std_error)}
    return entry


def suggested_experiment(d: Diagnosis) -> str:
    """The suggested recording as an experiment file of `simulate` (ipmc_sim), on this
    folder's model.yaml: the strip of the session, the plan's input and rate."""
    plan = d.suggestion.plan
    setup = next(m for m in d.models if m.recording.info.geometry is not None).recording.info
    g = setup.geometry
    v = plan.voltage
    signal = ({'kind': 'sine', 'amplitude_v': v['amplitude_v'],
               'frequency_hz': v['frequency_hz']} if v['kind'] == 'sine' else
              {'kind': 'stairs', 'levels_v': list(v['levels_v']),
               'step_duration_s': v['hold_s']})
    top = {'parameters_file': 'model.yaml',
           'geometry': {'length_total_m': g.length_total_m,
                        'length_clamped_m': g.length_clamped_m,
                        'width_m': g.width_m, 'thickness_m': g.thickness_m},
           'duration_s': float(plan.voltage_v().size / plan.sample_rate_hz),
           'output_rate_hz': plan.sample_rate_hz, 'input': signal,
           'blocked_force': plan.condition == 'blocked'}
    if plan.condition == 'free' and setup.laser_position_m:
        top['laser'] = {'position_m': setup.laser_position_m}
    head = (f'# The recording that would decide the diagnosis ({d.verdict}): '
            f'{plan.words()}, made {plan.start_after_s:g} s of operation after the start of '
            'the session.\n# Simulate: ros2_ws/run.sh ipmc_sim simulate --config THIS --out '
            'DIR; on the rig, suggested_recording.md.\n')
    return head + yaml.safe_dump({'simulate': {'ros__parameters': top}}, sort_keys=False)


def suggested_plan(d: Diagnosis) -> str:
    """The suggested recording as a plan a lab user follows by hand."""
    s = d.suggestion
    plan = s.plan
    lines = ['# The recording that would decide', '',
             f'Verdict: **{d.verdict}**. {s.reason[0].upper() + s.reason[1:]}.', '',
             f'1. Set up the {plan.condition} strip'
             + (' against the force cell at its tip.' if plan.condition == 'blocked'
                else ' with the laser where the session had it.'),
             f'2. Start {plan.start_after_s:g} s of operation after the first recording of the '
             'session started (the strip kept as it was between recordings).',
             f'3. Record {plan.words()}: the voltage at the strip, the current and the '
             + ('force.' if plan.condition == 'blocked' else 'laser reading.'),
             '4. Run diagnose again with every recording of the session and this one.', '',
             '| candidates | predicted chi-square of the difference | RMS difference per '
             'channel [noise units] |', '|---|---|---|']
    for pair, sep in s.separation.items():
        rms = ', '.join(f'{c} {v:.3g}' for c, v in sep['rms_difference_noise'].items())
        lines.append(f"| {pair} | {sep['chi2_difference']:.4g} | {rms} |")
    return '\n'.join(lines) + '\n'


def write_diagnosis(d: Diagnosis, out) -> dict:
    """Every file into `out` (an ipmc_sim.report.OutputFolder)."""
    pictures = {}
    for c in d.tests_before:
        name = f'residual_{c}.png'
        plot_channel_tests(d, c, out.file(name))
        pictures[f'residual tests, {c}'] = name
    if d.chosen is not None:
        plot_before_after(d, out.file('before_after.png'))
        pictures['before and after'] = 'before_after.png'
    params = d.chosen.params if d.chosen is not None and d.chosen.params else \
        d.calibration.params
    mapping = parameters_to_mapping(params, f'diagnose: verdict {d.verdict}')
    out.write_text('parameters.yaml', yaml.safe_dump(mapping, sort_keys=False))
    model = dict(mapping)
    model['augmentations'] = [augmentation_entry(d.chosen)] if d.chosen is not None else []
    out.write_text('model.yaml', yaml.safe_dump(model, sort_keys=False))
    document = diagnosis_document(d, 'model.yaml')
    if d.suggestion is not None:
        out.write_text('suggested_recording.yaml', suggested_experiment(d))
        out.write_text('suggested_recording.md', suggested_plan(d))
    out.write_json('diagnosis.json', document)
    out.write_text('report.md', report_markdown(d, document, pictures))
    return document
