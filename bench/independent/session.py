"""A session of one strip on the rig: recordings made one after another, the strip's state
(charges, stress, temperature, the mount's play) carried through the waits between them at
0 V, the wall clock running (a drying strip dries while it waits)."""
from dataclasses import asdict, dataclass, field
import datetime
import math
from typing import List, Optional

import numpy as np

from .effects import Hooks, hooks_of
from .material import Strip
from .mechanics import blocked_outputs, free_laser
from .physics import STATE_SIZE, StripPhysics
from .sensor import measured, sensor_signal, zero_offset_m


@dataclass
class RecordingPlan:
    """One recording as the lab plans it: held voltage levels [(V, s)], the wait at 0 V
    before it [s], what is logged."""

    name: str
    condition: str                      # free | blocked
    sample_rate_hz: float
    segments: list                      # [[level_v, duration_s], ...]
    gap_before_s: float = 120.0
    log_voltage: bool = True            # a voltage_v column (else the command only)
    current_sampled: str = 'after_switch'
    description: str = ''
    command: Optional[list] = None      # an explicit command series instead of segments

    def command_v(self) -> np.ndarray:
        if self.command is not None:
            return np.asarray(self.command, dtype=float)
        parts = [np.full(int(round(d * self.sample_rate_hz)), float(v))
                 for v, d in self.segments]
        return np.concatenate(parts)

    @property
    def duration_s(self) -> float:
        return self.command_v().size / self.sample_rate_hz


@dataclass
class Noise:
    laser_std_m: float = 2e-6
    laser_resolution_m: float = 1e-6
    current_std_a: float = 3e-4
    current_resolution_a: float = 1e-4
    force_std_n: float = 5e-5
    force_resolution_n: float = 1e-5


@dataclass
class Session:
    strip: Strip
    effect: dict                        # {'effect', 'realisation', 'parameters'}
    noise: Noise
    plans: List[RecordingPlan]
    started_at: str                     # ISO 8601 of the session's first sample
    seed: int = 0
    extra: dict = field(default_factory=dict)


@dataclass
class SimulatedRecording:
    name: str
    plan: RecordingPlan
    start_s: float                      # session time of its first sample [s]
    columns: dict                       # the CSV's columns (noisy, as logged)
    clean: dict                         # the same channels without noise
    info: dict                          # the YAML's recording keys


def iso_after(started_at: str, seconds: float) -> str:
    t0 = datetime.datetime.fromisoformat(started_at.replace('Z', '+00:00'))
    t = t0 + datetime.timedelta(seconds=seconds)
    return t.strftime('%Y-%m-%dT%H:%M:%S.') + f'{t.microsecond // 1000:03d}Z'


def _gap(physics: StripPhysics, x, t0_s: float, gap_s: float):
    """The strip waiting at 0 V (driver connected) for gap_s [s]: the state after it."""
    if gap_s <= 0:
        return x
    # the recording's last seconds at 0 V took the fast transients; RK4 is stable to 2.8
    dt = min(0.25, 2.0 / physics.fastest_rate_per_s())
    n = max(1, math.ceil(gap_s / dt))
    return physics.run(np.zeros(n), gap_s / n, x, t0_s, 1, record=False)['x_end']


def _modulus(hooks: Hooks, e0: float, t_s: np.ndarray) -> np.ndarray:
    hyd = hooks.core.hydration
    if hyd is None:
        return np.full(t_s.shape, e0)
    return e0 * np.array([hyd.factors(float(t))[3] for t in t_s])


