"""The IPMC stepper motor of chapter section 2.3 (pure, no ROS): 2 or 4 strips whose tips push
pins on a shaft round, 45 degrees per pulse.

The chapter gives the principle (pins on two layers, one layer per strip, 90 degrees apart
on a layer, the layers 45 degrees out of phase; +-3 V pulses, one per 45 degree step; a
pause with two strips so that a returning strip clears the pins; two pairs 135 degrees
apart turn without pause) and the friction, not the layout. Ours, every number a setting:

- The pins stand on a circle of radius `pin_radius_m` (5 mm). Each strip's tip bends
  across the shaft along a straight path at `tip_path_radius_m` (4.5 mm) from the axis:
  the path cuts the pin circle over a chord of half-angle a = acos(4.5 / 5) = 25.8 deg.
  At rest the tip lies `rest_clearance_m` (0.3 mm) behind the chord, outside the circle,
  so pins pass a resting strip freely. A positive voltage bends the tip forward into the
  circle: it meets the pin ahead of it on its layer and pushes it along the chord until
  the pin leaves the chord's far end (released at +a); a negative voltage takes the tip
  back out behind the chord, its return.
- Why these: the step is 45 degrees whatever a is, since each push releases its pin at +a
  and leaves the other layer's next pin at a - 45 degrees in the next strip's chord; that
  needs 2a > 45 deg (else that pin is outside the next chord: the motor cannot turn) and
  2a < 90 deg (else a layer's next pin is already in the chord as its strip returns). The
  5 mm circle suits the 35 mm strip: a push is about 2h + 0.3 = 4.7 mm of tip travel
  (h = R sin a), which the strip makes at 3 V in a few seconds (the note).
- The contact acts at the tip (the pins reach at most R - x0 = 0.5 mm along the strip):
  the strip held at the pin's lateral place pushes with the beam model's force at that
  imposed tip displacement (Beam.tip_force_at), along the path; its torque on the shaft
  is that force times the pin's distance R cos(psi) along the strip's axis. A pin that
  comes up behind a tip still in the chord (a strip that has not returned) is pushed
  into it: the strip resists with the same machinery, and that is counted as a clash.
- The shaft: inertia `shaft_inertia_kg_m2`, the chapter's Coulomb friction (0.27 gf to
  start it, 0.21 gf to keep it turning) acting at `friction_radius_m`, and viscous
  damping. Where the chapter measured its forces it does not say; we take the shaft's
  surface, 1 mm (a 2 mm axle): our model's 35 x 10 x 0.2 mm strip pushes at most 0.1 to
  0.16 gf after 5 to 10 s at 3 V, so the forces cannot act at the pins, 5 mm out, or the
  chapter's strip could not have turned the motor; at 1 mm it does, with 8 s pulses.
- The strips: the cantilever rig's settings (ipmc_sim/rig.py) with two defaults of their
  own (STEPPER_RIG_SETTINGS): the chapter rig's material file, whose strip the joint and
  the IFT rig use (Table 2.2's own file bends it 2.5 times slower: with it the 35 mm strip
  turns this motor at 3 V only with 20 s steps, 8 to 16 s falling short: the design
  study with that file says so), and the laser 20 mm from
  the clamp, where it still sees a strip bent 12 mm (at 28 mm the bent strip falls short
  of the spot and the reading is NaN).
- Strips: the first pair at 0 degrees (strip 0 on layer 0, strip 1 on layer 1), the second
  pair at `pair_angle_rad` (135 degrees; strips 2 and 3), a multiple of 45 degrees so that
  it finds its pins where the first pair would. Two strips of one layer whose tips come
  within a strip's width of each other round the shaft collide: counted
  (Shaft.collisions), not modelled as a contact; a program that collides is refused by
  the sequencer's dry run. With 8 s pulses a tip swings some 59 degrees forward and 30 to
  57 back, so pairs 45 or 90 degrees apart collide and 135 or 180 do not (the chapter:
  90 degrees or more; it chose 135).

Every strip is the cantilever rig's strip (ipmc_sim/rig.py, the same settings for all,
each with its own laser as the chapter's two LG10A65PU), quasi-static and one-way coupled
as in the joint (devices/rotary_joint.py). Within a sample each strip's moment is held at
the sample's end and the shaft integrated in sub-steps, each contact force linear in the
pin's place through the strip's secant stiffness from one exact beam solve per sample.
"""
import copy
from dataclasses import replace
import math
from typing import Sequence, Tuple

import numpy as np

