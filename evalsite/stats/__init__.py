"""Statistics without Django: estimates and tests (``inference``), the crossed mixed model
(``mixed``) and sample sizes (``power``). The task kinds' analyses are built from these; tests check
them against scipy, statsmodels and direct computations."""
