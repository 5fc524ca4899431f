"""Input devices: the emulated trainee (person and VR devices) and the master input mapping."""