from ipmc_common.errors import ConfigError
from ipmc_common.settings import Setting, check_settings

from ..model.augmented import simulate_augmented
from ..model.errors import ConvergenceError
from ..rig import RIG_SETTINGS, rig_from_settings
from . import shaft_kernel
from .device import DeviceSample, checked_voltages
from .stepper_layout import LAYER_OFFSET_RAD, PIN_SPACING_RAD, STEP_RAD, Strip, strips_of

GRAM_FORCE_N = 9.80665e-3

STEPPER_SETTINGS = {
    'actuator_count': Setting(2, 'IPMC strips: 2 (one per pin layer, with a pause) or 4 '
                              '(two pairs, continuous) [1]', 2, 4),
    'pin_radius_m': Setting(5e-3, 'radius of the circle the pins stand on [m]', 1e-4, 0.1),
    'tip_path_radius_m': Setting(4.5e-3, "distance from the shaft's axis to the straight "
                                 "path a strip's tip bends along; below pin_radius_m [m]",
                                 1e-5, 0.1),
    'rest_clearance_m': Setting(3e-4, 'how far behind the pin circle a tip rests at 0 V, '
                                'along its path [m]', 1e-6, 0.05),
    'pair_angle_rad': Setting(math.radians(135.0), 'four strips: angle from the first pair '
                              'to the second round the shaft, a multiple of 45 degrees (the '
                              'chapter: 135 degrees) [rad]', 0.0, 2 * math.pi),
    'shaft_inertia_kg_m2': Setting(1.3e-8, "the shaft's and pins' moment of inertia (1 g "
                                   'within 5 mm: 1.3e-8) [kg m^2]', 1e-12, 1e-3),
    'friction_radius_m': Setting(1e-3, 'radius at which the friction forces act (the '
                                 "surface of a 2 mm axle) [m]", 1e-5, 0.1),
    'friction_static_n': Setting(0.27 * GRAM_FORCE_N, 'Coulomb friction to start the '
                                 'shaft turning, as a force at friction_radius_m (the '
                                 'chapter: 0.27 gf) [N]', 0.0, 1.0),
    'friction_dynamic_n': Setting(0.21 * GRAM_FORCE_N, 'Coulomb friction while it turns, '
                                  'at friction_radius_m (the chapter: 0.21 gf); at most '
                                  'the static [N]', 0.0, 1.0),
    'shaft_damping_n_m_s': Setting(1e-7, "viscous damping of the shaft's bearing, torque "
                                   'per angular velocity [N m s]', 0.0, 1.0),
    'shaft_substep_s': Setting(1e-3, "the shaft's integration step within a sample [s]",
                               1e-5, 0.1),
}


# Every strip's settings: the rig's, two defaults changed (why: the module's docstring).
STEPPER_RIG_SETTINGS = {
    **RIG_SETTINGS,
    'parameters_file': replace(RIG_SETTINGS['parameters_file'],
                               default='config/materials/nafion_pt_chapter_rig.yaml'),
    'laser_position_m': replace(RIG_SETTINGS['laser_position_m'], default=0.020),
}


class StepperLayoutError(ConfigError):
    """A stepper layout that cannot turn: the field, the accepted range and why."""


