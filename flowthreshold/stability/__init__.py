"""Generic linear-stability solver for any stress-ratio field mu(x)."""
