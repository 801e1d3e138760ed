"""A real KITTI calibration for tests (tests/support is on the path: tests/conftest.py)."""

# KITTI tracking calib of training sequence 0000 (R_rect, Tr_velo_cam): a real, slightly
# tilted transform
R_RECT = [9.999128e-01, 1.009263e-02, -8.511932e-03, -1.012729e-02, 9.999406e-01,
          -4.037671e-03, 8.470675e-03, 4.123522e-03, 9.999556e-01]
TR_VELO_CAM = [6.927964e-03, -9.999722e-01, -2.757829e-03, -2.457729e-02, -1.162982e-03,
               2.749836e-03, -9.999955e-01, -6.127237e-02, 9.999753e-01, 6.931141e-03,
               -1.143899e-03, -3.321029e-01]
