"""The ActuatorState and DeviceState messages, built in one place for the plant simulator
and the driver: consumers must not be able to tell the two apart. A quantity the actuator
does not measure goes out as NaN (the interface's "not measured"), never as 0."""
import math

from ipmc_interfaces.msg import ActuatorState, DeviceState

NOT_MEASURED = math.nan


def actuator_state(stamp, frame_id: str, sequence: int, applied_voltage_v: float,
                   current_a: float, displacement_m: float, tip_angle_rad: float = NOT_MEASURED,
                   force_n: float = NOT_MEASURED,
                   joint_angle_rad: float = NOT_MEASURED) -> ActuatorState:
    msg = ActuatorState()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.sequence = sequence
    msg.applied_voltage = float(applied_voltage_v)
    msg.current = float(current_a)
    msg.displacement = float(displacement_m)
    msg.tip_angle = float(tip_angle_rad)
    msg.force = float(force_n)
    msg.joint_angle = float(joint_angle_rad)
    return msg


def device_state(stamp, frame_id: str, sequence: int, applied_voltage_v, current_a,
                 displacement_m, tip_angle_rad, force_n, angle_rad: float) -> DeviceState:
    """A device of several strips at one sample: per-strip sequences in actuator order (NaN
    where not measured), then the mechanism's angle [rad]."""
    msg = DeviceState()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.sequence = sequence
    msg.applied_voltage = [float(v) for v in applied_voltage_v]
    msg.current = [float(v) for v in current_a]
    msg.displacement = [float(v) for v in displacement_m]
    msg.tip_angle = [float(v) for v in tip_angle_rad]
    msg.force = [float(v) for v in force_n]
    msg.angle = float(angle_rad)
    return msg


class RunFilter:
    """Commands of this run only. With a run_id (rig.sh gives the controller and the
    actuator the same one) a VoltageCommand of another run is dropped, and said once per
    foreign run: a second graph on the same ROS domain cannot drive this actuator."""

    def __init__(self, run_id: str, logger):
        self.run_id, self.logger, self.refused = run_id, logger, set()

    def accepts(self, command) -> bool:
        if not self.run_id or command.run_id == self.run_id:
            return True
        if command.run_id not in self.refused:
            self.refused.add(command.run_id)
            self.logger.error(f'ignoring voltage commands of run {command.run_id!r}: this '
                              f'actuator belongs to run {self.run_id!r}')
        return False
