"""Small ROS helpers shared by the wec_twin nodes: QoS profiles, stamps, descriptors."""
from __future__ import annotations

import math

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

#: Outputs: reliable + volatile, so both reliable and best-effort subscribers match.
OUTPUT_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
#: Sensor input (wave elevation): best effort, deep queue so bursts are not lost in the executor.
SENSOR_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT,
                        durability=DurabilityPolicy.VOLATILE)
#: Latched configuration topic.
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: Commands (PTO damping): reliable.
COMMAND_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)


def stamp_from_seconds(msg_stamp, t_s: float) -> None:
    """Fill a builtin_interfaces/Time from seconds (>= 0), rounding to the nanosecond."""
    total_ns = int(round(t_s * 1e9))
    if total_ns < 0:
        total_ns = 0
    msg_stamp.sec, msg_stamp.nanosec = divmod(total_ns, 1_000_000_000)


def seconds_from_stamp(stamp) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def double_descriptor(text: str, low: float, high: float) -> ParameterDescriptor:
    return ParameterDescriptor(description=text, type=ParameterType.PARAMETER_DOUBLE,
                               floating_point_range=[FloatingPointRange(from_value=low, to_value=high)])


def integer_descriptor(text: str, low: int, high: int) -> ParameterDescriptor:
    return ParameterDescriptor(description=text, type=ParameterType.PARAMETER_INTEGER,
                               integer_range=[IntegerRange(from_value=low, to_value=high)])


def string_descriptor(text: str, choices=None) -> ParameterDescriptor:
    if choices:
        text = f"{text} (one of: {', '.join(choices)})"
    return ParameterDescriptor(description=text, type=ParameterType.PARAMETER_STRING)


def bool_descriptor(text: str) -> ParameterDescriptor:
    return ParameterDescriptor(description=text, type=ParameterType.PARAMETER_BOOL)


def finite(x: float) -> bool:
    return math.isfinite(x)
