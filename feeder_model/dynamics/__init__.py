"""The time domain: exact modal integration, drive waveforms, the periodic steady state."""
