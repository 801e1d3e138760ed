"""KITTI tracking / detection text files, read and written as structs of arrays.

One file per sequence, ``NNNN.txt``, one box a line, space separated. Two layouts are read:

  tracking   ``frame track_id type truncated occluded alpha x1 y1 x2 y2 h w l x y z rotation_y
             [score]``
             (17 columns for labels, 18 with a score; detections carry track_id -1)
  detection  ``frame type truncated occluded alpha x1 y1 x2 y2 h w l x y z rotation_y [score]``
             (16 / 17 columns: the object-label layout led by the frame number, as the real
             detector outputs in data/kitti/detections/ are)

A file may be gzip-compressed, ``NNNN.txt.gz`` (as the vendored data in ``data/kitti/`` is);
every reader here accepts both, and a folder holding both forms of one sequence is an error.

They differ in whether column 2 is an integer. A whole file is parsed at once with
pyarrow.csv (fast path); when that fails or a value is invalid, the file is re-read line by
line to name the first bad line (or to accept oddly spaced but valid files).

Coordinates. KITTI boxes are in (rectified) camera coordinates, x right, y down, z forward,
and ``x y z`` is the BOTTOM centre of the box. The tracker works in the LiDAR frame (x
forward, y left, z up) with box CENTRES, and in the world frame through the ego pose:

  cam_rect = T_velo_to_cam · velo,   T_velo_to_cam = R_rect · Tr_velo_cam    (with calib)
  T_velo_to_cam = [[0,-1,0],[0,0,-1],[1,0,0]]                               (without calib)
  world    = pose[frame] · velo       (pose/NNNN.txt read as the LiDAR->world transform)

so without calib: LiDAR x = cam z, y = -cam x, z = -cam y + h/2, lwh = (l, w, h) and
yaw = -rotation_y - pi/2. Headings are mapped exactly both ways: camera -> LiDAR yaw is the
direction of the transformed heading vector projected on the LiDAR ground plane, and the
inverse solves for the angle whose image has that direction (so write -> read is exact, also
with a slightly tilted real calibration); a pose adds atan2(R10, R00) to the heading, as the
tracker's own LiDAR -> world projection does.

KITTI's own odometry poses are camera->world and AB3DMOT-style oxts poses IMU->world; convert
them to LiDAR->world (pose · inverse(T_velo_to_cam) for camera poses) before passing them here.

Files are written atomically (a temporary file in the same folder, then os.replace), so a
reader never sees half a result.

The modules, by job (every name below is importable from sim.io.kitti itself):

  layout   file names (NNNN.txt[.gz]), reading a file's bytes (read_text: checked UTF-8
           text, a byte order mark dropped), the columns and the bounds
  parse    read_sequence -> KittiSequence (camera coordinates)
  calib    read_calib -> Calib, read_poses, poses_for
  frames   camera <-> LiDAR <-> world: cam_to_lidar, lidar_to_cam, lidar_to_world,
           world_to_lidar, to_lidar, to_world, LidarBoxes
  folders  sequence_files, companion, load_sequence (a sequence in the tracker's frame)
  write    write_tracking, write_detections, write_labels, rows_in_bounds
"""
from sim.io.files import write_atomic
from sim.io.kitti.calib import DEFAULT_VELO_TO_CAM, Calib, poses_for, read_calib, read_poses
from sim.io.kitti.folders import companion, load_sequence, sequence_files
from sim.io.kitti.frames import (
    POINTS,
    LidarBoxes,
    cam_to_lidar,
    lidar_to_cam,
    lidar_to_world,
    to_lidar,
    to_world,
    world_to_lidar,
)
from sim.io.kitti.layout import (
    MAX_ABS,
    MAX_ABS_SCORE,
    MAX_FRAME,
    read_bytes,
    read_text,
    sequence_name,
)
from sim.io.kitti.parse import KittiSequence, read_sequence
from sim.io.kitti.write import rows_in_bounds, write_detections, write_labels, write_tracking

__all__ = ["DEFAULT_VELO_TO_CAM", "MAX_ABS", "MAX_ABS_SCORE", "MAX_FRAME", "POINTS", "Calib",
           "KittiSequence", "LidarBoxes", "cam_to_lidar", "companion", "lidar_to_cam",
           "lidar_to_world", "load_sequence", "poses_for", "read_bytes", "read_calib",
           "read_poses", "read_sequence", "read_text", "rows_in_bounds", "sequence_files",
           "sequence_name", "to_lidar", "to_world", "world_to_lidar", "write_atomic",
           "write_detections", "write_labels", "write_tracking"]