class Shaft:
    """The shaft and the strips' contacts with its pins: angle [rad] (positive: the way
    the strips push) and rate [rad/s]."""

    def __init__(self, strips: Sequence[Strip], pin_radius_m: float,
                 tip_path_radius_m: float, rest_clearance_m: float, inertia_kg_m2: float,
                 friction_radius_m: float, friction_static_n: float,
                 friction_dynamic_n: float, damping_n_m_s: float, substep_s: float,
                 strip_thickness_m: float):
        """Every number as STEPPER_SETTINGS describes it (shaft_from_settings builds one
        from them); strip_thickness_m: the strips' [m], their width round the shaft."""
        self.strips = tuple(strips)
        self.radius_m, self.path_m = float(pin_radius_m), float(tip_path_radius_m)
        self.half_chord_m = math.sqrt(self.radius_m ** 2 - self.path_m ** 2)       # h
        self.half_angle_rad = math.acos(self.path_m / self.radius_m)               # a
        # The tip's place along its path is its lateral deflection less this (at rest:
        # behind the chord's entry, -h, by the clearance).
        self.rest_offset_m = self.half_chord_m + float(rest_clearance_m)
        # At angle 0 the first pin of layer 0 is where a push leaves the next one: a - 45
        # deg into strip 0's chord (as if the other layer had just stepped).
        self.start_rad = self.half_angle_rad - STEP_RAD
        self.inertia_kg_m2 = float(inertia_kg_m2)
        self.static_nm = float(friction_static_n) * float(friction_radius_m)
        self.dynamic_nm = float(friction_dynamic_n) * float(friction_radius_m)
        self.damping_n_m_s, self.substep_s = float(damping_n_m_s), float(substep_s)
        pairs = [(j, k) for j in range(len(self.strips)) for k in range(j + 1, len(self.strips))
                 if self.strips[j].layer == self.strips[k].layer]
        self._pairs = np.array(pairs, dtype=np.int64).reshape(-1, 2)
        # A strip's width round the shaft: its thickness where its tip runs.
        self._layout = np.array([self.rest_offset_m, self.path_m,
                                 float(strip_thickness_m) / self.path_m])
        # The kernel's arrays (devices/shaft_kernel.py).
        self._strip_angles = np.array([s.angle_rad for s in self.strips])
        self._strip_layers = np.array([s.layer for s in self.strips], dtype=np.int64)
        self._geometry = np.array([self.radius_m, self.half_angle_rad, self.half_chord_m,
                                   self.start_rad, LAYER_OFFSET_RAD, PIN_SPACING_RAD])
        self._friction = np.array([self.inertia_kg_m2, self.static_nm, self.dynamic_nm,
                                   self.damping_n_m_s])
        self.reset()

    def reset(self):
        self.angle_rad, self.rate_rad_s = 0.0, 0.0
        self.clashes = 0                      # samples in which a pin pushed into a strip
        self.collisions = 0                   # samples in which two strips' tips touched
        self._sides = np.zeros((len(self.strips), 4), dtype=np.int64)

    def advance(self, moments_nm: Sequence[float], beam, duration_s: float):
        """Over duration_s [s] (0: only read) with each strip's moment [N m] (the strips'
        beam, alike for all, gives their shape and force): (each tip's push on the pins at
        the end [N], along its path; negative: a pin is pushing into it; the shaft angle
        [rad])."""
        steps = max(1, math.ceil(duration_s / self.substep_s - 1e-9)) if duration_s > 0 else 0
        nodes, numbers = beam.kernel_numbers()
        self.angle_rad, self.rate_rad_s, pushes, clashed, collided, ok = shaft_kernel.sample(
            self.angle_rad, self.rate_rad_s, np.asarray(moments_nm, dtype=float), nodes,
            numbers, self._layout, self._strip_angles, self._strip_layers, self._sides,
            self._pairs, self._geometry, self._friction, steps,
            duration_s / steps if steps else 0.0)
        if not ok:
            raise ConvergenceError('the force of a strip held at a pin did not converge')
        self.clashes += bool(clashed)
        self.collisions += bool(collided)
        return [float(p) for p in pushes], self.angle_rad

    def run(self, moments_nm: np.ndarray, beam, sample_period_s: float) -> np.ndarray:
        """From rest, every sample at once: moments_nm[k, j] is strip j's over sample k:
        the angles [rad] at samples 0..n; the clash and collision counts are set."""
        self.reset()
        steps = max(1, math.ceil(sample_period_s / self.substep_s - 1e-9))
        nodes, numbers = beam.kernel_numbers()
        angles, self.clashes, self.collisions, ok = shaft_kernel.run(
            np.ascontiguousarray(moments_nm, dtype=float), nodes, numbers, self._layout,
            self._strip_angles, self._strip_layers, self._pairs, self._geometry,
            self._friction, steps, sample_period_s / steps)
        if not ok:
            raise ConvergenceError('the force of a strip held at a pin did not converge')
        self.angle_rad = float(angles[-1])
        return angles


