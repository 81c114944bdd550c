"""The simulated world: rigid-body plant, joint controller, contact, surfaces, sensor."""
