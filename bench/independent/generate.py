"""Write the independent benchmark's cases: per case DIR/CASE/ with its recordings (NAME.csv +
NAME.yaml, ipmc-csv-1) and truth.json, and DIR/manifest.json.

    python bench/independent/generate.py --out DIR [--seed N] [--no-effect-size] [CASE ...]

CASE: a case's name, or its number (07). truth.json's `effect_size` compares every channel
with the same session simulated with the effect off (same noise draws), in units of the
channel's noise: how far above the noise a `mild` case is.
"""
import argparse
import json
import math
import pathlib
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from independent.cases import DEFAULT_SEED, Case, build_case, case_specs, spec_named  # noqa: E402
from independent.files import write_recording  # noqa: E402
from independent.session import RecordingPlan, plan_mapping, simulate_session  # noqa: E402

CHANNELS = ('current_a', 'displacement_m', 'force_n')
MAX_SUGGESTED_SAMPLES = 60000


def _noise_of(case: Case, channel: str) -> float:
    n = case.session.noise
    return {'current_a': n.current_std_a, 'displacement_m': n.laser_std_m,
            'force_n': n.force_std_n}[channel]


def effect_size(case: Case, recordings) -> dict:
    """Per recording and channel: the effect's rms and peak change over the noise, and the
    peak change over the channel's peak (noise-free, same session with the effect off)."""
    if case.spec.effect == 'none':
        return {}
    off = simulate_session(case.session, effect_on=False)
    out = {}
    for on, nominal in zip(recordings, off):
        row = {}
        for ch in CHANNELS:
            if ch not in on.clean:
                continue
            d = on.clean[ch] - nominal.clean[ch]
            noise = _noise_of(case, ch)
            peak = float(np.nanmax(np.abs(nominal.clean[ch])))
            row[ch] = {'rms_over_noise': float(np.sqrt(np.nanmean(d * d)) / noise),
                       'peak_over_noise': float(np.nanmax(np.abs(d)) / noise),
                       'peak_relative': float(np.nanmax(np.abs(d)) / peak) if peak else 0.0}
        out[on.name] = row
    best = {ch: max((r[ch]['rms_over_noise'] for r in out.values() if ch in r), default=0.0)
            for ch in CHANNELS}
    out['max_rms_over_noise'] = best
    return out


def _check(rec):
    for ch in ('current_a', 'displacement_m'):
        if not np.all(np.isfinite(rec.columns[ch])):
            raise RuntimeError(f'{rec.name}: {ch} not finite (the laser lost the strip?)')


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, (np.floating, float)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    return x


def truth_of(case: Case, recordings, size: dict) -> dict:
    s = case.spec
    return _jsonable({
        'case': s.name, 'effect': s.effect, 'truth_verdict': s.truth,
        'realisation': s.realisation, 'severity': s.severity, 'protocol': s.protocol,
        'parameters': case.session.effect['parameters'], 'order': case.order,
        'strip': case.session.strip.as_mapping(), 'seed': case.seed,
        'top_voltage_v': case.v_max, 'noise': vars(case.session.noise),
        'recordings': [{**plan_mapping(r.plan), 'started_at': r.info['started_at'],
                        'start_s': r.start_s, 'samples': int(r.columns['time_s'].size)}
                       for r in recordings],
        'notes': case.notes, 'effect_size': size})


def write_case(case: Case, out_dir, with_effect_size: bool = True) -> dict:
    """Simulate and write one case; its manifest row."""
    directory = pathlib.Path(out_dir) / case.spec.name
    recordings = simulate_session(case.session)
    for rec in recordings:
        _check(rec)
        write_recording(directory, rec.name, rec.columns, rec.info)
    size = effect_size(case, recordings) if with_effect_size else {}
    (directory / 'truth.json').write_text(json.dumps(truth_of(case, recordings, size),
                                                     indent=1))
    s = case.spec
    return {'name': s.name, 'effect': s.effect, 'truth': s.truth, 'severity': s.severity,
            'protocol': s.protocol, 'realisation': s.realisation, 'order': case.order,
            'recordings': len(recordings),
            'samples': int(sum(r.columns['time_s'].size for r in recordings)),
            'recorded_s': float(sum(r.plan.duration_s for r in recordings)),
            'max_rms_over_noise': size.get('max_rms_over_noise', {})}


