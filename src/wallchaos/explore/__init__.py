"""The explorer: a local web application to look at the robot, its section and its diagram, live.

``wallchaos explore`` (or :func:`serve`) starts it on 127.0.0.1; :class:`BackgroundServer`
runs it inside a Python process. The page (``static/``: plain JavaScript on canvas, no
outside library) asks the server for one run's panels and streams the bifurcation
diagram column by column; see docs/explore.md.

- :mod:`~wallchaos.explore.inputs`: query fields → validated runs (the CLI's checks, plus limits);
- :mod:`~wallchaos.explore.compute`: the panels, the diagram's chunks and the downloads;
- :mod:`~wallchaos.explore.jobs`: one computation per client and kind, cancelled when superseded;
- :mod:`~wallchaos.explore.server`: the tornado application.
"""

from wallchaos.explore.inputs import FieldErrors, parse_diagram, parse_run
from wallchaos.explore.server import BackgroundServer, make_app, serve

__all__ = ["serve", "make_app", "BackgroundServer", "parse_run", "parse_diagram", "FieldErrors"]
