"""
A binary-coded genetic algorithm (Tian & Collins 2004, Fig. 4, 5), blind to arms and paths.

The names below are the package's public API; import them from here, not from its modules.
"""

from trajga_ros.ga.engine import (
    decode,
    GAConfig,
    GAResult,
    PRESETS,
    rank_order,
    rank_weights,
    run_ga,
)

__all__ = ['decode', 'GAConfig', 'GAResult', 'PRESETS', 'rank_order', 'rank_weights', 'run_ga']
