"""cablelink's numerics: pure numpy/scipy, no front end."""
