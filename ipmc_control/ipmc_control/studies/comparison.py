"""GS against PID (chapter section 2.4.6): the plan from a `compare:` section, the step
figures of each run, and the report beside the chapter's J (pure)."""
from dataclasses import dataclass
import json
import math
import pathlib
from typing import Dict, List, Optional, Tuple

from ipmc_common.checks import check_range
from ipmc_common.parameter_files import load_document, section

from ..chapter import GS_VS_PID
from ..errors import ConfigError
from ..experiment_file import reference_from_dict, section_with_named_entries
from ..loop_record import LoopRecord
from ..metrics import step_figures
from ..pid import Gains
from ..reference import Reference

SECTION = 'compare'
KEYS = {'references', 'kp', 'ki', 'kd', 'schedule_file', 'cutoffs_m', 'sample_rate_hz'}
STEP_KINDS = ('stairs', 'levels', 'step')      # references with set-point changes


@dataclass(frozen=True)
class ComparePlan:
    runs: List[Tuple[str, Reference, float]]   # name, reference, duration [s]
    gains: Gains                               # of the PID
    cutoffs_m: List[float]                     # one GS run per cut-off [m]
    schedule: Dict[str, float]                 # schedule_* parameters for the controller
    sample_rate_hz: float

    def controllers(self) -> List[Tuple[str, Optional[float]]]:
        """(label, cut-off) of every controller run per reference; None: the PID."""
        return [('PID', None)] + [(f'GS {c * 1e6:.0f} um', c) for c in self.cutoffs_m]


def final_gains_of_tuning(path) -> Gains:
    """The final gains of a `tune` run's tuning.json."""
    path = pathlib.Path(path)
    try:
        final = json.loads(path.read_text())['final']
        return Gains(final['kp'], final['ki'], final['kd'])
    except OSError as err:
        raise ConfigError(f"cannot read tuning result '{path}': {err.strerror}") from err
    except (json.JSONDecodeError, KeyError, TypeError) as err:
        raise ConfigError(f"'{path}' is not a tuning.json with final kp, ki, kd "
                          f'({err!r})') from err


def load_compare(document, pid_from=None) -> ComparePlan:
    params, names = section_with_named_entries(document, SECTION, 'references', KEYS,
                                               'duration_s and reference')
    runs = []
    for name in names:
        item = params.get(name)
        if not isinstance(item, dict) or set(item) - {'reference', 'duration_s'}:
            raise ConfigError(f"'{name}' must be a mapping with reference and duration_s")
        runs.append((name, reference_from_dict(item.get('reference')),
                     check_range(f'{name}.duration_s', item.get('duration_s', 60.0),
                                 0.0, 86400.0, 's', low_open=True)))
    gains = (final_gains_of_tuning(pid_from) if pid_from else
             Gains(params.get('kp', 1480.53), params.get('ki', 1903.93),
                   params.get('kd', 476.95)))
    cutoffs = params.get('cutoffs_m', [3e-4, 5e-4])
    if not (isinstance(cutoffs, list) and cutoffs):
        raise ConfigError("'cutoffs_m' must be a non-empty list of cut-offs [m]")
    cutoffs = [check_range(f'cutoffs_m[{i}]', c, 0.0, 0.05, 'm', low_open=True)
               for i, c in enumerate(cutoffs)]
    schedule = {}
    if params.get('schedule_file'):
        controller = section(load_document(params['schedule_file']), 'controller')
        schedule = {k: v for k, v in controller.items()
                    if k.startswith('schedule_') and k != 'schedule_cutoff_m'}
    rate = check_range('sample_rate_hz', params.get('sample_rate_hz', 10.0), 1.0, 1000.0, 'Hz')
    return ComparePlan(runs, gains, cutoffs, schedule, rate)


def step_summary(record: LoopRecord) -> List[dict]:
    """Overshoot and settling per set-point change of one run."""
    return [f.__dict__ for f in step_figures(record.time_s, record.reference_m,
                                             record.measurement_m)]


def _seconds(value: float) -> str:
    return 'never' if math.isnan(value) else f'{value:.1f}'


def report_markdown(rows, gains: Gains, cutoffs) -> str:
    """rows: reference name -> controller label -> {'cost_j', 'steps'}. A settling time
    that the run never reached reads 'never'."""
    labels = ['PID'] + [f'GS {c * 1e6:.0f} um' for c in cutoffs]
    lines = ['# GS against PID (chapter section 2.4.6) on this rig', '',
             f'PID gains: Kp {gains.kp:.1f} V/m, Ki {gains.ki:.1f} V/(m s), Kd {gains.kd:.1f} '
             'V s/m. J of eq. 2.15 [m^2].', '',
             '| reference | ' + ' | '.join(f'J {x}' for x in labels)
             + f' | GS/PID (ours, {labels[1][3:]}) | chapter J PID | chapter J GS | '
             'GS/PID (chapter) | same direction |', '|' + '---|' * (len(labels) + 6)]
    for name, row in rows.items():
        j = [row[x]['cost_j'] for x in labels]
        ours = j[1] / j[0]
        theirs = GS_VS_PID.get(name)
        if theirs:
            ratio = theirs['gs'] / theirs['pid']
            agree = 'yes' if (ours < 1) == (ratio < 1) else 'no'
            chapter = f"{theirs['pid']:.3g} | {theirs['gs']:.3g} | {ratio:.2f} | {agree}"
        else:
            chapter = '- | - | - | -'
        lines.append(f'| {name} | ' + ' | '.join(f'{v:.3g}' for v in j)
                     + f' | {ours:.2f} | {chapter} |')
    for name, row in rows.items():
        steps = {x: row[x]['steps'] for x in labels}
        if len(steps['PID']) < 2:
            continue
        lines += ['', f'## {name}: overshoot [%] / settling time into +-5% [s] per set-point '
                  'change', '', '| t [s] | from -> to [mm] | ' + ' | '.join(labels) + ' |',
                  '|' + '---|' * (len(labels) + 2)]
        for k, step in enumerate(steps['PID']):
            cells = [f"{steps[x][k]['overshoot_percent']:.0f} / "
                     + _seconds(steps[x][k]['settling_s']) for x in labels]
            lines.append(f"| {step['time_s']:.0f} | {step['from_m'] * 1e3:g} -> "
                         f"{step['to_m'] * 1e3:g} | " + ' | '.join(cells) + ' |')
    return '\n'.join(lines) + '\n'
