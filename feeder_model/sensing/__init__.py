"""What a sensor sees, turned into measurements: the lock-in of the drive's fundamental
(:mod:`~feeder_model.sensing.lockin`), the same on a raw sample stream
(:mod:`~feeder_model.sensing.stream_lockin`) and the stream's health
(:mod:`~feeder_model.sensing.stream_health`)."""
