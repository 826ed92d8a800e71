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
  does not turn this motor at 3 V, which the design study shows), and the laser 20 mm from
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
from dataclasses import dataclass, replace
import math
from typing import Sequence, Tuple

import numpy as np

from ipmc_common.errors import ConfigError
from ipmc_common.settings import Setting, check_settings

from ..rig import RIG_SETTINGS, rig_from_settings
from . import shaft_kernel
from .device import DeviceSample, checked_voltages

GRAM_FORCE_N = 9.80665e-3
LAYER_OFFSET_RAD = math.radians(45.0)   # the chapter: top pins 45 deg out of phase
PIN_SPACING_RAD = math.radians(90.0)    # the chapter: 90 deg apart on a layer
STEP_RAD = math.radians(45.0)           # one pulse, one step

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


@dataclass(frozen=True)
class Strip:
    """Where one strip sits: its angle round the shaft [rad] and its pin layer (0, 1)."""

    angle_rad: float
    layer: int


def strips_of(actuator_count: int, pair_angle_rad: float) -> Tuple[Strip, ...]:
    """The strips in actuator order: the first pair at 0, the second at pair_angle_rad."""
    first = (Strip(0.0, 0), Strip(0.0, 1))
    if actuator_count == 2:
        return first
    return first + (Strip(pair_angle_rad, 0), Strip(pair_angle_rad, 1))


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
        self._layer_pairs = [(j, k) for j in range(len(self.strips))
                             for k in range(j + 1, len(self.strips))
                             if self.strips[j].layer == self.strips[k].layer]
        self.strip_width_rad = float(strip_thickness_m) / self.path_m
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

    def advance(self, moments_nm: Sequence[float], beams, duration_s: float):
        """Over duration_s [s] (0: only read) with each strip's moment [N m] and its beam:
        (each tip's push on the pins at the end [N], along its path; negative: a pin is
        pushing into it; the shaft angle [rad])."""
        free = np.array([beam.free_tip_at(m)[1] - self.rest_offset_m
                         for m, beam in zip(moments_nm, beams)])
        # The pins each tip touches as the sample starts, and from them each strip's
        # stiffness: the secant from its free tip to that pin (exact there), else the
        # small-deflection 3 EI / L^3.
        _, _, touched = shaft_kernel.contacts(self.angle_rad, free, np.ones(free.size),
                                              self._strip_angles, self._strip_layers,
                                              self._sides, self._geometry)
        stiffness = np.array([
            3.0 * beam.flexural_rigidity / beam.length_m ** 3 if math.isnan(place) else
            beam.tip_force_at(m, place + self.rest_offset_m) / (free[j] - place)
            for j, (m, beam, place) in enumerate(zip(moments_nm, beams, touched))])
        steps = max(1, math.ceil(duration_s / self.substep_s - 1e-9)) if duration_s > 0 else 0
        self.angle_rad, self.rate_rad_s, pushes, clashed = shaft_kernel.advance(
            self.angle_rad, self.rate_rad_s, free, stiffness, self._strip_angles,
            self._strip_layers, self._sides, self._geometry, self._friction, steps,
            duration_s / steps if steps else 0.0)
        self.clashes += bool(clashed)
        # Where each tip is: held back at its pin by push / stiffness, else free.
        tips = free - pushes / stiffness
        self.collisions += self._strips_touch(tips)
        return [float(p) for p in pushes], self.angle_rad

    def _strips_touch(self, tips_m) -> bool:
        """Whether two strips of one layer touch: the angle between their tips round the
        shaft, either way, below a strip's own width there (its thickness at the tip's
        radius). Tips sweep a millimetre a second at most, so sampled every 0.1 s a
        crossing cannot pass unseen."""
        angles = [strip.angle_rad + math.atan2(c, self.path_m)
                  for strip, c in zip(self.strips, tips_m)]
        for j, k in self._layer_pairs:
            gap = (angles[k] - angles[j]) % (2 * math.pi)
            if min(gap, 2 * math.pi - gap) <= self.strip_width_rad:
                return True
        return False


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
        within limit_s): the shortest step time the chapter allows (section 2.3.4)."""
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

    def _read(self, held, at_rest=False) -> DeviceSample:
        moments = [s.strip_moment(h) for s, (h, _) in zip(self._strips, held)]
        pushes, angle = self.shaft.advance(moments, [s.plant.beam for s in self._strips],
                                           0.0 if at_rest else self.sample_period_s)
        readings = tuple(s.strip_reading(h, m, p, at_rest, out) for s, (h, out), m, p
                         in zip(self._strips, held, moments, pushes))
        return DeviceSample(self.sequence, self.sequence * self.sample_period_s, readings,
                            angle)


def checked_layout(own: dict) -> Tuple[Strip, ...]:
    """The strips of a checked STEPPER_SETTINGS mapping, or a StepperLayoutError naming the
    field, the accepted range and why the layout cannot turn."""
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


def shaft_from_settings(settings: dict, strip_thickness_m: float) -> Shaft:
    """The shaft and its strips' layout from STEPPER_SETTINGS' keys (missing ones take the
    defaults; the layout checked, checked_layout)."""
    own = check_settings(STEPPER_SETTINGS, settings, 'stepper_motor')
    return Shaft(checked_layout(own), own['pin_radius_m'], own['tip_path_radius_m'],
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
    shaft = shaft_from_settings(own, strip['thickness_m'])
    rigs = [rig_from_settings({**strip, 'seed': (strip['seed'] + j) % 2 ** 31})
            for j in range(len(shaft.strips))]
    return StepperMotor(rigs, shaft)
