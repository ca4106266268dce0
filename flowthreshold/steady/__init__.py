"""Steady flow of the NGF equation for any field mu(x) and pressure p(x):

    A^2 lap(g) + S(mu) g - b mu g^2 / sqrt(p) = 0,   g >= 0,

the positive solution that exists above the flow threshold.  Knows nothing of
the flow configurations (they pose SteadyProblems and read the results)."""
