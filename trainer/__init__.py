"""The headless engine: simulation, control, record, playback, files and CLI. Never imports Qt."""
