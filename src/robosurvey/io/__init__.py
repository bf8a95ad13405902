"""Reading and writing files: paths, logs, trajectories. Every file is written atomically."""
