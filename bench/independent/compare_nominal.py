"""How close this bench's nominal physics is to the project's model (ipmc_sim's Plant): a
step sequence on the chapter's identification sample, current and moment compared sample
by sample, and the free laser reading and blocked force of the continuous beam against
the model's 1 mm segments. With CASE names: each recording of those cases (noise-free)
against the model run from rest with the strip's true parameters, in noise widths (what
the strip carries over from the recording before, and the beam's discretisation, leave).
Not used by the generator (which imports no project package); run it to see that `none`
cases are the chapter's model and nothing else.

    python bench/independent/compare_nominal.py [CASE ...]   (after ros2_ws/install/setup.sh)
"""
import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from independent.effects import CoreHooks  # noqa: E402
from independent.material import TABLE_2_2, Strip, load_table  # noqa: E402
from independent.mechanics import BlockedTable, arc_reading_m, free_reading_m  # noqa: E402
from independent.physics import STATE_SIZE, StripPhysics  # noqa: E402


def against_model(name: str):
    """Per recording of a case: the largest difference of each channel from the model's
    run from rest, over the channel's noise."""
    from independent.cases import build_case, spec_named
    from independent.session import simulate_session
    from ipmc_common.geometry import Geometry
    from ipmc_sim.model.parameters import parameters_from_mapping
    from ipmc_sim.model.plant import Plant
    from ipmc_sim.model.sensor import LaserSensor

    case = build_case(spec_named(name))
    strip, noise = case.session.strip, case.session.noise
    mapping = {**strip.material.as_mapping(), 'identified_voltage_max_V': 3.0}
    plant = Plant(Geometry(**strip.geometry_mapping()), parameters_from_mapping(mapping),
                  sensor=LaserSensor(strip.laser_position_m))
    print(case.spec.name)
    for rec in simulate_session(case.session, effect_on=False):
        h = 1.0 / rec.plan.sample_rate_hz
        blocked = rec.plan.condition == 'blocked'
        model = plant.simulate(rec.clean['voltage_command_v'], h, blocked_force=blocked)
        current = (model.current_a if rec.plan.current_sampled == 'after_switch'
                   else model.current_before_switch_a)
        row = {'current_a': np.max(np.abs(rec.clean['current_a'] - current))
               / noise.current_std_a}
        if blocked:
            row['force_n'] = (np.max(np.abs(rec.clean['force_n'] - model.blocked_force_n))
                              / noise.force_std_n)
        else:
            row['displacement_m'] = (np.nanmax(np.abs(rec.clean['displacement_m']
                                                      - model.sensor_m)) / noise.laser_std_m)
        print(f'  {rec.name:18s} ' + ' '.join(f'{k} {v:6.3f}' for k, v in row.items())
              + '  (largest difference / noise)')


def main(argv=None) -> int:
    names = sys.argv[1:] if argv is None else argv
    if names:
        for name in names:
            against_model(name)
        return 0
    from ipmc_common.geometry import Geometry
    from ipmc_sim.model.beam import Beam
    from ipmc_sim.model.parameters import load_parameters
    from ipmc_sim.model.plant import Plant

    geo = (0.024, 0.005, 0.010, 0.0007)
    strip = Strip(*geo, material=load_table())
    plant = Plant(Geometry(*geo), load_parameters(TABLE_2_2))
    for rate in (50.0, 1000.0):
        h = 1.0 / rate
        v = np.concatenate([np.zeros(int(rate)), np.full(int(10 * rate), 3.0),
                            np.zeros(int(5 * rate)), np.full(int(5 * rate), -2.0)])
        ph = StripPhysics(strip, CoreHooks())
        sub = ph.substeps_for(h)
        mine = ph.run(v, h, [0.0] * STATE_SIZE, 0.0, sub)
        model = plant.simulate(v, h)
        di = np.max(np.abs(np.array(mine['current_after_a']) - model.current_a))
        dm = np.max(np.abs(np.array(mine['fine_moment_nm'])[::sub][:-1] - model.moment_nm))
        print(f'{rate:6.0f} Hz: current {di / np.max(np.abs(model.current_a)):.2e}, '
              f'moment {dm / np.max(np.abs(model.moment_nm)):.2e} of the peak')
    beam = Beam(Geometry(*geo), strip.material.youngs_pa)
    ei = strip.material.youngs_pa * strip.second_moment_m4
    moment = np.linspace(-0.6, 0.6, 61) * ei / strip.length_beam_m
    x_l = 0.015
    y_model = beam.displacement_at_x(moment, x_l)
    y_mine = free_reading_m(moment / ei, x_l, strip.length_beam_m)
    y_arc = arc_reading_m(moment / ei, x_l, strip.length_beam_m)
    force_model = beam.blocked_force(moment)
    p, _ = BlockedTable(0.6, x_l / strip.length_beam_m).force_and_laser(
        moment * strip.length_beam_m / ei)
    force_mine = -p * ei / strip.length_beam_m ** 2
    peak = np.max(np.abs(y_model))
    free = np.max(np.abs(y_mine - y_model)) / peak
    arc = np.max(np.abs(y_arc - y_model)) / peak
    blocked = np.max(np.abs(force_mine - force_model)) / np.max(np.abs(force_model))
    print(f'free reading at up to 0.6 rad: {free:.2e} of the peak (the continuous arc: '
          f'{arc:.2e}); blocked force (continuous elastica): {blocked:.2e}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
