"""The world a robot seeks in: scalar fields, robots and their drives, sensors, the fence."""