def simulate_session(session: Session, effect_on: bool = True,
                     extra_plans: Optional[List[RecordingPlan]] = None,
                     extra_start_s: Optional[float] = None) -> List[SimulatedRecording]:
    """Every recording of the session in the order made (and `extra_plans` after them, the
    first of them starting no earlier than `extra_start_s` of session time)."""
    hooks = hooks_of(session.effect if effect_on else None)
    strip = session.strip
    plans = list(session.plans) + list(extra_plans or [])
    x = [0.0] * STATE_SIZE
    t_end = 0.0
    relaxed, play = 0.0, None
    out = []
    physics = {c: StripPhysics(strip, hooks.core, blocked=(c == 'blocked'))
               for c in ('free', 'blocked')}
    for index, plan in enumerate(plans):
        ph = physics[plan.condition]
        gap = plan.gap_before_s if index else 0.0
        if extra_plans and index == len(session.plans) and extra_start_s is not None:
            gap = max(gap, extra_start_s - t_end)
        x = _gap(ph, x, t_end, gap)
        start = t_end + gap
        relaxed *= math.exp(-gap / hooks.relaxation.tau_s) if hooks.relaxation else 0.0
        v = plan.command_v()
        h = 1.0 / plan.sample_rate_hz
        sub = ph.substeps_for(h)
        run = ph.run(v, h, x, start, sub)
        x = run['x_end']
        t_end = start + v.size * h
        dt = h / sub
        fine_t = np.asarray(run['fine_t_s'])
        moment = np.asarray(run['fine_moment_nm'])
        modulus = _modulus(hooks, strip.material.youngs_pa, fine_t)
        force = force_f = None
        if plan.condition == 'blocked':
            force_f, laser_f, relaxed = blocked_outputs(strip, moment, modulus, dt, hooks.mode,
                                                        hooks.relaxation, relaxed)
        else:
            laser_f = free_laser(strip, moment / (modulus * strip.second_moment_m4), dt,
                                 hooks.mode)
        reading_f, play = sensor_signal(laser_f, dt, hooks.sensor, play)
        samples = np.arange(v.size) * sub
        if force_f is not None:
            force = force_f[samples]
        session_t = fine_t[samples]
        reading = reading_f[samples] + zero_offset_m(hooks.sensor, session_t)
        current = np.asarray(run['current_after_a'] if plan.current_sampled == 'after_switch'
                             else run['current_before_a'])
        clean = {'time_s': np.arange(v.size) * h, 'voltage_command_v': v,
                 'voltage_v': np.asarray(run['driver_v']), 'strip_v': np.asarray(run['strip_v']),
                 'current_a': current, 'displacement_m': reading,
                 'true_displacement_m': laser_f[samples]}
        if force is not None:
            clean['force_n'] = force
        out.append(SimulatedRecording(plan.name, plan, start,
                                      _logged(session, index, plan, clean),
                                      clean, _info(session, plan, start)))
    return out


def _logged(session: Session, index: int, plan: RecordingPlan, clean: dict) -> dict:
    """The columns as the rig logs them: noise from generators seeded per recording and
    channel (the same with the effect off, so a comparison shows the physics only)."""
    n = session.noise

    def rng(channel):
        return np.random.default_rng([session.seed, index, channel])

    cols = {'time_s': clean['time_s'], 'voltage_command_v': clean['voltage_command_v']}
    if plan.log_voltage:
        cols['voltage_v'] = np.round(clean['voltage_v'], 4)
    cols['current_a'] = measured(clean['current_a'], rng(1), n.current_std_a,
                                 n.current_resolution_a)
    cols['displacement_m'] = measured(clean['displacement_m'], rng(2), n.laser_std_m,
                                      n.laser_resolution_m)
    if 'force_n' in clean:
        cols['force_n'] = measured(clean['force_n'], rng(3), n.force_std_n,
                                   n.force_resolution_n)
    return cols


def _info(session: Session, plan: RecordingPlan, start_s: float) -> dict:
    s = session.strip
    return {'sample_rate_hz': float(plan.sample_rate_hz), 'geometry': s.geometry_mapping(),
            'laser_position_m': float(s.laser_position_m), 'condition': plan.condition,
            'medium': s.medium, 'started_at': iso_after(session.started_at, start_s),
            'description': plan.description or plan.name,
            'current_sampled': plan.current_sampled}


def plan_mapping(plan: RecordingPlan) -> dict:
    d = asdict(plan)
    d.pop('command')
    return d
