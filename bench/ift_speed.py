"""Benchmark: a full IFT tuning (5 iterations, one target) through the node graph in
lockstep, against the chapter's 600 s of rig time and against the same session in-process.

- baseline: tuning.Tuner with the in-process closed loop (SimulatedRig + Pid, no ROS) on the
  plant of config/ift_tune_1p5mm.yaml: the pure cost of the arithmetic and the model;
- graph: ros2_ws/rig.sh config/ift_tune_1p5mm.yaml --job tune (plant_sim in lockstep,
  controller, recorder, experiment_runner, ift_supervisor); ift_wall_s = wall time of the
  Tune action (goal sent to result, measured by the tune CLI); the script's total (graph
  start-up and shut-down included) is printed too.
The chapter's session is 5 x (normal + gradient) x 60 s = 600 s of rig time; ours runs one
more (final) experiment, also reported. Both runs use the same seed, so the tuned gains
must agree: printed as a check.

Last line: ift_wall_s=<x> speedup_vs_rig=<y>   (goal: x <= 15, y >= 40)

    ros2_ws/setup.sh && ros2_ws/.venv/bin/python bench/ift_speed.py
"""
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import time

REPO = pathlib.Path(__file__).resolve().parents[1]
for pkg in ('ipmc_common', 'ipmc_sim', 'ipmc_control'):
    sys.path.insert(0, str(REPO / pkg))

from machine import Phase, require_idle  # noqa: E402

from ipmc_common.parameter_files import load_document, section  # noqa: E402
from ipmc_control.closed_loop import loop_runner  # noqa: E402
from ipmc_control.pid import config_from_parameters  # noqa: E402
from ipmc_control.tuning import Tuner  # noqa: E402
from ipmc_control.tuning_file import load_tune  # noqa: E402
from ipmc_sim.rig import rig_from_plant_section  # noqa: E402

CONFIG = REPO / 'config' / 'ift_tune_1p5mm.yaml'
CHAPTER_RIG_S = 5 * 2 * 60.0


def in_process():
    doc = load_document(CONFIG)
    settings = dict(section(doc, 'plant_sim'))
    settings['parameters_file'] = str(REPO / settings['parameters_file'])
    config = config_from_parameters(section(doc, 'controller'))
    spec = load_tune(doc)
    start = time.perf_counter()
    tuner = Tuner(spec.settings, config)
    state = tuner.run(loop_runner(rig_from_plant_section(settings), config,
                                  spec.settings.samples))
    gains = state.final.gains
    return time.perf_counter() - start, {'kp': gains.kp, 'ki': gains.ki, 'kd': gains.kd}, \
        spec.settings


def through_graph(folder):
    start = time.perf_counter()
    done = subprocess.run([str(REPO / 'ros2_ws' / 'rig.sh'), str(CONFIG), str(folder),
                           '--job', 'tune'], capture_output=True, text=True, cwd=REPO,
                          env=dict(os.environ, MPLBACKEND='Agg'))
    total = time.perf_counter() - start
    if done.returncode != 0:
        sys.exit(f'rig.sh failed:\n{done.stdout}\n{done.stderr}')
    return total, json.loads((folder / 'tuning.json').read_text())


def main():
    subprocess.run([str(REPO / 'ros2_ws' / 'setup.sh')], check=True, capture_output=True)
    require_idle()
    with Phase() as alone:
        base_s, base_gains, settings = in_process()
    with tempfile.TemporaryDirectory() as tmp, Phase() as graph:
        total_s, result = through_graph(pathlib.Path(tmp))
    experiments = len(result['bag_paths'])
    rig_s = experiments * settings.duration_s
    wall = result['wall_time_s']
    same = all(abs(result['final'][k] - base_gains[k]) <= 1e-9 * max(1.0, base_gains[k])
               for k in ('kp', 'ki', 'kd'))
    print(f'in-process baseline: {base_s:.2f} s for the whole session (no ROS); '
          f'{alone.report()}')
    print(f'graph, lockstep: Tune action {wall:.2f} s ({experiments} experiments, '
          f'{rig_s:.0f} s of rig time); rig.sh total {total_s:.2f} s incl. start-up')
    print(f'graph / in-process: {wall / base_s:.1f}x; rig time / wall: {rig_s / wall:.1f}x; '
          f'same tuned gains as in-process: {"yes" if same else "NO"} '
          f"(Kp {result['final']['kp']:.2f} / {base_gains['kp']:.2f}); {graph.report()}")
    print(f'ift_wall_s={wall:.2f} speedup_vs_rig={CHAPTER_RIG_S / wall:.1f}')


if __name__ == '__main__':
    main()
