#!/usr/bin/env python3
"""Write BROAD's trial 07 excerpt (`../broad/07_undisturbed_fast_rotation_B_excerpt_std.csv`) as an
ArduPilot DataFlash `.bin` log with pymavlink's own DataFlash code (PyPI `pymavlink` 2.4.50:
`DFReader.DFFormat`, `make_format_msgbuf`, `make_msgbuf`, the writer of its
`tools/extract_batch_imu.py`): an independent implementation of the format, so hoverlab's reader is
tested on a file it did not write. SYNTHETIC as a log (no autopilot wrote it); the numbers are
BROAD's real measurements, converted here to ArduPilot's frames (body FRD, world NED):
v_B = (x, -y, -z) for BROAD's z-up sensor frame, q_NB = q_NE * q_ES * q_SB with
q_NE = (0, 1/sqrt2, 1/sqrt2, 0) and q_SB = (0, 1, 0, 0) (written out below with numpy, apart from
hoverlab's Rust).

Usage: make_bin.py IN_std.csv OUT.bin

Messages, with ArduPilot's names, format characters and labels (AP_InertialSensor, AP_Compass,
AP_AHRS and AP_NavEKF3 log structures):
- IMU  QBffffffIIfBBHH TimeUS,I,GyrX..GyrZ (rad/s),AccX..AccZ (m/s^2),...: every sample (~286 Hz)
- MAG  QBhhhhhhhhhBI   TimeUS,I,MagX..MagZ (mGauss, BROAD's uT x 10),...: every 3rd sample
- ATT  QccccCCCCB      TimeUS,DesRoll,Roll,DesPitch,Pitch,DesYaw,Yaw (centidegrees, 'c'/'C'),...:
                       every 29th sample (~10 Hz, as ArduPilot logs it), the optical reference
- XKQ  QBffff          TimeUS,C,Q1..Q4 (w, x, y, z): every 12th sample (~24 Hz), the same reference
TimeUS is BROAD's t_s in microseconds (it starts at 18.0005 s).
"""
import csv
import math
import sys

import numpy as np
from pymavlink import DFReader


def qmul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
                     w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                     w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


Q_NE = np.array([0.0, math.sqrt(0.5), math.sqrt(0.5), 0.0])
Q_SB = np.array([0.0, 1.0, 0.0, 0.0])


def euler_zyx_deg(q):
    w, x, y, z = q
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return [math.degrees(a) for a in (roll, pitch, yaw)]


class DFLogger:
    """pymavlink's DataFlash writer, as in its tools/extract_batch_imu.py."""

    def __init__(self, filename):
        self.outf = open(filename, "wb")
        self.outf.write(bytes([0]))
        self.outf.flush()
        self.mlog = DFReader.DFReader_binary(filename)
        self.outf.seek(0)
        self.formats = {}

    def write(self, name, fmt, fields, *args):
        if name not in self.formats:
            self.formats[name] = self.mlog.add_format(DFReader.DFFormat(0, name, 0, fmt, fields))
            self.outf.write(self.mlog.make_format_msgbuf(self.formats[name]))
        self.outf.write(self.mlog.make_msgbuf(self.formats[name], args))


def main():
    src, dst = sys.argv[1:]
    rows = list(csv.DictReader(open(src)))
    log = DFLogger(dst)
    for k, r in enumerate(rows):
        v = {key: float(x) for key, x in r.items()}
        t_us = int(round(v["t_s"] * 1e6))
        flip = lambda x, y, z: (x, -y, -z)
        gyr = flip(v["gyr_x"], v["gyr_y"], v["gyr_z"])
        acc = flip(v["acc_x"], v["acc_y"], v["acc_z"])
        log.write("IMU", "QBffffffIIfBBHH", "TimeUS,I,GyrX,GyrY,GyrZ,AccX,AccY,AccZ,EG,EA,T,GH,AH,GHz,AHz",
                  t_us, 0, *gyr, *acc, 0, 0, 25.0, 1, 1, 286, 286)
        if k % 3 == 0:
            mag = [int(round(10.0 * m)) for m in flip(v["mag_x"], v["mag_y"], v["mag_z"])]
            log.write("MAG", "QBhhhhhhhhhBI", "TimeUS,I,MagX,MagY,MagZ,OfsX,OfsY,OfsZ,MOX,MOY,MOZ,Health,S",
                      t_us, 0, *mag, 0, 0, 0, 0, 0, 0, 1, t_us // 1000)
        q_es = np.array([v["quat_w"], v["quat_x"], v["quat_y"], v["quat_z"]])
        q_nb = qmul(qmul(Q_NE, q_es), Q_SB)
        q_nb /= np.linalg.norm(q_nb)
        if q_nb[0] < 0:
            q_nb = -q_nb
        if k % 29 == 0:
            roll, pitch, yaw = euler_zyx_deg(q_nb)
            cd = lambda a: int(round(a * 100))
            log.write("ATT", "QccccCCCCB", "TimeUS,DesRoll,Roll,DesPitch,Pitch,DesYaw,Yaw,ErrRP,ErrYaw,AEKF",
                      t_us, cd(roll), cd(roll), cd(pitch), cd(pitch), cd(yaw % 360), cd(yaw % 360), 0, 0, 3)
        if k % 12 == 0:
            log.write("XKQ", "QBffff", "TimeUS,C,Q1,Q2,Q3,Q4", t_us, 0, *q_nb)
    log.outf.close()
    print(f"wrote {dst}: {len(rows)} IMU samples")


if __name__ == "__main__":
    main()
