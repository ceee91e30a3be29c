"""What a user runs: run (python3 -m openmmselm.tools.run: a scene from its XML files, with progress,
checkpoints, recording and resume) and recorder (TrajectoryRecorder, an OpenMM reporter; loadTrajectory reads
a recording back, without OpenMM)."""
