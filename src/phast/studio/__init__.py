"""PHAST Studio: author, check and watch PHAST trees in the browser (docs/design.md §13).

``phast studio`` serves a page with a PHAST-aware drag-and-drop editor — the palette from the
registry, phases in priority order, port forms from the port declarations, the checker's
diagnostics on the nodes and the phase map as you edit — and a run view: a trial through the
same runtime as ``phast run``, streamed to a 3D scene, the tree's node states and plots of the
task's features, with the trial's report at the end.

:mod:`~phast.studio.server` serves (:func:`serve`); :mod:`~phast.studio.app` is the HTTP API
(:func:`create_app`); :mod:`~phast.studio.auth` and :mod:`~phast.studio.limits` guard it;
:mod:`~phast.studio.workspace` confines file access; :mod:`~phast.studio.runs`,
:mod:`~phast.studio.pacing` and :mod:`~phast.studio.stream` run and stream trials;
:mod:`~phast.studio.scene_view`, :mod:`~phast.studio.templates`,
:mod:`~phast.studio.plotting` and :mod:`~phast.studio.vendor` serve the page what it draws.
The page itself is ``static/`` (HTML, CSS and ES modules, no build step).
"""

from phast.studio.server import StudioError, serve
from phast.studio.workspace import Workspace, WorkspaceError

__all__ = ["StudioError", "Workspace", "WorkspaceError", "serve"]
