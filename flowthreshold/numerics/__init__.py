"""Shared numerics: the error model, spectral elements, root finding, decay
(WKB) integrals, special functions and interpolation.  Nothing here knows a
flow configuration or a material preset."""
