# SPDX-License-Identifier: MIT
# Python bindings arrive with the Python issue.
