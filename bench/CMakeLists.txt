# SPDX-License-Identifier: MIT
# Benchmarks arrive with the benchmark issue.
