"""racekit's Hydra SearchPathPlugin: the project's ``./conf``, every racekit plugin's ``conf/`` and ``--config-dir``.

Hydra imports every module under ``hydra_plugins`` whenever any Hydra app starts, so this module imports only Hydra;
racekit itself is imported only when the app composing is racekit's (its primary config is ``pkg://racekit.conf``).
racekit also registers the class itself (:func:`racekit.core.config.register_search_path`), since an editable
install can hide this namespace package from Hydra's scan.
"""

from __future__ import annotations

from hydra.core.config_search_path import ConfigSearchPath
from hydra.plugins.search_path_plugin import SearchPathPlugin

RACEKIT_CONF = "pkg://racekit.conf"


class RacekitSearchPathPlugin(SearchPathPlugin):
    """Appends racekit's extra config folders after racekit's own groups (``racekit list`` shows the same order)."""

    def manipulate_search_path(self, search_path: ConfigSearchPath) -> None:
        """Add the folders when the app is racekit's; leave any other Hydra app's search path alone."""
        if not any(element.path == RACEKIT_CONF for element in search_path.get_path()):
            return
        from racekit.core.config import search_entries  # only racekit's own apps pay for importing racekit

        present = {element.path for element in search_path.get_path()}
        for provider, path in search_entries():
            if path not in present:
                search_path.append(provider=provider, path=path)
