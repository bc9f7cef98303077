"""``hwpg view``: the planned motion in 3D, as one self-contained HTML page.

Built on meshcat's browser viewer (three.js): the page inlines meshcat's
``main.min.js`` and the scene as meshcat commands, so it opens offline.
:mod:`.data` reads the file, :mod:`.meshes` the robot's visual geometry,
:mod:`.support` the support polygons, :mod:`.scene` turns them into meshcat
commands and :mod:`.page` writes the page. Never imported by ``hwpg plan``.
"""
