"""Blender extension entry point: the operators live in the bundled eulerfilter wheel."""


def register():
    """Register eulerfilter's operators and menu entries."""
    from eulerfilter.blender import register as register_operators

    register_operators()


def unregister():
    """Remove eulerfilter's operators and menu entries."""
    from eulerfilter.blender import unregister as unregister_operators

    unregister_operators()
