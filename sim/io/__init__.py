"""File formats the testbed reads and writes (KITTI tracking / detection layouts)."""
from sim.io.kitti import (
    Calib,
    KittiSequence,
    LidarBoxes,
    cam_to_lidar,
    lidar_to_cam,
    lidar_to_world,
    load_sequence,
    read_calib,
    read_poses,
    read_sequence,
    sequence_files,
    to_lidar,
    world_to_lidar,
    write_detections,
    write_labels,
    write_tracking,
)

__all__ = ["Calib", "KittiSequence", "LidarBoxes", "cam_to_lidar", "lidar_to_cam",
           "lidar_to_world", "load_sequence", "read_calib", "read_poses", "read_sequence",
           "sequence_files", "to_lidar", "world_to_lidar", "write_detections", "write_labels",
           "write_tracking"]
