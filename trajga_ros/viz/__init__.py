"""
Figures (matplotlib, optional): one module per figure, and the picture of ``trajga plan --plot``.

:mod:`~trajga_ros.viz.mpl` loads matplotlib, :mod:`~trajga_ros.viz.common` holds what the
figures share, :mod:`~trajga_ros.viz.figures` writes them all; no command line here (that is
:mod:`trajga_ros.cli.plot`).
"""
