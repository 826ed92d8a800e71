"""rig_study: which features of the rig make IFT tune as it did on the chapter's rig.

    rig_study --config config/rig_study.yaml --out out/rig_study

Offline and in-process (no ROS: the same Tuner and SimulatedRig the graph runs, so the
results equal a graph sweep with the same seed). For every variant of `rig_study:
variants` (plant_sim settings laid over the file's plant_sim section: beam mode, laser
delay and filter, noise, sample rate...) runs the IFT session of the `tune:` section at
every target of `targets_m`, fits the log schedule, and checks the chapter's trends:
  kp_falls      Kp falls with the target (fitted a < 0; Table 2.3: a = -840 V/m);
  kp_range      Kp between 500 and 5000 V/m over 0.3-3 mm (chapter: 980-3093);
  ki_falls      Ki falls with the target (chapter: a = -808);
  kd_hundreds   Kd between 100 and 1000 V s/m at every target >= 0.3 mm (chapter: 273-708);
  improves      J improves by 30-70% at every target >= 0.3 mm (chapter: 39-65%);
  low_snr       Kp at 0.1 and 0.2 mm no higher than at 0.3 mm (chapter: kept low there).
Writes study.md (one table per variant and the trend checks) and study.json.
"""
import argparse
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
import json
import pathlib
import sys

from ipmc_common.checks import check_range
from ipmc_common.parameter_files import load_document, section
from ipmc_sim.rig import rig_from_plant_section

from ..closed_loop import loop_runner
from ..errors import ConfigError
from ..experiment_file import section_with_named_entries
from ..pid import Gains, config_from_parameters
from ..schedule import fit_log_schedule
from ..tuning import Tuner, TuningStopped
from ..tuning_file import load_tune

SECTION = 'rig_study'
TREND_NAMES = ('kp_falls', 'kp_range', 'ki_falls', 'kd_hundreds', 'improves', 'low_snr')


def load_study(document):
    params, names = section_with_named_entries(document, SECTION, 'variants', {'targets_m'},
                                               'plant_sim settings')
    targets = [check_range(f'targets_m[{i}]', t, 0.0, 0.05, 'm', low_open=True)
               for i, t in enumerate(params.get('targets_m', []))]
    if not targets:
        raise ConfigError("'targets_m' must list at least one target [m]")
    plant = dict(section(document, 'plant_sim'))
    variants = {}
    for name in names:
        overrides = params.get(name) or {}
        if not isinstance(overrides, dict):
            raise ConfigError(f"'{name}' must be a mapping of plant_sim settings")
        variants[name] = {**plant, **overrides}
        rig_from_plant_section(variants[name])        # refuses a bad setting now
    config = config_from_parameters(section(document, 'controller'))
    return variants, targets, config, load_tune(document).settings


def tune_one(job):
    """One IFT session in-process: (variant, target, Table 2.3 row or the reason)."""
    variant, settings, target, config, base = job
    rig = rig_from_plant_section(settings)
    s = replace(base, target_m=target)
    tuner = Tuner(s, config)
    try:
        tuner.run(loop_runner(rig, config, s.samples))
    except TuningStopped as err:
        return variant, target, str(err)
    return variant, target, tuner.table_row()


def trends(rows) -> dict:
    """The chapter's trends (module docstring) for one variant's rows."""
    main = [r for r in rows if r['target_m'] >= 3e-4 * (1 - 1e-9)]
    low = [r for r in rows if r['target_m'] < 3e-4 * (1 - 1e-9)]
    out = {}
    if len(main) >= 2:
        fit = fit_log_schedule([r['target_m'] for r in main],
                               [Gains(r['kp'], r['ki'], r['kd']) for r in main])
        out['kp_falls'] = fit.schedule.kp[0] < 0
        out['ki_falls'] = fit.schedule.ki[0] < 0
    out['kp_range'] = all(500 <= r['kp'] <= 5000 for r in main)
    out['kd_hundreds'] = all(100 <= r['kd'] <= 1000 for r in main)
    out['improves'] = all(30 <= r['improvement_percent'] <= 70 for r in main)
    at_300 = [r['kp'] for r in main if abs(r['target_m'] - 3e-4) < 1e-9]
    if low and at_300:
        out['low_snr'] = all(r['kp'] <= at_300[0] for r in low)
    return out


def study_markdown(results, targets) -> str:
    lines = ['# Which rig features reproduce the chapter\'s IFT trends', '']
    lines += ['| variant | ' + ' | '.join(TREND_NAMES) + ' | matched |',
              '|' + '---|' * (len(TREND_NAMES) + 2)]
    for name, res in results.items():
        t = res['trends']
        cells = ['yes' if t.get(k) else ('no' if k in t else '-') for k in TREND_NAMES]
        lines.append(f'| {name} | ' + ' | '.join(cells) + f' | {sum(map(bool, t.values()))}'
                     f'/{len(t)} |')
    for name, res in results.items():
        lines += ['', f'## {name}', '', f"settings: {res['overrides'] or 'the base plant'}",
                  '', '| target [mm] | Kp | Ki | Kd | J initial | J final | improvement [%] |',
                  '|---|---|---|---|---|---|---|']
        for r in res['rows']:
            lines.append(f"| {r['target_m'] * 1e3:g} | {r['kp']:.0f} | {r['ki']:.0f} | "
                         f"{r['kd']:.0f} | {r['cost_j_initial']:.3g} | "
                         f"{r['cost_j_final']:.3g} | {r['improvement_percent']:.1f} |")
        for target, why in res['failed']:
            lines.append(f'| {target * 1e3:g} | failed: {why} | | | | | |')
    return '\n'.join(lines) + '\n'


def main(argv=None):
    parser = argparse.ArgumentParser(prog='rig_study', description=__doc__.split('\n')[0])
    parser.add_argument('--config', required=True, help='YAML with plant_sim, controller, '
                        'tune and rig_study sections')
    parser.add_argument('--out', required=True, help='output folder (created)')
    parser.add_argument('--jobs', type=int, default=2, help='worker processes')
    args = parser.parse_args(argv)
    try:
        document = load_document(args.config)
        variants, targets, config, base = load_study(document)
    except ConfigError as err:
        print(f'rig_study: {args.config}: {err}', file=sys.stderr)
        return 2
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    plant = section(document, 'plant_sim')
    jobs = [(name, settings, t, config, base) for name, settings in variants.items()
            for t in targets]
    results = {name: {'overrides': {k: v for k, v in s.items() if plant.get(k) != v},
                      'rows': [], 'failed': []} for name, s in variants.items()}
    with ProcessPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        for variant, target, row in pool.map(tune_one, jobs):
            if isinstance(row, str):
                results[variant]['failed'].append((target, row))
                print(f'rig_study: {variant} {target * 1e3:g} mm: {row}', flush=True)
            else:
                results[variant]['rows'].append(row)
                print(f"rig_study: {variant:24s} {target * 1e3:4g} mm: Kp {row['kp']:7.0f} "
                      f"Ki {row['ki']:6.0f} Kd {row['kd']:6.0f}  J "
                      f"{row['improvement_percent']:5.1f}% better", flush=True)
    for res in results.values():
        res['trends'] = {k: bool(v) for k, v in trends(res['rows']).items()}
    (out / 'study.json').write_text(json.dumps(results, indent=1, default=float) + '\n')
    (out / 'study.md').write_text(study_markdown(results, targets))
    print((out / 'study.md').read_text().split('\n## ')[0])
    return 0


if __name__ == '__main__':
    sys.exit(main())
