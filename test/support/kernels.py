"""
The marker of tests that exercise the compiled kernels.

numba is a declared dependency: such a test is skipped only when ``TRAJGA_NO_COMPILE=1`` asks
for the numpy reference. When the kernels cannot be loaded for another reason (numba missing, a
kernel module that fails to import) the test runs, and fails with
:class:`trajga_ros.fast.KernelsUnavailable` naming the exception; so does
``test_fast_fallback.py::test_the_kernels_load_unless_disabled``.
"""

import pytest
from trajga_ros import fast

#: Skip only under ``TRAJGA_NO_COMPILE=1`` (the module docstring).
COMPILED = pytest.mark.skipif(fast.disabled(),
                              reason=f'{fast.DISABLE_VARIABLE}=1: the numpy reference runs')
