"""Research harnesses behind subcommands: ``validate`` (third-party scenes against their
references), ``compare_bump`` (every bump method against the displaced surface),
``ui_bench`` (the UI's feathered anti-aliasing against cairo) and ``peers`` (loading
the optional peer renderers). They sit above the library and may import any of it;
their command lines are in :mod:`luxel.commands`, which imports them, never the
reverse.
"""
