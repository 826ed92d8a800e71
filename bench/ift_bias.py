"""Study: how far IFT's two-experiment gradient is from the true gradient of J on the
simulated IPMC (noise-free), below and in saturation (chapter: not discussed).

For each case the gradient of J at the given gains is computed four ways, in-process:
  fd          central finite differences of J (0.1% of each gain): the truth;
  standard    the chapter's gradient experiment (reference r - y1);
  exclude     the same, saturated samples of the normal experiment left out of dJ/drho, R;
  perturb     gradient experiment r + 0.1 (r - y1), y2 = (y2' - y1) / 0.1 (linearised along
              the normal run; needs independent noise in a third experiment on a real rig).
Error = |rho (g - g_fd)| / |rho g_fd| (gradients scaled by the gains so the three units
compare), and whether the Gauss-Newton step from g lowers J (the step the supervisor takes).

    ros2_ws/setup.sh && ros2_ws/.venv/bin/python bench/ift_bias.py
"""
import pathlib
import sys

import numpy as np

REPO = pathlib.Path(__file__).resolve().parents[1]
for pkg in ('ipmc_common', 'ipmc_sim', 'ipmc_control'):
    sys.path.insert(0, str(REPO / pkg))

from ipmc_control.closed_loop import run_loop  # noqa: E402
from ipmc_control.ift import gauss_newton_step  # noqa: E402
from ipmc_control.pid import Gains, Pid, PidConfig  # noqa: E402
from ipmc_control.reference import Reference  # noqa: E402
from ipmc_sim.rig import rig_from_settings  # noqa: E402

CONFIG = PidConfig(period_s=0.1, derivative_on='error', derivative_filter_s=0.1)
CASES = [('0.3 mm, below saturation', 3e-4, Gains(1000.0, 500.0, 50.0)),
         ('1 mm, below saturation', 1e-3, Gains(1000.0, 500.0, 50.0)),
         ('3 mm, saturated', 3e-3, Gains(1000.0, 500.0, 50.0)),
         ('1.5 mm, tuned gains, saturated', 1.5e-3, Gains(2146.0, 1170.0, 1664.0))]


def main():
    rig = rig_from_settings({'parameters_file': str(REPO / 'config' / 'materials' /
                                                    'nafion_pt_table_2_2.yaml'),
                             'laser_resolution_m': 0.0, 'laser_noise_m': 0.0})

    def loop(gains, reference):
        rig.reset()
        return run_loop(rig, Pid(gains, CONFIG), reference)

    def cost(rho, reference):
        return loop(Gains(*rho), reference).cost_j

    print(f'{"case":34s} {"sat.":>5s} | error vs fd: {"standard":>9s} {"exclude":>8s} '
          f'{"perturb":>8s} | J after the GN step / J: standard, exclude, perturb')
    for name, target, gains in CASES:
        r = Reference('stairs', target).sample(600, 0.1)
        rho = np.array([gains.kp, gains.ki, gains.kd])
        normal = loop(gains, r)
        e = normal.error_m                               # r - y1
        fd = []
        for i in range(3):
            h = 1e-3 * rho[i]
            up, down = rho.copy(), rho.copy()
            up[i] += h
            down[i] -= h
            fd.append((cost(up, r) - cost(down, r)) / (2 * h))
        fd = np.array(fd)
        y2 = loop(gains, e).measurement_m
        y2p = (loop(gains, r + 0.1 * e).measurement_m - normal.measurement_m) / 0.1
        steps = {'standard': gauss_newton_step(gains, CONFIG, e, y2),
                 'exclude': gauss_newton_step(gains, CONFIG, e, y2, use=~normal.saturated),
                 'perturb': gauss_newton_step(gains, CONFIG, e, y2p)}
        errors = {k: np.linalg.norm(rho * (s.gradient - fd)) / np.linalg.norm(rho * fd)
                  for k, s in steps.items()}
        j0 = cost(rho, r)
        after = {k: cost([s.gains.kp, s.gains.ki, s.gains.kd], r) / j0 for k, s in steps.items()}
        print(f'{name:34s} {normal.saturated.mean():5.0%} | {"":12s} '
              + ' '.join(f'{errors[k]:8.0%}' for k in steps) + ' | '
              + ', '.join(f'{after[k]:.3f}' for k in steps))


if __name__ == '__main__':
    main()
