"""Stand-ins for hardware: the virtual feeder (time domain and its sensors), the virtual
supply (the coil driven by voltage), the station feeder (the feeder with its parts flow) and
the raw sensor link's faults. What a controller drives when no real feeder is there."""
