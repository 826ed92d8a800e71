"""The robotic rotary joint of chapter section 2.4.1 (pure, no ROS): one IPMC strip whose tip
sits in a slot at the end of a rigid linkage on a pivot.

Geometry, as we model it (the chapter gives the linkage, not the layout): the linkage lies
along the strip's axis beyond its tip, its pivot `linkage_length_m` from the slot, so the
slot moves across the strip by L_k sin(phi) when the joint turns by phi. The slot is wider
than the strip by `slot_clearance_m` on each side (the chapter does not give it; 0.1 mm
each side of the 0.2 mm strip, a printed slot's usual play). Inside the play the tip is
free; at a wall it is held there and pushes with the beam model's force at that imposed
tip displacement (Beam.force_at_displacement, Fig. 2.11's machinery, for one sample:
Beam.tip_force_at). The strip itself is quasi-static and one-way coupled, as the chapter's
model is: the load changes its shape, not its current.

The linkage: 30.1 mm, 1.1 g, turning about its end (a thin rod, I = m L^2 / 3: its 20 mm
width lies along the pivot axis), Coulomb friction that the tip must overcome at the slot
(the chapter's blocking force, 0.084 gf: static and sliding alike, as it gives one value),
optional viscous damping, and end stops at +-40 degrees (inelastic: the linkage stops
there). Within a sample the strip's moment is held at the sample's end value and the
linkage is integrated in sub-steps (semi-implicit Euler), the tip force linear in the wall
position through the strip's secant stiffness from one exact beam solve per sample.
"""
import math

from ipmc_common.settings import Setting, check_settings

from ..rig import rig_from_settings

GRAM_FORCE_N = 9.80665e-3

JOINT_SETTINGS = {
    'linkage_length_m': Setting(0.0301, 'pivot to slot, along the linkage [m]', 1e-3, 0.5),
    'linkage_mass_kg': Setting(0.0011, 'mass of the linkage [kg]', 1e-6, 1.0),
    'slot_clearance_m': Setting(1e-4, 'play of the tip in the slot, each side [m]', 0.0, 0.01),
    'joint_friction_n': Setting(0.084 * GRAM_FORCE_N, 'Coulomb friction of the joint, as '
                                'the force at the slot that starts it moving (the chapter: '
                                '0.084 gf) [N]', 0.0, 1.0),
    'joint_damping_n_m_s': Setting(0.0, 'viscous damping of the joint, torque per angular '
                                   'velocity [N m s]', 0.0, 1.0),
    'joint_limit_rad': Setting(math.radians(40.0), 'end stops at +-this angle (the '
                               'chapter: 40 degrees) [rad]', 1e-3, math.pi / 2),
    'joint_substep_s': Setting(1e-3, "the linkage's integration step within a sample [s]",
                               1e-5, 0.1),
}


class Linkage:
    """The joint's mechanism (devices/device.py's Mechanism): angle phi [rad] and rate
    omega [rad/s]."""

    def __init__(self, length_m=0.0301, mass_kg=0.0011, clearance_m=1e-4,
                 friction_n=0.084 * GRAM_FORCE_N, damping_n_m_s=0.0,
                 limit_rad=math.radians(40.0), substep_s=1e-3):
        self.length_m, self.clearance_m = float(length_m), float(clearance_m)
        self.inertia_kg_m2 = float(mass_kg) * self.length_m ** 2 / 3.0
        self.friction_nm = float(friction_n) * self.length_m          # [N m]
        self.damping_n_m_s = float(damping_n_m_s)
        self.limit_rad, self.substep_s = float(limit_rad), float(substep_s)
        self.reset()

    def reset(self):
        self.angle_rad, self.rate_rad_s = 0.0, 0.0

    def _wall(self, tip_free_m: float):
        """The y [m] of the slot wall the free tip is beyond, or None in the play."""
        centre = self.length_m * math.sin(self.angle_rad)
        if tip_free_m > centre + self.clearance_m:
            return centre + self.clearance_m
        if tip_free_m < centre - self.clearance_m:
            return centre - self.clearance_m
        return None

    def advance(self, moment_nm: float, beam, duration_s: float):
        tip_free = beam.free_tip_at(moment_nm)[1]
        # The strip's stiffness against a wall: the secant from its free tip (no force) to
        # the wall it is at now, exact there; the small-deflection 3 EI / L^3 in the play.
        stiffness = 3.0 * beam.flexural_rigidity / beam.length_m ** 3
        wall = self._wall(tip_free)
        if wall is not None:
            stiffness = beam.tip_force_at(moment_nm, wall) / (tip_free - wall)
        steps = max(1, math.ceil(duration_s / self.substep_s - 1e-9)) if duration_s > 0 else 0
        dt = duration_s / steps if steps else 0.0
        for _ in range(steps):
            self._substep(tip_free, stiffness, dt)
        wall = self._wall(tip_free)
        return (0.0 if wall is None else stiffness * (tip_free - wall)), self.angle_rad

    def _substep(self, tip_free: float, stiffness: float, dt: float):
        wall = self._wall(tip_free)
        push = 0.0 if wall is None else stiffness * (tip_free - wall)
        drive = push * self.length_m * math.cos(self.angle_rad)      # [N m]
        omega = self.rate_rad_s
        if omega == 0.0 and abs(drive) <= self.friction_nm:
            return                                                     # sticks
        direction = math.copysign(1.0, omega if omega != 0.0 else drive)
        torque = drive - self.friction_nm * direction - self.damping_n_m_s * omega
        omega_next = omega + dt * torque / self.inertia_kg_m2
        if omega != 0.0 and omega_next * omega < 0.0:
            omega_next = 0.0                          # friction stops it; it cannot reverse it
        angle = self.angle_rad + dt * omega_next
        if abs(angle) >= self.limit_rad:
            angle = math.copysign(self.limit_rad, angle)
            omega_next = 0.0                          # on the end stop
        self.angle_rad, self.rate_rad_s = angle, omega_next


def rotary_joint_from_settings(settings: dict):
    """The joint: the cantilever rig of RIG_SETTINGS' keys driving a Linkage of
    JOINT_SETTINGS' keys (each checked against its table)."""
    settings = dict(settings)
    own = check_settings(JOINT_SETTINGS, {k: settings.pop(k) for k in list(settings)
                                          if k in JOINT_SETTINGS}, 'rotary_joint')
    linkage = Linkage(own['linkage_length_m'], own['linkage_mass_kg'],
                      own['slot_clearance_m'], own['joint_friction_n'],
                      own['joint_damping_n_m_s'], own['joint_limit_rad'],
                      own['joint_substep_s'])
    return rig_from_settings(settings, mechanism=linkage)
