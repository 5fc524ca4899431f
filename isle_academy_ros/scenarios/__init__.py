"""Training scenarios as data (config/scenarios/*.yaml) and the judging of a session."""
