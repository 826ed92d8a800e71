"""Score `diagnose` on the independent cases: one diagnose run per case (its recordings in the
case's `order`), its verdict against the truth.

    python bench/independent/score.py --cases DIR [--out DIR] [--workers N] [CASE ...]

Right: the verdict equals the truth (`none` for none, `unexplained` for an effect beyond the
library, else the effect's name). A library verdict on a `none` case is a false claim. A
verdict `ambiguous` (with `candidates` [{name, variant}] and `suggested_recording`) is right
only when the truth is among the candidates and, after this bench synthesizes the suggested
recording for the same strip and truth (generate.suggested_recording), appends it and runs
diagnose again, the new verdict is the truth.

One line per case on stdout (case, protocol, truth, verdict, right/wrong, wall seconds, the
load average as `uptime` shows it), then the accuracy per protocol and per effect, and last
    independent_accuracy=<x> false_claims=<n> unexplained_right=<k>/<m>
    median_case_wall_s=<x> max_case_wall_s=<y>
Progress goes to stderr; every result to --out/results.json.
"""
import argparse
import json
import os
import pathlib
import shutil
import statistics
import subprocess
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from independent.cases import LIBRARY, build_case, spec_named  # noqa: E402
from independent.generate import suggested_recording  # noqa: E402

REPO = pathlib.Path(__file__).resolve().parents[2]
RUN_SH = REPO / 'ros2_ws' / 'run.sh'


def load_average() -> str:
    try:
        return ' '.join(pathlib.Path('/proc/loadavg').read_text().split()[:3])
    except OSError:
        return os.popen('uptime').read().strip().split('load average:')[-1].strip()


def run_diagnose(recordings, out_dir: pathlib.Path, workers: int, timeout_s: float):
    """(diagnosis.json's mapping or None, wall seconds, error text)."""
    if out_dir.exists():
        shutil.rmtree(out_dir)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    cmd = [str(RUN_SH), 'ipmc_identification', 'diagnose']
    for r in recordings:
        cmd += ['--recording', str(r)]
    cmd += ['--out', str(out_dir), '--quiet', '--workers', str(workers)]
    env = dict(os.environ)
    for threads in ('OMP_NUM_THREADS', 'OPENBLAS_NUM_THREADS', 'MKL_NUM_THREADS'):
        env.setdefault(threads, '1')
    t0 = time.monotonic()
    try:
        proc = subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, text=True,
                              timeout=timeout_s)
    except subprocess.TimeoutExpired:
        return None, time.monotonic() - t0, f'timed out after {timeout_s:g} s'
    wall = time.monotonic() - t0
    result = out_dir / 'diagnosis.json'
    if proc.returncode != 0 or not result.exists():
        tail = (proc.stderr or proc.stdout or '').strip().splitlines()[-5:]
        return None, wall, f'exit {proc.returncode}: ' + ' | '.join(tail)
    return json.loads(result.read_text()), wall, ''


def _candidates(diagnosis: dict):
    out = []
    for c in diagnosis.get('candidates') or []:
        out.append(c.get('name') if isinstance(c, dict) else str(c))
    return out


def score_case(case_dir: pathlib.Path, out_root: pathlib.Path, workers: int,
               timeout_s: float) -> dict:
    truth = json.loads((case_dir / 'truth.json').read_text())
    name, expected = truth['case'], truth['truth_verdict']
    recordings = [case_dir / n for n in truth['order']]
    row = {'case': name, 'protocol': truth['protocol'], 'effect': truth['effect'],
           'truth': expected, 'severity': truth['severity'],
           'realisation': truth['realisation']}
    diagnosis, wall, error = run_diagnose(recordings, out_root / name / 'diagnosis',
                                          workers, timeout_s)
    row.update(wall_s=wall, load=load_average(), error=error)
    verdict = diagnosis.get('verdict') if diagnosis else 'error'
    row['first_verdict'] = verdict
    final = verdict
    if verdict == 'ambiguous':
        names = _candidates(diagnosis)
        row['candidates'] = names
        row['suggested_recording'] = diagnosis.get('suggested_recording')
        if expected in names and isinstance(diagnosis.get('suggested_recording'), dict):
            case = build_case(spec_named(name), truth['seed'])
            target = out_root / name / 'suggested'
            csv_path, _ = suggested_recording(case, diagnosis['suggested_recording'], target)
            again, wall2, error2 = run_diagnose(recordings + [csv_path.with_suffix('')],
                                                out_root / name / 'diagnosis_after',
                                                workers, timeout_s)
            row.update(second_wall_s=wall2, second_error=error2)
            final = again.get('verdict') if again else 'error'
            row['wall_s'] = wall + wall2
        else:
            final = 'ambiguous'
    row['verdict'] = final
    row['right'] = final == expected
    row['false_claim'] = expected == 'none' and final in LIBRARY
    return row