class StepperMotor:
    """The motor as a Device (devices/device.py): its strips in actuator order (strip j
    on layer j % 2; the second pair, if any, at the pair angle) and the shaft."""

    def __init__(self, strips, shaft: Shaft):
        self._strips, self.shaft = tuple(strips), shaft
        self.actuator_count = len(self._strips)
        self.sample_period_s = self._strips[0].sample_period_s
        self.reset()

    @property
    def sequence(self) -> int:
        return self._strips[0].sequence

    @property
    def driver_limit_v(self) -> float:
        """The strips' driver's output limit [V] (one driver for all, its channels)."""
        return self._strips[0].driver_limit_v

    @property
    def sample(self) -> DeviceSample:
        return self._sample

    def reset(self):
        for strip in self._strips:
            strip.reset()
        self.shaft.reset()
        self._sample = self._read([(s.at_rest(), None) for s in self._strips], at_rest=True)

    def advance(self, voltages_v) -> DeviceSample:
        voltages = checked_voltages(voltages_v, self.actuator_count)
        self._sample = self._read([s.hold(v) for s, v in zip(self._strips, voltages)])
        return self._sample

    def return_time_s(self, voltage_v: float, push_s: float, limit_s: float) -> float:
        """How long one of these strips, bent free by +voltage_v [V] for push_s [s], takes
        under -voltage_v to bring its tip back behind the pins' path [s] (inf if not
        within limit_s). The chapter names it as the step time's lower limit (section
        2.3.4); here it limits long steps instead (ipmc_control/stepper_run.py)."""
        strip = copy.deepcopy(self._strips[0])
        strip.reset()
        period = self.sample_period_s
        for _ in range(round(push_s / period)):
            strip.hold(voltage_v)
        for k in range(1, round(limit_s / period) + 1):
            held, _ = strip.hold(-voltage_v)
            tip = strip.plant.beam.free_tip_at(strip.strip_moment(held))[1]
            if tip - self.shaft.rest_offset_m <= -self.shaft.half_chord_m:
                return k * period
        return math.inf

    def simulate(self, voltages_v: np.ndarray) -> np.ndarray:
        """A whole run from rest at once, without the strips' readings (the design study):
        voltages_v[k, j] held on strip j over sample k; the shaft's angles [rad] at samples
        0..n, its clash and collision counts set. The same numbers as advance() sample by
        sample: each strip's moments by the batch model (model/augmented.py), the shaft by
        the same compiled sample."""
        voltages_v = np.asarray(voltages_v, dtype=float)
        if voltages_v.ndim != 2 or voltages_v.shape[1] != self.actuator_count:
            raise ConfigError(f"'voltages' must be samples x {self.actuator_count} [V], got "
                              f'shape {voltages_v.shape}')
        strip = self._strips[0]
        moments = np.empty_like(voltages_v)
        for j in range(self.actuator_count):
            # The batch model's moment k is at t_k, before command k: the device reads its
            # sample k at t_k+1, after it (one more command gives the last).
            result = simulate_augmented(strip.plant, np.append(voltages_v[:, j], 0.0),
                                        self.sample_period_s, strip.augmentations)
            moments[:, j] = result.moment_nm[1:]
        return self.shaft.run(moments, strip.plant.beam, self.sample_period_s)

    def push_torque_nm(self, voltage_v: float, push_s: float) -> float:
        """The torque [N m] one of these strips, pushed from rest at +voltage_v [V] for
        push_s [s], puts on its first pin, held where that pin waits (quasi-static): over
        the shaft's static friction torque, the design's torque margin."""
        strip, shaft = self._strips[0], self.shaft
        samples = max(1, round(push_s / self.sample_period_s))
        moment = simulate_augmented(strip.plant, np.full(samples + 1, float(voltage_v)),
                                    self.sample_period_s, strip.augmentations).moment_nm[-1]
        psi = shaft.start_rad                       # the first pin of layer 0, at angle 0
        place = shaft.radius_m * math.sin(psi) + shaft.rest_offset_m
        force = strip.plant.beam.tip_force_at(float(moment), place)
        return force * shaft.radius_m * math.cos(psi)

    def _read(self, held, at_rest=False) -> DeviceSample:
        moments = [s.strip_moment(h) for s, (h, _) in zip(self._strips, held)]
        pushes, angle = self.shaft.advance(moments, self._strips[0].plant.beam,
                                           0.0 if at_rest else self.sample_period_s)
        readings = tuple(s.strip_reading(h, m, p, at_rest, out) for s, (h, out), m, p
                         in zip(self._strips, held, moments, pushes))
        return DeviceSample(self.sequence, self.sequence * self.sample_period_s, readings,
                            angle)


# A tip carried across by more than this share of its strip's free length is bent past a
# quarter circle (y = L (1 - cos a) / a = 0.64 L at a = 90 deg): beyond it the strip
# curls, and its push turns from across to along the path.
REACH_SHARE = 0.64


