"""Physics of the built-in Y6: airframe parameters, rotor table, allocation matrices, rigid body."""
