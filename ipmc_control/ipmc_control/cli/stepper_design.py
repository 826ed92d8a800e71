"""stepper_design: which strip turns the stepper motor, with what margin, how fast.

    stepper_design --config config/stepper_motor_2.yaml --out out/stepper_design
                   [--lengths-mm 15 20 25 30 35 40 45] [--voltages 3] [--step-times-s 4 6 8 10 12]
                   [--frictions-gf 0.27] [--workers N | --dask ADDRESS] [--quiet]

Offline and in-process (no ROS); the study is ipmc_control.studies.stepper_design. The motor
is the config's plant_sim section (device: stepper_motor; its strip and layout), the grid
the flags' (strip length total, 5 mm of it clamped unless the section says otherwise;
pulse voltage; step time; static friction, the dynamic kept at the chapter's 0.21/0.27).
The points run on every core (--workers, default: the cores this process may use), or with
--dask on a running dask.distributed scheduler (e.g. tcp://10.0.0.5:8786): the same
function per point, the same table. Progress on stderr.

Writes design.md (the summary beside the chapter's 35 mm choice, then every point),
design.json, design.png (torque margin and largest step rate per length) and
motor_run.png (the design's run, the shortest strip that turns at its shortest step time,
as the chapter's Figs. 2.14 and 2.18: every strip's voltage and laser displacement, and
the shaft angle). Exit 0 when it ran, 2 on bad input.
"""
import argparse
import json
import sys

from ipmc_common.errors import ConfigError
from ipmc_common.output import output_folder, writes_reported
from ipmc_common.parallel import Workers
from ipmc_common.parameter_files import load_document, section
from ipmc_common.progress import Progress
from ipmc_sim.devices.stepper_motor import GRAM_FORCE_N
from ipmc_sim.rig import device_part

from ..studies.stepper_design import (
    checked_base,
    chosen_design,
    design_markdown,
    design_run,
    grid,
    results_json,
    run_grid,
)

PRELOAD = ('ipmc_control.studies.stepper_design', 'ipmc_sim.model.kernels:load_all')


def base_of(document) -> dict:
    """The motor's settings of a document's plant_sim section (device stepper_motor)."""
    plant = device_part(section(document, 'plant_sim'))
    device = plant.pop('device', None)
    if device != 'stepper_motor':
        raise ConfigError(f"plant_sim 'device' must be stepper_motor for a stepper design "
                          f'study, got {device!r}')
    return checked_base(plant)


def dask_mapper(address: str):
    """map(function, points) on the scheduler at `address`, results in order."""
    try:
        from distributed import Client
    except ImportError as err:      # the workspace installs it (ros2_ws/requirements.txt)
        raise ConfigError(f'--dask needs dask.distributed: {err}') from err
    try:
        client = Client(address, timeout='10s')
    except (OSError, TimeoutError) as err:
        raise ConfigError(f'--dask {address}: no scheduler answers there ({err})') from err

    def mapper(function, points):
        try:
            for future in client.map(function, points):
                yield future.result()
        finally:
            client.close()
    return mapper


def _main(argv):
    parser = argparse.ArgumentParser(prog='stepper_design', description=__doc__.split('\n')[0])
    parser.add_argument('--config', required=True, help='YAML with a plant_sim section of '
                        'device stepper_motor (or its base files)')
    parser.add_argument('--out', required=True, help='output folder (created)')
    parser.add_argument('--lengths-mm', type=float, nargs='+',
                        default=[15, 20, 25, 30, 35, 40, 45], help='strip lengths, total [mm]')
    parser.add_argument('--voltages', type=float, nargs='+', default=[3.0],
                        help='pulse voltages [V]')
    parser.add_argument('--step-times-s', type=float, nargs='+', default=[4, 6, 8, 10, 12],
                        help='step times: each push, and each return [s]')
    parser.add_argument('--frictions-gf', type=float, nargs='+', default=[0.27],
                        help='static friction of the shaft [gf] (the chapter: 0.27)')
    where = parser.add_mutually_exclusive_group()
    where.add_argument('--workers', type=int, default=None,
                       help='local worker processes (default: the cores available)')
    where.add_argument('--dask', metavar='ADDRESS', default=None,
                       help='run the points on this dask.distributed scheduler instead')
    parser.add_argument('--quiet', action='store_true', help='no progress lines')
    args = parser.parse_args(argv)
    try:
        base = base_of(load_document(args.config))
        for name, values in (('--lengths-mm', args.lengths_mm), ('--voltages', args.voltages),
                             ('--step-times-s', args.step_times_s),
                             ('--frictions-gf', args.frictions_gf)):
            if not all(v > 0 for v in values):
                raise ConfigError(f'{name}: every value must be > 0, got {values}')
        points = grid([v * 1e-3 for v in args.lengths_mm], args.voltages, args.step_times_s,
                      [v * GRAM_FORCE_N for v in args.frictions_gf])
        out = output_folder(args.out)
        mapper = dask_mapper(args.dask) if args.dask else None
    except ConfigError as err:
        print(f'stepper_design: {err}', file=sys.stderr)
        return 2
    progress = Progress('stepper_design', enabled=not args.quiet)
    progress.stage('points' + (f' on {args.dask}' if args.dask else ''), total=len(points))

    def on_result(k, result):
        progress.advance(k, f'{result.length_total_m * 1e3:g} mm, {result.step_time_s:g} s: '
                            f'{"turns" if result.turns else "does not turn"}')
    if mapper is None:
        with Workers(args.workers, preload=PRELOAD) as workers:
            results = run_grid(points, base, workers.imap, on_result)
    else:
        results = run_grid(points, base, mapper, on_result)
    progress.done()
    (out / 'design.json').write_text(json.dumps(results_json(results, base), indent=1,
                                                default=float) + '\n')
    (out / 'design.md').write_text(design_markdown(results, base))
    from ..stepper_plots import plot_stepper_design, plot_stepper_run  # matplotlib: here
    plot_stepper_design(results, out / 'design.png')
    chosen = chosen_design(results)
    if chosen is not None:
        run = design_run(chosen, base)
        plot_stepper_run(run['time_s'], run['voltages_v'], run['displacements_m'],
                         run['angles_rad'], out / 'motor_run.png',
                         f"the design: {chosen.length_total_m * 1e3:g} mm strip, "
                         f"{chosen.voltage_v:g} V, {chosen.step_time_s:g} s steps, "
                         f"{base['actuator_count']} strips")
    print((out / 'design.md').read_text().split('\n## ')[0])
    return 0


def main(argv=None):
    with writes_reported('stepper_design'):
        return _main(argv)


if __name__ == '__main__':
    sys.exit(main())