def checked_layout(own: dict, free_length_m: float = None) -> Tuple[Strip, ...]:
    """The strips of a checked STEPPER_SETTINGS mapping, or a StepperLayoutError naming the
    field, the accepted range and why the layout cannot turn; free_length_m (the strips'
    L_B [m], if known) must let a tip reach across the pins' path."""
    count, radius, path = own['actuator_count'], own['pin_radius_m'], own['tip_path_radius_m']
    if count not in (2, 4):
        raise StepperLayoutError(f"'actuator_count' must be 2 or 4 (one strip per pin layer, "
                                 f'or two pairs), got {count}')
    low, high = radius * math.cos(math.radians(45.0)), radius * math.cos(math.radians(22.5))
    if not low < path < high:
        chord = (f'spans {2 * math.degrees(math.acos(path / radius)):.1f} deg of the pin '
                 'circle' if path < radius else 'misses the pin circle')
        raise StepperLayoutError(
            f"'tip_path_radius_m' must be in ({low * 1e3:.3f}, {high * 1e3:.3f}) mm for "
            f"'pin_radius_m' {radius * 1e3:g} mm, got {path * 1e3:g} mm: the tip's path "
            f'{chord}; it must span more than 45 deg, or after a step the other layer\'s '
            'next pin lies outside the next strip\'s path (the motor cannot turn), and less '
            "than 90 deg, or a layer's next pin is in the path while its strip returns")
    if own['friction_dynamic_n'] > own['friction_static_n']:
        raise StepperLayoutError(f"'friction_dynamic_n' ({own['friction_dynamic_n']:g} N) "
                                 f"must be at most 'friction_static_n' "
                                 f"({own['friction_static_n']:g} N)")
    strips = strips_of(count, own['pair_angle_rad'])
    reach = math.sqrt(radius ** 2 - path ** 2) * 2 + own['rest_clearance_m']
    if free_length_m is not None and reach > REACH_SHARE * free_length_m:
        raise StepperLayoutError(
            f"the strips' free length {free_length_m * 1e3:g} mm is too short for the pins: "
            f'its tip must bend {reach * 1e3:.2f} mm across to carry a pin through its path '
            f'(from {own["rest_clearance_m"] * 1e3:g} mm behind the pin circle to the far '
            f'end), more than {REACH_SHARE:g} of its length, a quarter circle\'s reach; '
            f"use a free length over {reach / REACH_SHARE * 1e3:.1f} mm or a smaller "
            "'pin_radius_m'")
    if count == 4:
        pair = own['pair_angle_rad']
        steps = pair / STEP_RAD
        if abs(steps - round(steps)) > 1e-6:
            raise StepperLayoutError(
                f"'pair_angle_rad' must be a multiple of 45 deg (pi/4 rad), got "
                f'{math.degrees(pair):.4g} deg: the second pair must find its pins where '
                'the first pair would, or it waits and the motor pauses')
        if round(steps) % 8 == 0:
            raise StepperLayoutError(
                f"'pair_angle_rad' {math.degrees(pair):.4g} deg puts the second pair on the "
                'first: use 45 to 315 deg (the chapter: 135)')
    return strips


def shaft_from_settings(settings: dict, strip_thickness_m: float,
                        free_length_m: float = None) -> Shaft:
    """The shaft and its strips' layout from STEPPER_SETTINGS' keys (missing ones take the
    defaults; the layout checked, checked_layout, for strips of free_length_m if given)."""
    own = check_settings(STEPPER_SETTINGS, settings, 'stepper_motor')
    return Shaft(checked_layout(own, free_length_m), own['pin_radius_m'],
                 own['tip_path_radius_m'],
                 own['rest_clearance_m'], own['shaft_inertia_kg_m2'],
                 own['friction_radius_m'], own['friction_static_n'],
                 own['friction_dynamic_n'], own['shaft_damping_n_m_s'],
                 own['shaft_substep_s'], strip_thickness_m)


def stepper_motor_from_settings(settings: dict) -> StepperMotor:
    """The motor: STEPPER_SETTINGS' keys for the layout and the shaft,
    STEPPER_RIG_SETTINGS' for every strip (the same strip, each laser with its own noise
    stream: seed + j)."""
    strip = dict(settings)
    own = {k: strip.pop(k) for k in list(strip) if k in STEPPER_SETTINGS}
    strip = check_settings(STEPPER_RIG_SETTINGS, strip, 'stepper_motor strip')
    shaft = shaft_from_settings(own, strip['thickness_m'],
                                strip['length_total_m'] - strip['length_clamped_m'])
    rigs = [rig_from_settings({**strip, 'seed': (strip['seed'] + j) % 2 ** 31})
            for j in range(len(shaft.strips))]
    return StepperMotor(rigs, shaft)