def _accuracy(rows, key):
    groups = {}
    for r in rows:
        groups.setdefault(r[key], []).append(r['right'])
    return {k: (sum(v), len(v)) for k, v in sorted(groups.items())}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--cases', required=True, type=pathlib.Path,
                    help='the directory generate.py wrote')
    ap.add_argument('--out', type=pathlib.Path, default=None,
                    help='where diagnose writes and results.json goes (default: CASES/score)')
    ap.add_argument('--workers', type=int, default=1, help='passed to diagnose')
    ap.add_argument('--timeout', type=float, default=1800.0, help='per diagnose run [s]')
    ap.add_argument('cases_wanted', nargs='*', metavar='CASE', help='names (default: all)')
    args = ap.parse_args(argv)
    out = args.out or args.cases / 'score'
    manifest = json.loads((args.cases / 'manifest.json').read_text())
    names = [c['name'] for c in manifest['cases']]
    if args.cases_wanted:
        names = [n for n in names if any(n == w or n.startswith(w + '_') or n[:2] == w
                                         for w in args.cases_wanted)]
    rows = []
    for i, name in enumerate(names, 1):
        print(f'[{i}/{len(names)}] {name} ...', file=sys.stderr, flush=True)
        row = score_case(args.cases / name, out, args.workers, args.timeout)
        rows.append(row)
        extra = f" first={row['first_verdict']}" if row['first_verdict'] != row['verdict'] else ''
        err = f" error={row['error']}" if row['error'] else ''
        print(f"{name} {row['protocol']} truth={row['truth']} verdict={row['verdict']}{extra} "
              f"{'right' if row['right'] else 'wrong'} {row['wall_s']:.1f}s "
              f"load={row['load']}{err}", flush=True)
    if not rows:
        print('no cases', file=sys.stderr)
        return 1
    by_protocol, by_effect = _accuracy(rows, 'protocol'), _accuracy(rows, 'effect')
    for title, table in (('protocol', by_protocol), ('effect', by_effect)):
        print(f'accuracy by {title}:')
        for k, (right, n) in table.items():
            print(f'  {k:32s} {right}/{n} = {right / n:.2f}')
    beyond = [r for r in rows if r['truth'] == 'unexplained']
    walls = [r['wall_s'] for r in rows]
    summary = {'independent_accuracy': sum(r['right'] for r in rows) / len(rows),
               'false_claims': sum(r['false_claim'] for r in rows),
               'unexplained_right': sum(r['right'] for r in beyond),
               'unexplained_cases': len(beyond),
               'median_case_wall_s': statistics.median(walls), 'max_case_wall_s': max(walls),
               'by_protocol': by_protocol, 'by_effect': by_effect}
    out.mkdir(parents=True, exist_ok=True)
    (out / 'results.json').write_text(json.dumps({'summary': summary, 'cases': rows},
                                                 indent=1, default=str))
    print(f"independent_accuracy={summary['independent_accuracy']:.3f} "
          f"false_claims={summary['false_claims']} "
          f"unexplained_right={summary['unexplained_right']}/{len(beyond)} "
          f"median_case_wall_s={summary['median_case_wall_s']:.1f} "
          f"max_case_wall_s={summary['max_case_wall_s']:.1f}")
    return 0


if __name__ == '__main__':
    sys.exit(main())
