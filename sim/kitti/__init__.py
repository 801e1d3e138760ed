"""Real KITTI as a library (sim/cli/ holds the commands): tracking detection files (`track`),
the official evaluation through TrackEval (`evaluate`) and the 3D one after AB3DMOT (`eval3d`),
row-by-row comparison with reference outputs (`rows`), the sequence splits (`splits`), the
paper's published tables (`paper`) and D_t estimation (`calibrate`)."""
