"""The closed loop: plant, sensors, controller and steering limits; metrics, run
directories and run figures."""
