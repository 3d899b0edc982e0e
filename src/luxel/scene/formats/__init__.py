"""Scene-file formats: luxel's own TOML (``native``), pbrt-v4 (``pbrt``, with its
tokenizer ``pbrt_tokens``) and Mitsuba 3 XML (``mitsuba``). Each reads a file into a
:class:`luxel.scene.model.Scene`; :func:`luxel.scene.loader.load` picks one by extension.
"""
