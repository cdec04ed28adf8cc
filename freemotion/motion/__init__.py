"""Motion clips: the Clip type, interpolation, import/export, plausibility metrics."""
