"""Study: the voltage chatter of the PID and the gain schedules on the default simulated
rig (config/simulated_rig.yaml: the chapter rig's model file and laser noise) against
the controller's derivative filter T_f (Kd s / (1 + T_f s); PidConfig.derivative_filter_s).

Section 2.4.6's random stair step (120 s at 10 Hz), in-process (closed_loop.run_loop),
noise seeds 0 and 1; per controller and T_f the mean over the two of J, the share of
voltage jumps above 1 V and the displacement's rms about its 5-sample moving mean
(analysis.chatter, the figures `analyze` reports). Controllers: the demo's PID (IFT at
1.5 mm on this rig, config/gs_vs_pid.yaml), the schedule fitted on this rig
(config/schedule_simulated_rig.yaml) and the chapter's (eqs. 2.21-2.23).

    ros2_ws/setup.sh && ros2_ws/.venv/bin/python bench/derivative_filter_chatter.py [T_f ...]
        [--schedule SCHEDULE.yaml ...] [--pid KP KI KD ...]

--schedule adds a schedule file (a sweep's schedule.yaml) and --pid a PID to the controllers.
"""
import argparse
import pathlib
import sys

import numpy as np

REPO = pathlib.Path(__file__).resolve().parents[1]
for pkg in ('ipmc_common', 'ipmc_recordings', 'ipmc_sim', 'ipmc_control'):
    sys.path.insert(0, str(REPO / pkg))

from ipmc_common.parameter_files import load_document  # noqa: E402
from ipmc_control.analysis import chatter  # noqa: E402
from ipmc_control.closed_loop import run_loop  # noqa: E402
from ipmc_control.cost import tracking_cost  # noqa: E402
from ipmc_control.pid import Gains, Pid, PidConfig  # noqa: E402
from ipmc_control.schedule import LogGainSchedule, schedule_from_parameters  # noqa: E402
from ipmc_control.studies.chapter_case import SECTION_2_4_6  # noqa: E402
from ipmc_sim.rig import rig_from_plant_section  # noqa: E402

PERIOD_S, SEEDS = 0.1, (0, 1)


def _schedule(path) -> LogGainSchedule:
    return schedule_from_parameters(load_document(path)['controller']['ros__parameters'])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('filters', nargs='*', type=float, default=[0.0, 0.2, 0.5],
                        help='derivative filter time constants T_f [s]')
    parser.add_argument('--schedule', action='append', default=[], metavar='YAML',
                        help='one more gain schedule file (controller: schedule_* keys)')
    parser.add_argument('--pid', action='append', default=[], nargs=3, type=float,
                        metavar=('KP', 'KI', 'KD'), help='one more PID [V/m, V/(m s), V s/m]')
    args = parser.parse_args()
    plant = load_document(REPO / 'config' / 'simulated_rig.yaml')['plant_sim']['ros__parameters']
    plant = dict(plant, parameters_file=str(REPO / plant['parameters_file']))
    pid = load_document(REPO / 'config' / 'gs_vs_pid.yaml')['compare']['ros__parameters']
    controllers = (('PID (demo)', Gains(pid['kp'], pid['ki'], pid['kd']), None),
                   ('GS fitted on this rig', None,
                    _schedule(REPO / 'config' / 'schedule_simulated_rig.yaml')),
                   ("GS chapter's", None, LogGainSchedule()))
    controllers += tuple((f'PID {kp:g} / {ki:g} / {kd:g}', Gains(kp, ki, kd), None)
                         for kp, ki, kd in args.pid)
    controllers += tuple((f'GS {path}', None, _schedule(path)) for path in args.schedule)
    reference, duration_s = SECTION_2_4_6['random_stair_step']
    r = reference.sample(int(round(duration_s / PERIOD_S)), PERIOD_S)
    print('| controller | T_f [s] | J [m^2] | jumps > 1 V [%] | wiggle [um] |')
    print('|---|---|---|---|---|')
    for name, gains, schedule in controllers:
        for tf in args.filters:
            figures = []
            for seed in SEEDS:
                rig = rig_from_plant_section(dict(plant, seed=seed))
                loop = run_loop(rig, Pid(gains or schedule.gains(r[0]),
                                         PidConfig(period_s=PERIOD_S, derivative_filter_s=tf)),
                                r, schedule)
                figures.append((tracking_cost(loop.reference_m - loop.measurement_m),
                                *chatter(loop)))
            j, jumps, wiggle = np.mean(figures, axis=0)
            print(f'| {name} | {tf:g} | {j:.4g} | {100 * jumps:.1f} | {1e6 * wiggle:.1f} |',
                  flush=True)


if __name__ == '__main__':
    main()
