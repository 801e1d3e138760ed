"""One run: the scenario file (`scenario`), its truth-source settings and seeds (`sources`),
truth -> sensor -> tracker -> metrics (`runner`), the run folder (`folder`) and KITTI replays
written as sequence files (`replay`)."""
