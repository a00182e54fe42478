#!/usr/bin/env python3
"""Write BROAD's trial 07 excerpt (`../broad/07_undisturbed_fast_rotation_B_excerpt_std.csv`) as a
ROS 2 bag in MCAP, with Foxglove's own writer (PyPI `mcap` 1.6.0, `mcap-ros2-support` 0.6.0):
an independent implementation of MCAP and CDR, so hoverlab's reader is tested on a file it did not
write. SYNTHETIC as a bag (no ROS driver recorded it); the numbers are BROAD's real measurements.

Usage: make_bag.py IN_std.csv OUT.mcap [--odometry]

Topics (REP 103: body FLU, world ENU; BROAD's sensor frame is z-up and its reference
sensor-to-ENU, so the data are written as they are):
- /imu/data   sensor_msgs/msg/Imu, every sample (≈286 Hz), frame_id imu_link; orientation not
              provided (orientation_covariance[0] = -1, REP 145), or with --odometry filled with the
              optical reference (a driver that fills it).
- /imu/mag    sensor_msgs/msg/MagneticField (µT → T), every sample (not with --odometry).
- /mocap/pose geometry_msgs/msg/PoseStamped, every 3rd sample (≈95 Hz), frame_id map; or with
              --odometry /odom nav_msgs/msg/Odometry, every 3rd sample.
Header stamps are BROAD's t_s + 1.7e9 s (a wall-clock epoch, as ROS stamps are); the bag's
log_time is the stamp + 2 ms (the recorder's delay), so a reader must use the header stamps.
"""
import csv
import sys

from mcap_ros2.writer import Writer

SEP = "=" * 80 + "\n"
HEADER = "builtin_interfaces/Time stamp\nstring frame_id\n"
TIME = "int32 sec\nuint32 nanosec\n"
VEC3 = "float64 x\nfloat64 y\nfloat64 z\n"
QUAT = "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n"
POSE = "Point position\nQuaternion orientation\n"


def msgdef(body, deps):
    return body + "".join(f"{SEP}MSG: {name}\n{text}" for name, text in deps)


IMU = msgdef(
    "std_msgs/Header header\ngeometry_msgs/Quaternion orientation\nfloat64[9] orientation_covariance\n"
    "geometry_msgs/Vector3 angular_velocity\nfloat64[9] angular_velocity_covariance\n"
    "geometry_msgs/Vector3 linear_acceleration\nfloat64[9] linear_acceleration_covariance\n",
    [("std_msgs/Header", HEADER), ("builtin_interfaces/Time", TIME),
     ("geometry_msgs/Quaternion", QUAT), ("geometry_msgs/Vector3", VEC3)],
)
MAG = msgdef(
    "std_msgs/Header header\ngeometry_msgs/Vector3 magnetic_field\nfloat64[9] magnetic_field_covariance\n",
    [("std_msgs/Header", HEADER), ("builtin_interfaces/Time", TIME), ("geometry_msgs/Vector3", VEC3)],
)
POSE_STAMPED = msgdef(
    "std_msgs/Header header\ngeometry_msgs/Pose pose\n",
    [("std_msgs/Header", HEADER), ("builtin_interfaces/Time", TIME), ("geometry_msgs/Pose", POSE),
     ("geometry_msgs/Point", VEC3), ("geometry_msgs/Quaternion", QUAT)],
)
ODOMETRY = msgdef(
    "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\n"
    "geometry_msgs/TwistWithCovariance twist\n",
    [("std_msgs/Header", HEADER), ("builtin_interfaces/Time", TIME),
     ("geometry_msgs/PoseWithCovariance", "Pose pose\nfloat64[36] covariance\n"),
     ("geometry_msgs/Pose", POSE), ("geometry_msgs/Point", VEC3), ("geometry_msgs/Quaternion", QUAT),
     ("geometry_msgs/TwistWithCovariance", "Twist twist\nfloat64[36] covariance\n"),
     ("geometry_msgs/Twist", "Vector3 linear\nVector3 angular\n"), ("geometry_msgs/Vector3", VEC3)],
)
EPOCH_S = 1_700_000_000


def main():
    src, dst, *flags = sys.argv[1:]
    odometry = "--odometry" in flags
    rows = list(csv.DictReader(open(src)))
    if odometry:
        rows = rows[:1800]  # ≈6.3 s of the rest and the start of the movement
    with open(dst, "wb") as f:
        w = Writer(f)
        imu_s = w.register_msgdef("sensor_msgs/msg/Imu", IMU)
        mag_s = w.register_msgdef("sensor_msgs/msg/MagneticField", MAG)
        ref_s = w.register_msgdef(*(("nav_msgs/msg/Odometry", ODOMETRY) if odometry else
                                    ("geometry_msgs/msg/PoseStamped", POSE_STAMPED)))
        for k, r in enumerate(rows):
            v = {key: float(x) for key, x in r.items()}
            t_ns = int(round(v["t_s"] * 1e9)) + EPOCH_S * 1_000_000_000
            stamp = {"sec": t_ns // 1_000_000_000, "nanosec": t_ns % 1_000_000_000}
            log_ns = t_ns + 2_000_000
            q = {"x": v["quat_x"], "y": v["quat_y"], "z": v["quat_z"], "w": v["quat_w"]}
            zeros = [0.0] * 9
            imu = {
                "header": {"stamp": stamp, "frame_id": "imu_link"},
                "orientation": q if odometry else {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
                "orientation_covariance": [1e-4, 0, 0, 0, 1e-4, 0, 0, 0, 1e-4] if odometry else [-1.0] + zeros[1:],
                "angular_velocity": {"x": v["gyr_x"], "y": v["gyr_y"], "z": v["gyr_z"]},
                "angular_velocity_covariance": zeros,
                "linear_acceleration": {"x": v["acc_x"], "y": v["acc_y"], "z": v["acc_z"]},
                "linear_acceleration_covariance": zeros,
            }
            w.write_message("/imu/data", imu_s, imu, log_time=log_ns, publish_time=t_ns)
            if not odometry:
                mag = {"header": {"stamp": stamp, "frame_id": "imu_link"},
                       "magnetic_field": {"x": v["mag_x"] * 1e-6, "y": v["mag_y"] * 1e-6, "z": v["mag_z"] * 1e-6},
                       "magnetic_field_covariance": zeros}
                w.write_message("/imu/mag", mag_s, mag, log_time=log_ns, publish_time=t_ns)
            if k % 3 == 0:
                pose = {"position": {"x": 0.0, "y": 0.0, "z": 0.0}, "orientation": q}
                if odometry:
                    msg = {"header": {"stamp": stamp, "frame_id": "odom"}, "child_frame_id": "imu_link",
                           "pose": {"pose": pose, "covariance": [0.0] * 36},
                           "twist": {"twist": {"linear": {"x": 0.0, "y": 0.0, "z": 0.0},
                                               "angular": {"x": 0.0, "y": 0.0, "z": 0.0}},
                                     "covariance": [0.0] * 36}}
                    w.write_message("/odom", ref_s, msg, log_time=log_ns, publish_time=t_ns)
                else:
                    msg = {"header": {"stamp": stamp, "frame_id": "map"}, "pose": pose}
                    w.write_message("/mocap/pose", ref_s, msg, log_time=log_ns, publish_time=t_ns)
        w.finish()
    print(f"wrote {dst}: {len(rows)} IMU samples")


if __name__ == "__main__":
    main()
