"""Where the stepper motor's strips and pins sit (pure, light: the sequencer's program
needs the layout, not the motor's model). The geometry's reasons: stepper_motor.py."""
from dataclasses import dataclass
import math
from typing import Tuple

LAYER_OFFSET_RAD = math.radians(45.0)   # the chapter: top pins 45 deg out of phase
PIN_SPACING_RAD = math.radians(90.0)    # the chapter: 90 deg apart on a layer
STEP_RAD = math.radians(45.0)           # one pulse, one step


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
