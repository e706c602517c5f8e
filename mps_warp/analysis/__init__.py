"""Post-processing of finished runs: signal tools, the gauge and body reports against theory, the comparison of two
runs, and the validation helpers of the tests (dam-break front, still-water pressure, heel moment)."""
