"""The kernel contract: what every compiled function agrees on.

``scene_data`` is the compiled-scene layout (:class:`~luxel.kernel.scene_data.SceneData`,
a named tuple of arrays), ``jit`` the two decorators every compiled function uses,
``borrow`` the reference-count-free view of a kernel's arguments, and ``registry`` the
plugin registries that assign tags, own each plugin's parameter row by name and build
the kernels' dispatch. This package imports only :mod:`luxel.util` and
:mod:`luxel.errors`; every plugin family builds on it.
"""
