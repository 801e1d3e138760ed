"""One run: the scenario file (`scenario`), its truth source settings and seeds (`sources`), truth → sensor → tracker → metrics (`runner`), and KITTI replays written as sequence files (`replay`)."""
