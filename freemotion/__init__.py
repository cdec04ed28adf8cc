"""FreeMotion: text to physically plausible humanoid motion without motion-capture data."""

__version__ = "0.1.0"
