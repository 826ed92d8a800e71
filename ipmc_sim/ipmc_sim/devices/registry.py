"""Which device a `device` setting names, its settings table and how it is built.

The plant node declares `device` first, then one parameter per entry of that device's
table (DEVICES[name].settings); the studies and the emulator check a plant_sim section the
same way (`device_from_settings`).
"""
from dataclasses import dataclass
from typing import Callable, Dict, Mapping

from ipmc_common.errors import ConfigError
from ipmc_common.settings import Setting

from ..rig import RIG_SETTINGS, device_part, rig_from_settings
from .device import Device
from .first_order import FIRST_ORDER_SETTINGS, SHARED_SETTINGS, first_order_rig_from_settings
from .rotary_joint import JOINT_SETTINGS, rotary_joint_from_settings
from .stepper_motor import STEPPER_RIG_SETTINGS, STEPPER_SETTINGS, stepper_motor_from_settings


@dataclass(frozen=True)
class DeviceKind:
    description: str
    settings: Mapping[str, Setting]            # its own table, every key with its unit
    build: Callable[[dict], Device]            # from a mapping of those keys


DEVICES: Dict[str, DeviceKind] = {
    'cantilever': DeviceKind('one cantilevered IPMC strip, its voltage driver and a laser',
                             RIG_SETTINGS, rig_from_settings),
    'first_order_delay': DeviceKind(
        'a first-order-plus-delay strip (the chapter case\'s yardstick, not an IPMC model)',
        {**FIRST_ORDER_SETTINGS, **{k: RIG_SETTINGS[k] for k in SHARED_SETTINGS}},
        first_order_rig_from_settings),
    'rotary_joint': DeviceKind(
        "the chapter's rotary joint: the strip's tip in the slot of a linkage on a pivot",
        {**RIG_SETTINGS, **JOINT_SETTINGS}, rotary_joint_from_settings),
    'stepper_motor': DeviceKind(
        "the chapter's stepper motor: 2 or 4 strips pushing the pins of a shaft round",
        {**STEPPER_RIG_SETTINGS, **STEPPER_SETTINGS}, stepper_motor_from_settings),
}
DEVICE_SETTING = Setting('cantilever', 'the simulated device: ' + '; '.join(
    f'{name}: {kind.description}' for name, kind in DEVICES.items()), choices=tuple(DEVICES))


def device_kind(name) -> DeviceKind:
    """The device called `name`, or a ConfigError listing those there are."""
    return DEVICES[DEVICE_SETTING.check('device', name)]


def device_from_settings(settings: Mapping) -> Device:
    """The device a plant_sim-like mapping names (`device`, default cantilever), built from
    the rest of it; a key that device does not take is refused with the ones it does."""
    settings = dict(settings)
    kind = device_kind(settings.pop('device', DEVICE_SETTING.default))
    unknown = sorted(set(settings) - set(kind.settings))
    if unknown:
        raise ConfigError(f"{', '.join(repr(k) for k in unknown)}: not a setting of this "
                          f"device; it takes {', '.join(sorted(kind.settings))}")
    return kind.build(settings)


def device_settings(name=DEVICE_SETTING.default) -> Dict[str, Setting]:
    """The plant node's table for the device called `name`: `device` itself, then that
    device's own settings."""
    return {'device': DEVICE_SETTING, **device_kind(name).settings}


def device_from_plant_section(section: Mapping) -> Device:
    """The device of a parameter file's plant_sim section (rig.device_part): what the
    device emulator runs."""
    return device_from_settings(device_part(section))