# ------------------------------------------------------------------ suggested recordings

def _plan_of_suggestion(case: Case, suggestion: dict, name: str) -> RecordingPlan:
    """The recording a diagnosis asks for, within what this strip can do: |V| at most the
    session's top voltage (beyond it the laser loses the strip), at most
    MAX_SUGGESTED_SAMPLES samples."""
    rate = float(suggestion.get('sample_rate_hz') or case.session.plans[0].sample_rate_hz)
    condition = suggestion.get('condition', 'free')
    if condition not in ('free', 'blocked'):
        condition = 'free'
    v = suggestion.get('voltage', {})
    top = case.v_max
    if v.get('kind') == 'sine':
        n = int(round(float(v['duration_s']) * rate))
        t = np.arange(min(n, MAX_SUGGESTED_SAMPLES)) / rate
        amp = min(abs(float(v['amplitude_v'])), top)
        command = list(amp * np.sin(2 * np.pi * float(v['frequency_hz']) * t))
        plan = RecordingPlan(name, condition, rate, [], command=command)
    else:
        hold = float(v.get('hold_s', 10.0))
        levels = [float(np.clip(x, -top, top)) for x in v.get('levels_v', [0.0, top, 0.0])]
        per = max(1, min(int(round(hold * rate)), MAX_SUGGESTED_SAMPLES // max(1, len(levels))))
        plan = RecordingPlan(name, condition, rate, [[x, per / rate] for x in levels])
    first = case.session.plans[0]
    plan.log_voltage, plan.current_sampled = first.log_voltage, first.current_sampled
    plan.gap_before_s = max(p.gap_before_s for p in case.session.plans[1:] or [first])
    plan.description = f"suggested by diagnose: {suggestion.get('reason', '')}"[:200]
    return plan


def suggested_recording(case: Case, suggestion: dict, out_dir, name: str = 'suggested'):
    """Synthesize the recording a diagnosis suggested (its `suggested_recording` mapping)
    for this case's strip and truth, made after the session at `start_after_s` of operating
    time since the first recording's start (or, if that falls within the session, after
    the session's last recording and the usual wait). Returns (csv, yaml) paths."""
    plan = _plan_of_suggestion(case, suggestion, name)
    start = suggestion.get('start_after_s')
    recordings = simulate_session(case.session, extra_plans=[plan],
                                  extra_start_s=float(start) if start is not None else None)
    rec = recordings[-1]
    _check(rec)
    return write_recording(out_dir, rec.name, rec.columns, rec.info)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--out', required=True, type=pathlib.Path)
    ap.add_argument('--seed', type=int, default=DEFAULT_SEED)
    ap.add_argument('--no-effect-size', action='store_true',
                    help='skip the effect-off comparison (twice as fast)')
    ap.add_argument('cases', nargs='*', help='case names or numbers (default: all)')
    args = ap.parse_args(argv)
    specs = [spec_named(c) for c in args.cases] if args.cases else case_specs()
    args.out.mkdir(parents=True, exist_ok=True)
    manifest_path = args.out / 'manifest.json'
    rows = {}
    if manifest_path.exists() and args.cases:     # adding to an existing set
        old = json.loads(manifest_path.read_text())
        if old.get('seed') == args.seed:
            rows = {r['name']: r for r in old.get('cases', [])}
    for spec in specs:
        t0 = time.time()
        case = build_case(spec, args.seed)
        rows[spec.name] = write_case(case, args.out, not args.no_effect_size)
        print(f'{spec.name}: {rows[spec.name]["recordings"]} recordings, '
              f'{rows[spec.name]["samples"]} samples, {time.time() - t0:.1f} s',
              file=sys.stderr)
    order = [s.name for s in case_specs() if s.name in rows]
    manifest = {'generator': 'bench/independent/generate.py', 'seed': args.seed,
                'cases': [rows[n] for n in order]}
    manifest_path.write_text(json.dumps(_jsonable(manifest), indent=1))
    return 0


if __name__ == '__main__':
    sys.exit(main())
