"""The ActuatorState message, built in one place for the plant simulator and the driver:
consumers must not be able to tell the two apart."""
from ipmc_interfaces.msg import ActuatorState


def actuator_state(stamp, frame_id: str, sequence: int, applied_voltage_v: float,
                   current_a: float, displacement_m: float, tip_angle_rad: float,
                   force_n: float) -> ActuatorState:
    msg = ActuatorState()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.sequence = sequence
    msg.applied_voltage = float(applied_voltage_v)
    msg.current = float(current_a)
    msg.displacement = float(displacement_m)
    msg.tip_angle = float(tip_angle_rad)
    msg.force = float(force_n)
    return msg
