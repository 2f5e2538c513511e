"""The humanoid's measurements: its gait's calibration, its stand-ups, its speed, renders."""
