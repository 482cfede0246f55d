"""Exchange with other robotics tools: runs as MCAP (Foxglove, PlotJuggler), ROS 2 bags and trajectories."""
