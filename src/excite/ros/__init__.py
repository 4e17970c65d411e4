"""ROS in and out: ``sensor_msgs/JointState`` logs read from ROS 1 and ROS 2 bags (sqlite3
or mcap, with the pure-Python ``rosbags`` library of the extra ``excite[ros]``), and
``trajectory_msgs/JointTrajectory`` goals a ``joint_trajectory_controller`` plays. Below
the identification (``Measurements.from_bag``) and the motion
(``Trajectory.to_joint_trajectory``), which call it; it knows joints by name only."""

from .bag import BagInfo, JointStates, bag_info, read_joint_states
from .goal import joint_trajectory_goal, write_goal

__all__ = [
    "BagInfo",
    "JointStates",
    "bag_info",
    "joint_trajectory_goal",
    "read_joint_states",
    "write_goal",
]
