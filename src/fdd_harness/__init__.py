"""fdd-harness: recursive actuator fault detection and diagnosis (Yang et al., IFAC 2014)
tested against a JSBSim truth plant."""

__version__ = "0.1.0"
