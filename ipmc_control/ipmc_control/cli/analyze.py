"""analyze: figures and plots of recorded experiments, IFT sessions and sweeps.

    analyze PATH [PATH ...] --out DIR

PATH is an experiment bag, a CSV recording (NAME or NAME.yaml), a `tune` output folder
(tuning.json: J and gains per iteration, as Fig. 2.21), a `sweep` output folder
(sweep.json: the schedule with its tuned points, as Fig. 2.23), or any other folder (every
experiment under it). Per experiment: J (eq. 2.15), overshoot, settling time and
steady-state error per set-point change, RMS error per reference segment, control effort
and electrical energy (ipmc_control.analysis); per stepper motor run, every step made or
missed, the shaft's speed and each strip's peak current and energy
(ipmc_control.stepper_analysis). Writes DIR/analysis.md, DIR/analysis.json,
DIR/<id>.png per experiment (response and error, voltage and current), DIR/overlay.png for
two or more experiments, DIR/session_<name>.png and DIR/sweep_<name>.png. Exit 2 when a PATH
is none of these or DIR cannot be written; 1 when some experiment could not be read.
"""
import argparse
import json
import pathlib
import sys

from ipmc_recordings.bags import BagError
from ipmc_recordings.loading import is_bag, is_csv_recording

from ipmc_common.errors import ConfigError
from ipmc_common.output import output_folder, writes_reported

from ..analysis import analyze_experiment
from ..analysis_report import report_markdown
from ..chapter import TABLE_2_3
from ..experiments import find_experiments, load_experiment
from ..pid import Gains
from ..plots import plot_overlay, plot_recording, plot_schedule, plot_tuning
from ..sessions import is_sweep, is_tuning_session, load_sweep_folder, load_tuning_session
from ..stepper_analysis import stepper_figures


def _plan(paths):
    """(experiment paths, session folders, sweep folders) of the PATH arguments."""
    experiments, sessions, sweeps = [], [], []
    for p in map(pathlib.Path, paths):
        if is_bag(p) or is_csv_recording(p):
            experiments.append(p)
        elif is_tuning_session(p):
            sessions.append(p)
        elif is_sweep(p):
            sweeps.append(p)
        elif p.is_dir():
            experiments += find_experiments(p)
        else:
            raise ConfigError(f"'{p}' is no experiment bag, CSV recording or folder")
    return experiments, sessions, sweeps


def _stepper_run(experiment, out):
    """(figures, picture) of a stepper motor run: its steps, speed and strips, and its
    plot (every strip's voltage and laser, the shaft), as run_stepper's."""
    from ..stepper_plots import plot_stepper_run
    rec = experiment.recording
    figures = stepper_figures(experiment.id, rec)
    picture = f'{_safe(experiment.id)}.png'
    plot_stepper_run(rec.time_s, rec.input_voltage_v, rec.displacement_m, rec.angle_rad,
                     out / picture, experiment.id)
    return figures, picture


def _safe(name: str) -> str:
    return ''.join(c if c.isalnum() or c in '-_.' else '_' for c in name)


def _main(argv):
    parser = argparse.ArgumentParser(prog='analyze', description=__doc__.split('\n')[0])
    parser.add_argument('paths', nargs='+', metavar='PATH')
    parser.add_argument('--out', required=True, help='output folder (created)')
    args = parser.parse_args(argv)
    try:
        paths, session_dirs, sweep_dirs = _plan(args.paths)
        sessions = {p.name: load_tuning_session(p) for p in session_dirs}
        sweeps = {p.name: load_sweep_folder(p) for p in sweep_dirs}
        out = output_folder(args.out)
    except (BagError, ConfigError) as err:
        print(f'analyze: {err}', file=sys.stderr)
        return 2
    analyses, pictures, recordings, unreadable, stepper_runs = [], {}, {}, [], []
    for path in paths:
        try:
            experiment = load_experiment(path)
        except (BagError, ConfigError, ValueError, KeyError) as err:
            unreadable.append(f'{path}: {err}')
            continue
        if experiment.is_device:
            stepper_runs.append(_stepper_run(experiment, out))
            continue
        analysis = analyze_experiment(experiment.id, experiment.recording, experiment.loop,
                                      experiment.metadata)
        analyses.append(analysis)
        picture = f'{_safe(experiment.id)}.png'
        plot_recording(experiment.recording, experiment.loop, out / picture, experiment.id)
        pictures[experiment.id], recordings[experiment.id] = picture, experiment.recording
    overlay = ''
    if len(recordings) >= 2:
        overlay = plot_overlay(recordings, out / 'overlay.png', 'overlay').name
    session_pictures = {}
    for name, session in sessions.items():
        gains = {k: [row[k] for row in session.rows] for k in ('kp', 'ki', 'kd')}
        picture = plot_tuning(session.normal_runs, [row['cost_j'] for row in session.rows],
                              gains, out / f'session_{_safe(name)}.png',
                              session.signal).name
        session_pictures[name] = (session, picture)
    sweep_pictures = {}
    for name, sweep in sweeps.items():
        targets = [row['target_m'] for row in sweep.rows]
        picture = plot_schedule(targets, [Gains(r['kp'], r['ki'], r['kd']) for r in sweep.rows],
                                sweep.fit, out / f'sweep_{_safe(name)}.png',
                                TABLE_2_3 if sweep.unit == 'm' else None, sweep.unit).name
        sweep_pictures[name] = (sweep, picture)
    (out / 'analysis.md').write_text(report_markdown(analyses, pictures, session_pictures,
                                                     sweep_pictures, overlay, unreadable,
                                                     stepper_runs))
    (out / 'analysis.json').write_text(json.dumps({
        'experiments': [a.as_dict() for a in analyses],
        'stepper_runs': [figures for figures, _ in stepper_runs],
        'sessions': {name: s.rows for name, s in sessions.items()},
        'sweeps': {name: s.rows for name, s in sweeps.items()},
        'unreadable': unreadable}, indent=1) + '\n')
    for problem in unreadable:
        print(f'analyze: unreadable: {problem}', file=sys.stderr)
    print(f'analyze: {len(analyses)} experiments, {len(stepper_runs)} stepper runs, '
          f'{len(sessions)} IFT sessions, {len(sweeps)} sweeps -> {out / "analysis.md"}')
    return 1 if unreadable else 0


def main(argv=None):
    with writes_reported('analyze'):
        return _main(argv)


if __name__ == '__main__':
    sys.exit(main())
