"""
A binary-coded genetic algorithm (Tian & Collins 2004, Fig. 4, 5), blind to arms and paths.

Modules: :mod:`~trajga_ros.ga.config` (settings, presets), :mod:`~trajga_ros.ga.coding`
(genes, eq. 5), :mod:`~trajga_ros.ga.operators` (ranking, selection, crossover, mutation),
:mod:`~trajga_ros.ga.cache` (the evaluation cache), :mod:`~trajga_ros.ga.engine` (the run).
The names below are the package's public API; import them from here, not from its modules.
"""

from trajga_ros.ga.coding import decode
from trajga_ros.ga.config import GAConfig, PRESETS
from trajga_ros.ga.engine import run_ga
from trajga_ros.ga.operators import rank_order, rank_weights
from trajga_ros.ga.result import GAResult

__all__ = ['decode', 'GAConfig', 'GAResult', 'PRESETS', 'rank_order', 'rank_weights', 'run_ga']
